# The realistic arm (issue 28): the smooth start at 1 kHz with the LQG, on the Table 3 arm with
# measured-like damping and 2nd-order Butterworth anti-alias filters at fs/5 = 200 Hz on w(l),
# w_t(l) and w'''(l) (docs/sampled-control.md, "The realistic arm"; docs/sensors.md).
#   flexarm-sim run configs/realistic/lqg_smooth_1khz.yaml -o lqg_smooth_1khz.csv
#   flexarm-sim analyze configs/realistic/lqg_smooth_1khz.yaml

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
  period: 1.0e-3

simulation:
  t_end: 20.0

initial:
  theta: 0.0
  theta_d: 0.0
  w_tip_hat: 0.0

observer:
  type: none               # the LQG has its own Kalman filter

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
      cutoff: 200
    w_tip_d:
      type: butterworth
      order: 2
      cutoff: 200
    w3:
      type: butterworth
      order: 2
      cutoff: 200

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
  type: lqg                 # its own Kalman filter; the design models the anti-alias filters (controller.lqg.model_filters)
  lqg:                      # the robust design (issue 28): the margin design of docs/lqg.md (process_F, r_F)
    process_F: 16           # with the flexible modes' energy hardly weighted (mode 3 near 433 Hz is left to its own
    r_F: 1.0e-5             # damping: designed on the nominal arm, actively damping it goes unstable when EI / rho_A
    q_energy: 1.0e+3        # move it by +-10 %), more hub-rate weight (q_theta_d) and a slower torque rate (r_tau) for
    q_theta_d: 6.0e+3       # the margin, and a strong hub integrator (q_int_theta) against the feed-forward's error on
    r_tau: 1.0e-3           # a +-20 % arm; tools/robust_corners.py checks the 16 corners of that box
    q_int_theta: 6.0e+9
