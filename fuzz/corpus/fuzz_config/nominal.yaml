# The paper's nominal MPOC scenario (Section 5, Figures 3-5, Table 4 column lambda = 5, c_f = 0.05):
# Table 3 arm, theta_r = 0.62 cos(0.9 pi t), PDE observer with the faulty initial estimate
# w_hat(l) = 0.10 m (the true beam starts undeformed), MPOC with lambda_theta = lambda_omega = 5,
# c_f = 0.05, delta1 = 0.95 sqrt|e1 v1|, delta2 = 0.9 sqrt|xi0|, no uncertainty, no disturbance.
#   flexarm-sim run configs/paper/nominal.yaml -o nominal.csv --profile nominal_profile.csv
#
# Choices the paper does not state (docs/mpoc.md, docs/mpoc-sampling.md):
#  - theta(0) = 0 at rest, so that e1(0) = -lambda_theta a_r != 0 (Figure 6's t_c needs it);
#  - loop.mode continuous: plant, observer and controller integrated together (the law inside the
#    solver's residual). The sampled law (Table 2) with the light hub needs a period of the order
#    of 10 us to stay bounded; at T = 1 ms it diverges (docs/mpoc-sampling.md). sampling.period
#    then only sets the output spacing (1 ms);
#  - boundary layer zeta1 = zeta2 = 0.05 with the saturation form (Remark 13).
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
  period: 1.0e-3            # output spacing (continuous mode); the sampled law's T otherwise

simulation:
  t_end: 5.0

initial:
  theta: 0.0
  theta_d: 0.0
  w_tip_hat: 0.10           # faulty initial estimate (Section 5)

observer:
  type: pde

reference:
  type: cosine
  amplitude: 0.62
  omega: 2.827433388230814  # 0.9 pi

loop:
  mode: continuous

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
    regularization: saturation
