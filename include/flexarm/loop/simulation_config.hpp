#pragma once
/// @file simulation_config.hpp
/// Everything a closed-loop run needs, as plain data. Every field has the paper's default;
/// the YAML loader (io/config_loader.hpp) fills it and validates ranges. Key names in the
/// comments are the YAML keys (docs/config.md). Every enumerated option is an enum here: the
/// loader turns the YAML words into them once (and back, in dump_config), so no code below it
/// compares strings.
#include <string>
#include <vector>
// settings headers only (the blocks' *_settings.hpp): the configuration is plain data, and a unit
// that reads it does not parse the blocks (docs/architecture.md, "Build integration")
#include "flexarm/control/actuator_limits.hpp"
#include "flexarm/control/excitation.hpp"
#include "flexarm/control/lqg_settings.hpp"
#include "flexarm/control/mpoc_settings.hpp"
#include "flexarm/control/pds_settings.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/block_kind.hpp"
#include "flexarm/loop/identify_config.hpp"
#include "flexarm/model/parameters.hpp"
#include "flexarm/observer/observer_settings.hpp"
#include "flexarm/operators/spatial_method.hpp"
#include "flexarm/plant/integrator_settings.hpp"
#include "flexarm/sensors/sensor_settings.hpp"

namespace flexarm {

/// inputs.type: auto (file if inputs.file is set, else constant) | constant | file | chirp | multisine.
enum class InputsType { Auto, Constant, File, Chirp, Multisine };
/// controller.mpoc.discretization: auto (implicit when loop.mode is sampled; the continuous loop
/// evaluates the continuous law) | explicit (Table 2 literally) | implicit (docs/mpoc-implicit.md).
enum class MpocDiscretizationChoice { Auto, Explicit, Implicit };
/// observer.internal_model / controller.internal_model: plant (the plant's extensions) | paper
/// (none) | own (internal_model.*); docs/model.md.
enum class InternalModel { Plant, Paper, Own };
/// plant.hub: free | prescribed (theta(t) = the reference, controller none).
enum class HubMode { Free, Prescribed };
/// loop.mode: sampled (Table 2: observer and controller once per period T, zero-order hold) |
/// continuous (plant, observer and controller integrated together by IDA; MPOC only).
enum class LoopMode { Sampled, Continuous };

struct DiscretizationConfig {
  SpatialMethod method = SpatialMethod::Chebyshev;  ///< discretization.method
  int nodes = 20;                    ///< discretization.nodes: unknown nodes N (grid has N+1 points incl. the clamped root)
};

struct ReferenceConfig {
  Reference::Type type = Reference::Type::Cosine;  ///< reference.type: cosine | constant | quintic | spin_up
  double amplitude = 0.62;      ///< reference.amplitude a_r [rad] (cosine)
  double omega = 2.827433388230814;  ///< reference.omega omega_r [rad/s] (cosine; 0.9 pi)
  double offset = 0.0;          ///< reference.offset c [rad] (cosine: theta_r = c + a_r cos(omega t))
  double value = 0.0;           ///< reference.value [rad] (constant)
  double start = 0.0;           ///< reference.start theta_0 [rad] (quintic)
  double target = 0.5;          ///< reference.target theta_1 [rad] (quintic)
  double t0 = 0.0;              ///< reference.t0 [s] (quintic move start)
  double duration = 1.0;        ///< reference.duration [s] (quintic move length)
  double spin_rate = 4.0;       ///< reference.spin_rate [rad/s] (spin_up: final rate Omega_s)
  double spin_time = 15.0;      ///< reference.spin_time [s] (spin_up: duration T_s of the spin-up)
};

/// controller.pds.*: the block's gains (control/pds.hpp) and how the simulation runs the law.
struct PdsConfig : PdsSettings {
  bool continuous = true;  ///< controller.pds.continuous: evaluate inside the plant residual
};

struct InputsConfig {
  double tau = 0.0;   ///< inputs.tau [N m] (controller.type none)
  double F_b = 0.0;   ///< inputs.F_b [N]
  std::string file;   ///< inputs.file: CSV table t,tau,F_b (linear interpolation; held after the last row)
  InputsType type = InputsType::Auto;  ///< inputs.type
  ChirpConfig chirp;          ///< inputs.chirp.* (type chirp; offset by tau, F_b)
  MultisineConfig multisine;  ///< inputs.multisine.* (type multisine; offset by tau, F_b)
};

struct DisturbanceConfig {
  double d1 = 0.0;  ///< disturbance.d1 [N m], added to the hub equation (11)
  double d2 = 0.0;  ///< disturbance.d2 [m/s^2], added to the tip equation (13)
  /// Input disturbance of (71), B (u + d) with d = input_ratio u + [tau, F_b] (Section 5: 0.02 u):
  /// the actuators deliver (1 + input_ratio) u + the additive term; controller and observer see u.
  double input_ratio = 0.0;  ///< disturbance.input_ratio
  double tau = 0.0;          ///< disturbance.tau [N m] (additive)
  double F_b = 0.0;          ///< disturbance.F_b [N] (additive)
};

/// MPOC (controller.mpoc.*): the block's settings (regularization and fault_action included)
/// and the discretization choice, which the assembly resolves with loop.mode.
struct MpocConfig {
  MpocSettings settings;  ///< lambda_theta, lambda_omega, c_f, ..., regularization, fault_hold
  MpocDiscretizationChoice discretization = MpocDiscretizationChoice::Auto;  ///< controller.mpoc.discretization
};

/// Parametric uncertainty: the controller's and observer's nominal model is the plant's with
/// rho_A, EI, tip_mass and hub_inertia scaled by (1 + percent / 100) (uncertainty.percent).
/// The simulated arm is the plant's with those four scaled by the uncertainty.arm.* factors
/// (loop/assembly.hpp arm_parameters): a Monte-Carlo study draws them to vary the arm while the
/// controller and observer keep their design model (docs/sweeps.md).
struct UncertaintyConfig {
  double percent = 0.0;
  double arm_rho_A = 1.0, arm_EI = 1.0, arm_tip_mass = 1.0, arm_hub_inertia = 1.0;
};


/// The extension switches of the observer's and controller's own model (internal_model.*),
/// used by observer.internal_model / controller.internal_model = own (docs/model.md).
struct InternalModelConfig {
  bool distributed_gravity = false;   ///< internal_model.distributed_gravity
  double kelvin_voigt = 0.0;          ///< internal_model.kelvin_voigt [s]
  double air_damping = 0.0;           ///< internal_model.air_damping [N s/m^2]
  bool geometric_stiffening = false;  ///< internal_model.geometric_stiffening
};

/// Observer selection and gains (observer.*).
struct ObserverConfig {
  ObserverKind type = ObserverKind::Pde;  ///< observer.type: pde | modal | none (none: no estimator runs)
  /// observer.kp, kd, rho_inf, substeps, modes, epsilon; observer.joint_acceleration (model |
  /// measured: settings.thdd_from_model) and observer.injection (pd | paper: settings.paper_injection)
  ObserverSettings settings;
  InternalModel internal_model = InternalModel::Plant;  ///< observer.internal_model
};

/// Interval and threshold of the paper's error measures (loop/metrics.hpp).
struct MetricsSettings {
  double t_from = 3.0;        ///< metrics.t_from [s] (Table 4: 3)
  double t_to = 5.0;          ///< metrics.t_to [s] (Table 4: 5)
  double tc_fraction = 0.05;  ///< metrics.tc_fraction: t_c when |e1| <= fraction |e1(0)| (Figure 6: 0.05)
};

struct SimulationConfig {
  Parameters plant;                ///< plant.rho_A, plant.EI, plant.length, plant.tip_mass, plant.hub_inertia, plant.gravity, extensions
  HubMode hub = HubMode::Free;     ///< plant.hub
  DiscretizationConfig discretization;
  IntegratorSettings integrator;   ///< integrator.rtol, integrator.atol, integrator.max_order, integrator.max_steps
  double sampling_period = 1e-3;   ///< sampling.period T [s]
  double t_end = 5.0;              ///< simulation.t_end [s]
  int output_every = 1;            ///< simulation.output_every: write every k-th sample
  int profile_every = 10;          ///< simulation.profile_every: profile CSV decimation (samples)
  double theta0 = 0.0;             ///< initial.theta [rad]
  double theta_d0 = 0.0;           ///< initial.theta_d [rad/s]
  double w_tip_hat0 = 0.10;        ///< initial.w_tip_hat [m]: faulty initial estimate (Section 5), tip-load shape
  ObserverConfig observer;
  SensorSettings sensors;          ///< sensors.*: what the observer and a sampled controller measure
  ReferenceConfig reference;
  ControllerKind controller = ControllerKind::Pds;  ///< controller.type: none | pds | mpoc | lqg
  InternalModel controller_internal_model = InternalModel::Plant;  ///< controller.internal_model (MPOC)
  InternalModelConfig internal_model;  ///< internal_model.*: the switches of the `own` internal model
  PdsConfig pds;
  MpocConfig mpoc;
  LqgSettings lqg;                 ///< controller.lqg.* (control/lqg.hpp, docs/lqg.md)
  std::string lqg_outputs = "theta,theta_d,w_tip,w_tip_d";  ///< controller.lqg.outputs (parsed into LqgSettings::outputs by lqg_settings())
  LoopMode loop_mode = LoopMode::Sampled;  ///< loop.mode
  UncertaintyConfig uncertainty;
  ActuatorLimitSettings actuators;  ///< actuators.*: saturation and rate limits (CSV column `saturated`)
  MetricsSettings metrics;
  InputsConfig inputs;
  DisturbanceConfig disturbance;
  IdentifyConfig identify;         ///< identify.*: flexarm-sim identify (docs/identification.md)
  FaultLimits faults;              ///< faults.*: plausible measurement / estimate ranges (docs/hardening.md)
};

/// The LQG settings of a config: cfg.lqg with controller.lqg.outputs parsed (throws naming the key).
inline LqgSettings lqg_settings(const SimulationConfig& cfg) {
  LqgSettings s = cfg.lqg;
  s.outputs = parse_lqg_outputs(cfg.lqg_outputs);
  // the design's model of the sensors' anti-alias filters: those of the config's sensors
  // (controller.lqg.model_filters false: the ideal samplers of the design without them)
  for (int k = 0; k < kSensorChannels; ++k) s.filter[k] = cfg.lqg.model_filters ? cfg.sensors.filter[k] : AnalogFilterSettings{};
  return s;
}

/// An internal model's extension switches (observer.internal_model, controller.internal_model):
/// "plant" keeps those of p (the plant's), "paper" switches every extension off, "own" takes
/// internal_model.*. The physical parameters of p are kept (uncertainty.percent applies to them).
inline Parameters apply_internal_model(Parameters p, const SimulationConfig& cfg, InternalModel which) {
  if (which == InternalModel::Paper) {
    p.distributed_gravity = false;
    p.kelvin_voigt = 0;
    p.air_damping = 0;
    p.geometric_stiffening = false;
  } else if (which == InternalModel::Own) {
    const InternalModelConfig& im = cfg.internal_model;
    p.distributed_gravity = im.distributed_gravity;
    p.kelvin_voigt = im.kelvin_voigt;
    p.air_damping = im.air_damping;
    p.geometric_stiffening = im.geometric_stiffening;
  }
  return p;
}

}  // namespace flexarm
