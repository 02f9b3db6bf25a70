# The smooth start of configs/sampled/smooth_2khz.yaml (T = 0.5 ms) on an arm with 0.02 % structural
# damping (plant.kelvin_voigt 1e-6 s: 0.023 % at mode 1, 0.24 % at the 771-Hz mode 4, which the
# 1-kHz sampler folds to 229 Hz; on the exactly undamped arm of Table 3 that alias grows,
# docs/mpoc-implicit.md) with design D of the implicit MPOC (multiloop disk margin 0.66 on the
# margins' arm; docs/mpoc-implicit.md, "A search over the implicit law's keys").
#   flexarm-sim run configs/sampled/damped/smooth_2khz.yaml -o smooth_2khz_damped.csv
# Measured numbers: docs/mpoc-implicit.md; the undamped configs: configs/sampled/.

plant:                      # paper Table 3 and a little Kelvin-Voigt damping
  rho_A: 2.34
  EI: 4500
  length: 1.0
  tip_mass: 2.0
  hub_inertia: 0.01
  gravity: 9.81
  kelvin_voigt: 1.0e-6       # [s] 0.02 % damping: removes the growing alias of mode 4 (docs/mpoc-implicit.md)

discretization:
  method: chebyshev
  nodes: 20

sampling:
  period: 5.0e-4

simulation:
  t_end: 20.0

initial:
  theta: 0.0
  theta_d: 0.0
  w_tip_hat: 0.0

observer:
  type: pde
  kp: 140                 # design D (soft tip injection, as configs/sampled/)
  kd: 13

sensors:
  noise:
    enabled: true           # default sigmas (docs/sensors.md)
    seed: 2
  quantisation:
    theta: 4.7936899621426287e-05   # 2 pi / 2^17: a 17-bit encoder

reference:
  type: cosine
  amplitude: -0.62
  offset: 0.62              # theta_r(0) = 0, thd_r(0) = 0
  omega: 2.827433388230814  # 0.9 pi

actuators:                  # the issue-15 actuator bounds, as the LQG's own limits (docs/sampled-control.md)
  tau_max: 100              # [N m]
  F_max: 400                # [N]

loop:
  mode: sampled

controller:
  type: mpoc
  mpoc:
    discretization: implicit  # docs/mpoc-implicit.md; design D
    reach_min1: 17.5
    reach_min2: 14
    reach_max1: 0
    reach_max2: 0
    equivalent_bandwidth: 30
    drift_bandwidth: 18
    root_damping: 0
    layer_gain_max: 0.2        # g/(1+g) = 333 1/s x T, as configs/sampled/ (docs/mpoc-implicit.md)
    lambda_theta: 2.6
    lambda_omega: 5.5
    c_f: 0.05
    c_delta1: 0.95
    c_delta2: 0.9
    zeta1: 0.031
    zeta2: 0.031
    regularization: saturation
