# Monte-Carlo robustness study of the sampled LQG (docs/sweeps.md, "Monte-Carlo study of the
# sampled LQG"): the paper's arm at T = 1 ms (configs/sampled/smooth_1khz.yaml: smooth start,
# gravity, additive sensor noise, 17-bit encoder) with 0.5 % Kelvin-Voigt damping of mode 1
# (plant.kelvin_voigt 2.2e-5 s, docs/lqg.md: the design models it), on 1000 arms whose tip mass
# M, EI, rho_A and hub inertia I_h are drawn independently and uniformly within +-20 % of
# Table 3 through uncertainty.arm.* (the simulated arm only: the LQG is designed on the nominal
# arm, so this is a nominal controller on mismatched arms). The LQG has its own Kalman filter
# (observer none). The plant is the default integrator.type auto: the exponential plant
# (docs/fast-plant.md), a few tens of CPU ms per case (generalised-alpha before it: 1.3 CPU s).
# (The undamped arm, plant.kelvin_voigt 0: docs/sweeps.md.)
#   flexarm-sim sweep configs/sweeps/montecarlo_lqg.yaml -d mc_lqg --jobs 2
#   flexarm-sim stats mc_lqg -o mc_lqg/stats.csv
base: ../sampled/smooth_1khz.yaml
set:
  plant.kelvin_voigt: 2.2e-5
  controller.type: lqg
  observer.type: none
  simulation.t_end: 5.0
  metrics.t_from: 3.0
  metrics.t_to: 5.0
grid:
  sample:
    count: 1000
    seed: 18
    uncertainty.arm.tip_mass: {dist: uniform, min: 0.8, max: 1.2}
    uncertainty.arm.EI: {dist: uniform, min: 0.8, max: 1.2}
    uncertainty.arm.rho_A: {dist: uniform, min: 0.8, max: 1.2}
    uncertainty.arm.hub_inertia: {dist: uniform, min: 0.8, max: 1.2}
