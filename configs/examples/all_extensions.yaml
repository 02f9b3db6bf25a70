# Every extension of docs/model.md switched on at once: distributed gravity, Kelvin-Voigt and air
# damping, geometric stiffening in the plant (and, through observer.internal_model: plant, in the
# PDE observer), actuator saturation and rate limits, a 2-sample sensor delay, quantisation and
# the paper's noise model. The loop is a sampled PDS at T = 1 ms: with the paper's 0.01 kg m^2 hub
# and gains the sampled PDS needs T < 10 us (docs/pds-sampling.md), so this arm has a motor-sized
# hub (1 kg m^2) and soft gains; the move is a 0.5 rad quintic in 0.5 s.
#   flexarm-sim run configs/examples/all_extensions.yaml -o all.csv

plant:
  hub_inertia: 1.0
  distributed_gravity: true
  kelvin_voigt: 2.0e-4      # zeta_1 = c_kv omega_1 / 2 ~ 1 % on the first clamped mode
  air_damping: 0.5
  geometric_stiffening: true

simulation:
  t_end: 2.0

sampling:
  period: 1.0e-3

metrics:
  t_from: 1.0
  t_to: 2.0

reference:
  type: quintic
  start: 0.0
  target: 0.5
  t0: 0.05
  duration: 0.5

controller:
  type: pds
  pds:
    kp: 1000
    kd: 80
    ki: 2000                # removes the static error of the arm's weight (31 N m at theta = 0)
    kpw: 0
    kdw: 20
    ksw: 0
    continuous: false

observer:
  type: pde
  internal_model: plant

actuators:
  tau_max: 60
  F_max: 0.5
  tau_rate_max: 3000        # 3 N m per sample
  F_rate_max: 50

sensors:
  type: noisy
  bias: 1.0
  sigma: 0.01
  delay: 2
  quantisation:
    theta: 1.0e-4
    theta_d: 1.0e-3
    w_tip: 1.0e-5
    w_tip_d: 1.0e-4
    w3: 0.01
