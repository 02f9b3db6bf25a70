# The nominal MPOC scenario (configs/paper/nominal.yaml) with parametric uncertainty and
# adaptation (Section 5, Figure 8; Assumptions 5-6): the controller's and the observer's
# rho_A, EI, tip_mass and hub_inertia are 10 % above the plant's, and the controller adapts
# s = [M, s1, s2, m] inside Q = [0.5, 1.5] x nominal with the projection (18) (docs/mpoc.md).
#   flexarm-sim run configs/paper/uncertainty.yaml -o uncertainty.csv
# Keys not written here keep their defaults (configs/default.yaml, docs/config.md).

simulation:
  t_end: 5.0

initial:
  theta: 0.0
  w_tip_hat: 0.10

observer:
  type: pde

loop:
  mode: continuous

uncertainty:
  percent: 10

controller:
  type: mpoc
  mpoc:
    lambda_theta: 5
    lambda_omega: 5
    c_f: 0.05
    c_delta1: 0.95
    c_delta2: 0.9
    zeta1: 0.05
    zeta2: 0.05
    adaptation:
      enabled: true
      lower: 0.5
      upper: 1.5
