# The spin-up benchmark of Kane, Ryan and Banerjee (1987, J. Guidance 10(2)): a beam on a hub
# whose angle is prescribed, theta(t) = (W/Ts)(t^2/2 + (Ts/(2 pi))^2 (cos(2 pi t/Ts) - 1)) for
# t < Ts and W (t - Ts/2) after, W = 4 rad/s, Ts = 15 s. Their beam: l = 10 m, rho A = 1.2 kg/m,
# EI = 14000 N m^2, no payload (1 g here: the time-domain plant needs M > 0). First bending
# frequency 1.875^2 sqrt(EI / (rho A l^4)) = 3.80 rad/s < W.
#   flexarm-sim run configs/examples/spin_up.yaml -o spin_up.csv
#   flexarm-sim run configs/examples/spin_up.yaml -o spin_up_soft.csv --set plant.geometric_stiffening=false
# With plant.geometric_stiffening the tip deflection stays bounded; without it (the paper's model,
# "dynamic softening") it diverges once thd passes 3.80 rad/s (docs/model.md).
# The CSV column tau is the torque the hub takes to follow the prescribed motion.

plant:
  rho_A: 1.2
  EI: 14000
  length: 10
  tip_mass: 0.001
  hub_inertia: 1.0
  gravity: 0                # horizontal plane
  geometric_stiffening: true
  hub: prescribed

discretization:
  method: chebyshev
  nodes: 10

integrator:
  rtol: 1.0e-7
  atol: 1.0e-9

sampling:
  period: 0.01

simulation:
  t_end: 30

reference:
  type: spin_up
  spin_rate: 4.0
  spin_time: 15.0

controller:
  type: none

observer:
  type: none
