# Identification of a damped arm, step 1: record a run (docs/identification.md, section 4).
#   flexarm-sim run configs/identify/record_damped.yaml -o out/ident_damped.csv
# As record.yaml, with Kelvin-Voigt damping c_kv = 5e-5 s in the "true" arm (damping ratios
# c_kv omega / 2: ~1.1 % for the first flexible mode at 72 Hz, ~3.6 % for the second at 232 Hz).
plant:
  rho_A: 2.34
  EI: 4500
  length: 1.0
  tip_mass: 2.0
  hub_inertia: 0.01
  gravity: 0
  kelvin_voigt: 5.0e-5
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
