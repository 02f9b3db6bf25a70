# The paper's nominal MPOC scenario (Section 5: theta(0) = 0, theta_r = 0.62 cos(0.9 pi t), PDE
# observer with the faulty initial estimate w_hat(l) = 0.10 m, gravity on) run as a control
# computer would: the sampled loop at T = 0.1 ms (zero-order hold), the implicit MPOC
# (docs/mpoc-implicit.md), additive sensor noise and a 17-bit encoder (docs/sensors.md).
#   flexarm-sim run configs/sampled/nominal_10khz.yaml -o nominal_10khz.csv --summary nominal_10khz.summary.csv
# Measured numbers and the comparison with the other controllers: docs/sampled-control.md.
# Keys not written here keep their defaults (configs/default.yaml, docs/config.md).

plant:                      # paper Table 3
  rho_A: 2.34
  EI: 4500
  length: 1.0
  tip_mass: 2.0
  hub_inertia: 0.01
  gravity: 9.81

discretization:
  method: chebyshev
  nodes: 20

sampling:
  period: 1.0e-4

simulation:
  t_end: 20.0

initial:
  theta: 0.0
  theta_d: 0.0
  w_tip_hat: 0.10

observer:
  type: pde
  kp: 100                 # soft tip injection (1.6 Hz, damping 0.5; default 2500, 100): the MPOC cancels the
  kd: 10                  # estimate's hub moment, a stiff injection feeds the measured tip into it (docs/mpoc-implicit.md, "Observer gains")

sensors:
  noise:
    enabled: true           # default sigmas (docs/sensors.md)
    seed: 2
  quantisation:
    theta: 4.7936899621426287e-05   # 2 pi / 2^17: a 17-bit encoder

reference:
  type: cosine
  amplitude: 0.62
  omega: 2.827433388230814  # 0.9 pi

actuators:                  # the issue-15 actuator bounds, as the LQG's own limits (docs/sampled-control.md)
  tau_max: 100              # [N m]
  F_max: 400                # [N]

loop:
  mode: sampled

controller:
  type: mpoc
  mpoc:
    discretization: implicit  # docs/mpoc-implicit.md; the keys below are its defaults except drift_bandwidth
    reach_min1: 10
    reach_min2: 10
    reach_max1: 0
    reach_max2: 0
    equivalent_bandwidth: 5
    drift_bandwidth: 20       # faster removal of the start transient than the 5 Hz default (docs/sampled-control.md)
    root_damping: 0
    layer_gain_max: 0.0345  # per-sample layer gain bound: g/(1+g) = 333 1/s x T (docs/mpoc-implicit.md, "The sampled layer gain")
    lambda_theta: 5
    lambda_omega: 5
    c_f: 0.05
    c_delta1: 0.95
    c_delta2: 0.9
    zeta1: 0.05
    zeta2: 0.05
    regularization: saturation
