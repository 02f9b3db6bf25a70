# Monte-Carlo robustness study (docs/sweeps.md, "Monte-Carlo study"): the paper's PDS
# (configs/paper/pds.yaml: continuous-time law, paper gains, cosine reference) on 100 arms whose
# tip mass M, EI, rho_A and hub inertia I_h are drawn independently and uniformly within +-20 %
# of Table 3. The gains are fixed: the PDS uses no model parameter, so this measures how the
# closed loop's tracking and vibration vary with the arm. Chebyshev N = 12 and 3 s (metrics on
# [2, 3] s) to keep a case near one CPU second.
#   flexarm-sim sweep configs/sweeps/montecarlo_pds.yaml -d mc_pds --jobs 1
#   flexarm-sim stats mc_pds -o mc_pds/stats.csv
#   tools/plot_sweep.py hist mc_pds -o hist.png --metric atem_theta --metric atem_w_tip --log
base: ../paper/pds.yaml
set:
  discretization.nodes: 12
  simulation.t_end: 3.0
  metrics.t_from: 2.0
  metrics.t_to: 3.0
grid:
  sample:
    count: 100
    seed: 18
    plant.tip_mass: {dist: uniform, min: 1.6, max: 2.4}        # M = 2 kg +-20 %
    plant.EI: {dist: uniform, min: 3600, max: 5400}            # 4500 N m^2 +-20 %
    plant.rho_A: {dist: uniform, min: 1.872, max: 2.808}       # 2.34 kg/m +-20 %
    plant.hub_inertia: {dist: uniform, min: 0.008, max: 0.012}  # 0.01 kg m^2 +-20 %
