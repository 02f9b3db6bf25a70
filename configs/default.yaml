# flexarm-sim: the paper's nominal scenario (Table 3 parameters, Section 5 reference and PDS
# gains). Every key is written out with its default; every key is optional. See docs/config.md.
#   flexarm-sim run configs/default.yaml -o out.csv

plant:                      # physical parameters, paper Table 3 (SI units)
  rho_A: 2.34               # linear density rho*A [kg/m], > 0
  EI: 4500                  # bending stiffness [N m^2], > 0
  length: 1.0               # beam length l [m], > 0
  tip_mass: 2.0             # payload M at the tip [kg], > 0
  hub_inertia: 0.01         # hub inertia I_h [kg m^2], > 0
  gravity: 9.81             # gravitational acceleration g [m/s^2], >= 0 (0 = no gravity)
  # model extensions beyond the paper (docs/model.md), all off by default
  distributed_gravity: false  # rho A g cos(theta) on the beam's own mass in (12)
  kelvin_voigt: 0           # Kelvin-Voigt coefficient c_kv [s]: moment EI (w'' + c_kv w_t''), >= 0 (0 = off)
  air_damping: 0            # viscous damping c_a [N s/m^2] on w_t, per unit length, >= 0 (0 = off)
  geometric_stiffening: false # centrifugal axial force on the bending (Kane, Ryan and Banerjee 1987)
  hub: free                 # free | prescribed (theta(t) = the reference; controller.type none)
  model: full               # full (N nodal unknowns) | modal (Galerkin projection on the first plant.modes clamped modes)
  modes: 8                  # plant.model modal: number of clamped modes, 1..N

discretization:
  method: chebyshev         # chebyshev (spectral collocation) | fd (finite differences)
  nodes: 20                 # unknown grid nodes N (grid has N+1 points incl. the clamped root); chebyshev 4..64, fd 4..4096

integrator:                 # the plant's time integrator (docs/fast-plant.md)
  type: auto                # auto (exponential, and ida for a law with its own states) | exponential (exact linear
                            # arm + ETD-RK4) | ida (SUNDIALS IDA, variable-order BDF: the reference) | generalized_alpha
  exp_max_substep: 5.0e-4   # exponential: longest sub-step [s] (sub-steps are sampling.period / 2^j)
  exp_max_level: 14         # exponential: finest sub-step sampling.period / 2^this, 0..24
  step: 1.0e-5              # generalized_alpha: step [s], must divide sampling.period
  rho_inf: 0.8              # generalized_alpha: spectral radius at infinite frequency, 0..1 (1 = no numerical damping)
  rtol: 1.0e-8              # relative tolerance, 0 < rtol < 1 (exponential: per sub-step, max norm over the positions)
  atol: 1.0e-10             # absolute tolerance, > 0
  max_order: 2              # maximum BDF order, 1..5 (<= 2: A-stable, undamped high modes stay bounded)
  max_steps: 200000         # maximum internal steps per sample period, >= 1
  velocity_atol_scale: 1.0  # absolute tolerance of the nodal velocities = atol * this [1/s], > 0
  error_test_positions_only: true   # local error test on theta, w only (true) or on every state (false)

sampling:
  period: 1.0e-3            # sample period T [s] of the loop (outputs, sampled controller), 0 < T <= t_end

simulation:
  t_end: 5.0                # simulated time [s], > 0 (round(t_end / T) samples)
  output_every: 1           # write every k-th sample to the output CSV (the last sample is always written), >= 1
  profile_every: 10         # with --profile: write the deflection profile every k-th output row, >= 1

initial:                    # initial state; the beam starts at rest and undeformed
  theta: 0.0                # hub angle theta(0) [rad]
  theta_d: 0.0              # hub angular velocity [rad/s]
  w_tip_hat: 0.1            # faulty initial estimate w_hat(l) [m] (Section 5), static tip-load shape

observer:                   # PDE partial-state observer (21)-(26), docs/observer.md
  type: pde                 # pde | modal (Remark 7) | none
  modes: 4                  # modal: number of mode shapes
  kp: 2500.0                # tip position injection gain [1/s^2]: u_ob = -kp z(l) - kd z_t(l)
  kd: 100.0                 # tip velocity injection gain [1/s]
  joint_acceleration: model # model: thdd from (21) with the observer's states | measured
  injection: pd             # pd | paper (our reading of (31)-(32), docs/observer.md)
  epsilon: 0.1              # paper injection: boundary layer of its 1/z_t(l) term [m/s]
  internal_model: plant     # extensions in the observer's model: plant | paper | own (internal_model.*)
  rho_inf: 0.5              # generalised-alpha damping at infinite frequency, [0, 1]
  substeps: 1               # integration steps per sample period

