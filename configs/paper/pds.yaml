# The paper's PDS comparison (Section 5, Figure 9): nominal arm (Table 3), cosine reference
# theta_r = 0.62 cos(0.9 pi t), PDS boundary controller with the paper's gains, evaluated in
# continuous time (the sampled law with these gains is unstable above ~10 us; docs/pds-sampling.md).
#   flexarm-sim run configs/paper/pds.yaml -o pds.csv --profile pds_profile.csv
# Keys not written here keep their defaults (configs/default.yaml, docs/config.md).

plant:                      # paper Table 3
  rho_A: 2.34               # [kg/m]
  EI: 4500                  # [N m^2]
  length: 1.0               # [m]
  tip_mass: 2.0             # [kg]
  hub_inertia: 0.01         # [kg m^2]
  gravity: 9.81             # [m/s^2]

discretization:
  method: chebyshev
  nodes: 20                 # unknown nodes N

integrator:
  rtol: 1.0e-8
  atol: 1.0e-10

sampling:
  period: 1.0e-3            # output sample period [s]

simulation:
  t_end: 5.0                # [s]

reference:
  type: cosine
  amplitude: 0.62           # a_r [rad]
  omega: 2.827433388230814  # omega_r = 0.9 pi [rad/s]

controller:
  type: pds
  pds:                      # paper Section 5 gains
    kp: 50000
    kd: 2000
    ki: 0                   # not given by the paper
    kpw: 50000
    kdw: 2000
    ksw: 5
    continuous: true
