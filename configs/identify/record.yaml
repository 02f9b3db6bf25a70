# Identification experiment, step 1: record a run (docs/identification.md).
#   flexarm-sim run configs/identify/record.yaml -o out/ident_run.csv
# Open loop (controller.type none), 0.5 s of multisine excitation on both inputs (independent
# random phases, 8 lines from 2 to 30 Hz, below the first flexible mode at ~72 Hz), no
# gravity (horizontal arm). Short and coarse (N = 8, T = 2 ms) so that every plant simulation
# of the fit takes ~0.2 s. The plant values here are the "true" ones (paper Table 3).
plant:
  rho_A: 2.34
  EI: 4500
  length: 1.0
  tip_mass: 2.0
  hub_inertia: 0.01
  gravity: 0
discretization: {method: chebyshev, nodes: 8}
integrator: {type: ida, rtol: 1.0e-9, atol: 1.0e-10}   # IDA: the fit replays on IDA (forward sensitivities)
sampling: {period: 2.0e-3}
simulation: {t_end: 0.5, output_every: 1}   # identify replays every row: keep output_every 1
controller: {type: none}
observer: {type: none}
inputs:
  type: multisine
  multisine:
    amplitude_tau: 1.0      # per component [N m]
    amplitude_F_b: 0.5      # per component [N]
    f_min: 2.0
    f_max: 30.0
    count: 8
    seed: 3