sensors:                    # what the observer and a sampled controller measure (docs/sensors.md)
  type: exact               # exact | noisy: q_hat = (bias + sigma N(0,1)) q per channel (Section 5)
  seed: 1                   # seed of the noise generator (std::mt19937_64)
  bias: 0.95                # multiplicative bias (noisy)
  sigma: 0.1                # std of the multiplicative noise (noisy)
  w3: exact                 # w'''(l): exact | strain_gauge | backward_difference (Remark 3)
  gauge_spacing: 0.05       # strain-gauge spacing dl [m]
  difference_spacing: 0.05  # backward-difference spacing d [m]
  delay: 0                  # measurement delay [samples], >= 0
  quantisation:             # LSB per channel (0 = none): q = lsb round(q / lsb)
    theta: 0                # [rad]
    theta_d: 0              # [rad/s]
    w_tip: 0                # [m]
    w_tip_d: 0              # [m/s]
    w3: 0                   # [1/m^2]
  noise:                    # additive Gaussian noise q + sigma N(0,1) per channel (docs/sensors.md)
    enabled: false
    seed: 2                 # its own generator
    theta: 2.0e-5           # [rad] 17-bit encoder
    theta_d: 4.0e-3         # [rad/s] MEMS rate gyro
    w_tip: 1.0e-5           # [m] optical tip sensor
    w_tip_d: 2.0e-3         # [m/s]
    w3: 2.0e-3              # [1/m^2] strain gauges
  filter:                   # analog anti-alias low-pass per channel, before the sampler (docs/sensors.md)
    theta:
      type: none            # none | butterworth | bessel (both -3 dB at the cut-off)
      order: 2              # 1-4
      cutoff: 200           # [Hz] -3 dB frequency
    theta_d: {type: none, order: 2, cutoff: 200}
    w_tip: {type: none, order: 2, cutoff: 200}
    w_tip_d: {type: none, order: 2, cutoff: 200}
    w3: {type: none, order: 2, cutoff: 200}
    substeps: 8             # plant sub-steps per sample at which the filters read the channels

reference:                  # joint-angle reference theta_r(t)
  type: cosine              # cosine | constant | quintic | spin_up
  amplitude: 0.62           # cosine: a_r [rad] in theta_r = offset + a_r cos(omega t)
  offset: 0.0               # cosine: offset [rad] (smooth start: offset 0.62, amplitude -0.62)
  omega: 2.827433388230814  # cosine: omega_r [rad/s] (0.9 pi)
  value: 0.0                # constant: theta_r [rad]
  start: 0.0                # quintic: start angle theta_0 [rad]
  target: 0.5               # quintic: final angle theta_1 [rad]
  t0: 0.0                   # quintic: start time of the move [s]
  duration: 1.0             # quintic: length of the move [s], > 0
  spin_rate: 4.0            # spin_up: final rate Omega_s [rad/s]
  spin_time: 15.0           # spin_up: spin-up time T_s [s], > 0

