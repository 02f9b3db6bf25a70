# The MPOC with its parameter adaptation (gains 100x the defaults; 1000x diverges), else as
# configs/sweeps/realistic_mpoc.yaml. The honest comparison of issue 28 (docs/sweeps.md, "MPOC, LQG and PDS on 1000 realistic arms"):
# the MPOC of configs/realistic/mpoc_smooth_1khz.yaml (Table 3 arm with measured-like damping,
# 2nd-order Butterworth anti-alias filters at 200 Hz on w(l) and w''' (w_t(l) digital: design E),
# 1 kHz, smooth start,
# sensor noise, 17-bit encoder) on 1000 arms whose M, EI, rho_A and I_h are drawn independently
# and uniformly within +-20 % of Table 3 (uncertainty.arm.*: the simulated arm only; the
# controllers keep the nominal design). The same seed in the three specs: the same 1000 arms.
#   flexarm-sim sweep configs/sweeps/realistic_mpoc_adaptive.yaml -d mc_real_mpoc_adaptive --jobs 2
#   flexarm-sim stats mc_real_mpoc_adaptive -o mc_real_mpoc_adaptive/stats.csv
base: ../realistic/mpoc_smooth_1khz.yaml
set:
  controller.mpoc.adaptation.enabled: true
  controller.mpoc.adaptation.gain_M: 1.0e-2
  controller.mpoc.adaptation.gain_s1: 1000
  controller.mpoc.adaptation.gain_s2: 10000
  controller.mpoc.adaptation.gain_m: 0.2
  simulation.t_end: 5.0
  metrics.t_from: 3.0
  metrics.t_to: 5.0
bounds:                     # the issue's per-arm targets on [3, 5] s: beyond them a case is 'failed'
  atem_theta: 1.0e-4        # [rad] mean |theta - theta_r|
  max_w_beam: 2.0e-4        # [m] max over xi and t of |w|
grid:
  sample:
    count: 1000
    seed: 28
    uncertainty.arm.tip_mass: {dist: uniform, min: 0.8, max: 1.2}
    uncertainty.arm.EI: {dist: uniform, min: 0.8, max: 1.2}
    uncertainty.arm.rho_A: {dist: uniform, min: 0.8, max: 1.2}
    uncertainty.arm.hub_inertia: {dist: uniform, min: 0.8, max: 1.2}
