# Identification experiment, step 2: fit the plant parameters to the recorded run.
#   flexarm-sim identify configs/identify/fit.yaml --data out/ident_run.csv -o out/fitted.yaml
# Same experiment as record.yaml (discretisation, integrator, sampling, initial state and
# disturbances must match the recording); plant.* are the start values of the fit, here
# all 30 % above the values used in record.yaml. The output error of this undamped arm has
# local minima: with identify.init config a start that detunes the flexible modes (e.g.
# EI +11 %, rho_A +7 %, tip_mass +10 %, hub_inertia +50 %) ends in one; the frequency start
# (identify.init frequency, the default) first matches the measured modal frequencies
# (docs/identification.md). Damped example: fit_damped.yaml.
plant:
  rho_A: 3.042
  EI: 5850
  length: 1.0
  tip_mass: 2.6
  hub_inertia: 0.013
  gravity: 0
discretization: {method: chebyshev, nodes: 8}
integrator: {type: ida, rtol: 1.0e-9, atol: 1.0e-10}   # IDA: the fit replays on IDA (forward sensitivities)
sampling: {period: 2.0e-3}
simulation: {t_end: 0.5}
controller: {type: none}
observer: {type: none}
identify:
  fit: "EI,rho_A,tip_mass,hub_inertia"
  bounds:                   # keep the search in a physical range (also keeps simulations fast)
    EI: [1000, 20000]
    rho_A: [0.5, 10]
    tip_mass: [0.5, 10]
    hub_inertia: [0.001, 0.1]
  loss: none
  function_tolerance: 1.0e-12
  parameter_tolerance: 1.0e-12