controller:
  type: pds                 # none (open loop, see inputs) | pds (the paper's PDS baseline) | mpoc (configs/paper/nominal.yaml) | lqg (docs/lqg.md)
  internal_model: plant     # extensions in MPOC's reduced form: plant | paper | own (internal_model.*)
  pds:                      # PDS gains (paper Section 5)
    kp: 50000               # hub proportional gain k_p [N m/rad]
    kd: 2000                # hub derivative gain k_d [N m s/rad]
    ki: 0                   # hub integral gain k_i [N m/(rad s)] (not in the paper)
    kpw: 50000              # tip proportional gain k_pw
    kdw: 2000               # tip derivative gain k_dw
    ksw: 5                  # tip shear gain k_sw
    continuous: true        # evaluate the law inside the plant residual (true) or sample it every T (false)
  mpoc:                     # MPOC boundary controller (Section 4, Table 2; docs/mpoc.md)
    lambda_theta: 5         # slope of e1 = (thd - thd_r) + lambda_theta (theta - theta_r) [1/s], > 0
    lambda_omega: 5         # slope of e2 = w_t(l) + lambda_omega w(l) [1/s], > 0
    c_f: 0.05               # weight of the distributed deflection energy in V_f (87), >= 0 (0: Remark 14)
    c_delta1: 0.95          # delta1 = c_delta1 sqrt|e1 v1|, >= 0
    c_delta2: 0.9           # delta2 = c_delta2 sqrt|xi0|, >= 0
    zeta1: 0.05             # boundary layer of e1 (Remark 13) [rad/s], >= 0
    zeta2: 0.05             # boundary layer of e2 (Remark 13) [m/s], >= 0
    regularization: saturation  # saturation | tanh | none (no layer: singular at e1 = 0 or e2 = 0)
    d_tau_bound: 0          # bound on the hub input disturbance for the robust term (90) [N m], >= 0
    d_F_bound: 0            # bound on the tip input disturbance for the robust term (98) [N], >= 0
    fault_action: hold      # non-finite input or law: hold the last command | zero
    discretization: auto    # sampled law: auto (implicit when loop.mode is sampled) | explicit (Table 2) | implicit (docs/mpoc-implicit.md)
    reach_min1: 10          # implicit: floor of the row-1 reaching gain [rad/s^2]
    reach_min2: 10          # implicit: floor of the row-2 reaching gain [m/s^2]
    reach_max1: 0           # implicit: bound on the row-1 reaching gain [rad/s^2] (0 = unbounded)
    reach_max2: 0           # implicit: bound on the row-2 reaching gain [m/s^2] (0 = unbounded)
    equivalent_bandwidth: 5 # implicit: low-pass corner of the elastic terms of the equivalent control [Hz] (0 = off)
    drift_bandwidth: 5      # implicit: one-step drift correction corner [Hz] (0 = off)
    root_damping: 0         # implicit: k_b [rad/(s N m)], hub-rate target thd_r + k_b EI (l w'''(l) + w''(0))
    layer_gain_max: 0.5     # implicit: bound g_max on the per-sample layer gain T K / zeta (layer widened to T K / g_max; 0 = unbounded)
    adaptation:             # online estimate of s = [M, s1, s2, m] (16) with the projection (18)
      enabled: false
      gain_M: 0.0001        # adaptation gains Gamma (s_hat' = Gamma e1 d thdd/d s): ~0.5 relative change
      gain_s1: 10           #   per second at e1 = 1 rad/s for the nominal arm (docs/mpoc.md)
      gain_s2: 100
      gain_m: 0.002
      lower: 0.5            # s_l = lower * nominal, in (0, 1]
      upper: 1.5            # s_h = upper * nominal, >= 1
  lqg:                      # discrete LQG with integral action (docs/lqg.md; loop.mode sampled)
    modes: 15               # flexible free-hub modes in the design (plus the rigid mode)
    delay: 1                # computation delay [samples]: 0 | 1
    q_theta: 1.0e6          # weights of the continuous-time cost (docs/config.md)
    q_theta_d: 100
    q_w_tip: 1.0e8
    q_w_tip_d: 1000
    q_energy: 1.0e6         # energy of the kept flexible modes (the beam's interior)
    q_int_theta: 1.0e8      # integral of theta - theta_r (0: no integrator)
    q_int_w_tip: 1.0e9      # integral of w(l) (0: no integrator)
    r_tau: 1.0e-4           # penalty on the hub torque rate
    r_F: 1.0e-4             # penalty on the tip force rate
    outputs: theta,theta_d,w_tip,w_tip_d  # Kalman filter outputs (subset of theta,theta_d,w_tip,w_tip_d,w3_tip)
    sigma_theta: 1.0e-4     # Kalman filter measurement noise std [rad] (5-10x the sensor sigmas, docs/lqg.md)
    sigma_theta_d: 4.0e-2   # [rad/s]
    sigma_w_tip: 1.0e-4     # [m]
    sigma_w_tip_d: 2.0e-2   # [m/s]
    sigma_w3_tip: 0.1       # [1/m^2]
    process_tau: 0.5        # Kalman filter input disturbance std [N m]
    process_F: 2.0          # [N]
    feedforward: true       # reference rdd + gravity feed-forward
    tau_max: 100            # the LQG's own command limits [N m], [N] (0 = none; no wind-up)
    F_max: 400
    model_filters: true     # the design models the sensors' anti-alias filters (sensors.filter.*; docs/lqg.md)

faults:                     # plausibility limits of the real-time path, 0 = unchecked (docs/hardening.md)
  theta_max: 100            # |theta| [rad] beyond: measurement out of range (MPOC fault 4, observer rejects)
  theta_d_max: 1000         # |theta_t| [rad/s] beyond: measurement out of range
  w_tip_max: 0.5            # |w(l)| beyond w_tip_max * plant.length: the observer rejects the sample
  w_tip_d_max: 100          # |w_t(l)| [m/s] beyond: the observer rejects the sample
  estimate_max: 0.5         # max |w_hat| beyond estimate_max * plant.length: diverged (observer 2, MPOC fault 5)

loop:
  mode: sampled             # sampled (Table 2, zero-order hold every T) | continuous (MPOC, observer and plant integrated together)

uncertainty:
  percent: 0                # controller's and observer's rho_A, EI, tip_mass, hub_inertia = plant's x (1 + percent/100)
  arm:                      # the simulated arm's rho_A, EI, tip_mass, hub_inertia = plant's x these factors
    rho_A: 1.0
    EI: 1.0
    tip_mass: 1.0
    hub_inertia: 1.0

