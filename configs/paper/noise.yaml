# The paper's Figure 7: the nominal MPOC scenario (configs/paper/nominal.yaml) with noisy
# measurements q_hat_i = [0.95 + 0.1 N(0, 1)] q_i in the control law (and the observer),
# the additive input disturbance d = 0.02 u, and a faster reference theta_r = 0.22 cos(1.9 pi t).
#   flexarm-sim run configs/paper/noise.yaml -o noise.csv --profile noise_profile.csv
#
# Choices the paper does not state (docs/paper-reproduction.md):
#  - the noise is drawn once per quantity per sampling period (1 ms) and held over it, on the
#    plant's continuous outputs (loop.mode continuous: the sampled law diverges at any
#    practical period, docs/mpoc-sampling.md); sensors.seed fixes the sequence;
#  - the noisy quantities are theta, theta_d, w(l), w_t(l) and w'''(l) (Remark 10);
#  - the disturbance enters as B(u + d) with d = 0.02 u (disturbance.input_ratio).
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
  period: 1.0e-3            # noise sample-and-hold period and output spacing

simulation:
  t_end: 5.0

initial:
  theta: 0.0
  theta_d: 0.0
  w_tip_hat: 0.10

sensors:
  type: noisy
  bias: 0.95
  sigma: 0.1
  seed: 7

disturbance:
  input_ratio: 0.02

observer:
  type: pde

reference:
  type: cosine
  amplitude: 0.22
  omega: 5.969026041820607  # 1.9 pi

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
