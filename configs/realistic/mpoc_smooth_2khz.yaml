# The realistic arm (issue 28): the smooth start at 2 kHz with the implicit MPOC, on the Table 3 arm with
# measured-like damping and 2nd-order Butterworth anti-alias filters at fs/5 = 400 Hz on w(l)
# and w'''(l); the tip rate w_t(l) from a digital sensor, unfiltered (design E2 of the MPOC) (docs/sampled-control.md, "The realistic arm"; docs/sensors.md).
#   flexarm-sim run configs/realistic/mpoc_smooth_2khz.yaml -o mpoc_smooth_2khz.csv
#   flexarm-sim analyze configs/realistic/mpoc_smooth_2khz.yaml

plant:                      # paper Table 3 with measured-like Rayleigh damping (docs/sampled-control.md, "The realistic arm")
  rho_A: 2.34
  EI: 4500
  length: 1.0
  tip_mass: 2.0
  hub_inertia: 0.01
  gravity: 9.81
  air_damping: 2.17          # [N s/m^2] with kelvin_voigt: mode 1 (72 Hz) 0.50 %, 232 Hz 1.17 %, 433 Hz 0.56 %,
  kelvin_voigt: 8.3e-7       # [s]   771 Hz 0.30 %, 1272 Hz 0.35 %, 1919 Hz 0.51 % (flexarm-sim analyze prints them)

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
  kp: 13.4                # design E (docs/mpoc-implicit.md, "Anti-alias filters"): a soft tip injection
  kd: 3.7

sensors:
  noise:
    enabled: true           # default sigmas (docs/sensors.md); on a filtered channel the noise enters before the filter
    seed: 2
  quantisation:
    theta: 4.7936899621426287e-05   # 2 pi / 2^17: a 17-bit encoder
  filter:                   # analog 2nd-order Butterworth anti-alias filters at fs/5 on the strain and tip channels
    w_tip:                  # (the encoder's theta and the gyro's theta_d are digital: unfiltered)
      type: butterworth
      order: 2
      cutoff: 400
    w_tip_d:                # the tip rate is read from a digital sensor (an accelerometer's own integrator):
      type: none            # no MPOC design holds a 2nd-order filter on it (docs/mpoc-implicit.md, "Anti-alias filters")
    w3:
      type: butterworth
      order: 2
      cutoff: 400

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
    discretization: implicit  # docs/mpoc-implicit.md; design E (tools/mpoc_design_search.py)
    reach_min1: 11.7
    reach_min2: 6.1
    reach_max1: 0
    reach_max2: 0
    equivalent_bandwidth: 35
    drift_bandwidth: 14.6
    root_damping: 0
    layer_gain_max: 0.0445
    lambda_theta: 3.1
    lambda_omega: 1.18
    c_f: 0.05
    c_delta1: 0.95
    c_delta2: 0.9
    zeta1: 0.031
    zeta2: 0.031
    regularization: saturation