actuators:                  # saturation (0 = unlimited); CSV column `saturated`
  tau_max: 0                # [N m]
  F_max: 0                  # [N]
  tau_rate_max: 0           # slew limit per sample [N m/s] (0 = none; sampled laws only)
  F_rate_max: 0             # [N/s]

internal_model:             # the observer's / controller's `own` model extensions (docs/model.md)
  distributed_gravity: false
  kelvin_voigt: 0
  air_damping: 0
  geometric_stiffening: false

inputs:                     # open-loop inputs, used with controller.type none
  tau: 0.0                  # constant hub torque tau [N m]
  F_b: 0.0                  # constant tip force F_b [N]
  file: ""                  # CSV table t,tau,F_b (overrides tau and F_b); relative to this file's directory
  type: auto                # auto (file if set, else constant) | constant | file | chirp | multisine; tau, F_b offset chirp/multisine
  chirp:                    # linear sweep u = offset + A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 duration))), offset only after duration
    amplitude_tau: 1.0      # A of tau [N m]
    amplitude_F_b: 0.0      # A of F_b [N]
    f0: 0.5                 # start frequency [Hz], >= 0
    f1: 20.0                # end frequency [Hz], >= 0, below 1 / (2 sampling.period)
    duration: 1.0           # sweep length [s], > 0
  multisine:                # u = offset + A sum_k sin(2 pi f_k t + phi_k), random phases
    amplitude_tau: 1.0      # A of tau, per component [N m]
    amplitude_F_b: 0.0      # A of F_b, per component [N]
    frequencies: []         # f_k [Hz]; empty: count values spaced linearly from f_min to f_max
    f_min: 1.0              # [Hz], > 0
    f_max: 20.0             # [Hz], >= f_min, below 1 / (2 sampling.period)
    count: 8                # number of components, >= 1
    seed: 1                 # seed of the phases (std::mt19937_64)

disturbance:                # constant disturbances (both controllers)
  d1: 0.0                   # added to the hub equation [N m]
  d2: 0.0                   # added to the tip equation [m/s^2]
  input_ratio: 0.0          # input disturbance d = input_ratio u + (tau, F_b) in B (u + d) (Section 5: 0.02)
  tau: 0.0                  # additive hub input disturbance [N m]
  F_b: 0.0                  # additive tip input disturbance [N]

metrics:                    # the paper's error measures, printed by `run` and written by --summary
  t_from: 3.0               # ATEM / MIM interval start [s] (Table 4: [3, 5])
  t_to: 5.0                 # interval end [s], >= t_from
  tc_fraction: 0.05         # t_c = first time |e1| <= tc_fraction |e1(0)| (Figure 6), in (0, 1)

identify:                   # flexarm-sim identify (docs/identification.md)
  fit: "EI,rho_A,tip_mass,hub_inertia"   # plant parameters to fit (--fit)
  bounds:                   # [lower, upper] per parameter, [] = unbounded (always > 0)
    EI: []
    rho_A: []
    tip_mass: []
    hub_inertia: []
    kelvin_voigt: []
    air_damping: []
  loss: none                # none | huber | cauchy (--loss)
  loss_scale: 1.0           # robust loss scale, normalised residual units (--loss-scale)
  use_w3: false             # also fit w3_tip (--use-w3)
  max_iterations: 50        # Ceres iterations
  function_tolerance: 1.0e-10
  parameter_tolerance: 1.0e-10
  gradient_tolerance: 1.0e-12
  diff_step: 1.0e-3         # central-difference step in ln p (gradient: central)
  floor_factor: 10.0        # stop at the integrator's noise floor: output error = this x (atol + rtol |y|); 0 = off
  gradient: sensitivities   # Jacobian: sensitivities (IDAS forward sensitivities, one simulation) | central (2P simulations)
  max_relative_std: 0.25    # std / estimate above this: not identifiable
  min_sensitivity: 1.0e-6   # RMS normalised output change per unit ln p below this: not identifiable
  initial_trust_region: 1.0e4   # Ceres initial_trust_region_radius
  init: frequency           # frequency: start from the measured modal frequencies | config: plant.* as given
  init_modes: 2             # flexible modes measured and matched by the frequency start
  init_f_min: 0.0           # [Hz] ignore spectral peaks below; 0 = half the start model's first free-hub mode
  starts: 1                 # multi-start: extra starts x U(1 - start_spread, 1 + start_spread) (--starts)
  seed: 1                   # seed of the extra starts
  start_spread: 0.3
  jobs: 1                   # starts fitted in parallel (--jobs)
