# Identification of a damped arm, step 2: fit the four mass/stiffness parameters and the
# Kelvin-Voigt coefficient from a start off in mixed directions (docs/identification.md).
#   flexarm-sim identify configs/identify/fit_damped.yaml --data out/ident_damped.csv -o out/fitted_damped.yaml
# Same experiment as record_damped.yaml. Start: EI +20 %, rho_A -20 %, tip_mass +15 %,
# hub_inertia -25 % of the recorded arm; kelvin_voigt 0 (the frequency stage takes its start
# value from the measured damping ratio of the first flexible mode).
plant:
  rho_A: 1.872
  EI: 5400
  length: 1.0
  tip_mass: 2.3
  hub_inertia: 0.0075
  gravity: 0
  kelvin_voigt: 0
discretization: {method: chebyshev, nodes: 8}
integrator: {type: ida, rtol: 1.0e-9, atol: 1.0e-10}   # IDA: the fit replays on IDA (forward sensitivities)
sampling: {period: 2.0e-3}
simulation: {t_end: 0.5}
controller: {type: none}
observer: {type: none}
identify:
  fit: "EI,rho_A,tip_mass,hub_inertia,kv"
  init: frequency
  bounds:                   # keep the search in a physical range (also keeps simulations fast)
    EI: [1000, 20000]
    rho_A: [0.5, 10]
    tip_mass: [0.5, 10]
    hub_inertia: [0.001, 0.1]
    kelvin_voigt: [1.0e-7, 1.0e-2]
  loss: none
  function_tolerance: 1.0e-12
  parameter_tolerance: 1.0e-12
