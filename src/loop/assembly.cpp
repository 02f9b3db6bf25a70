#include "flexarm/loop/assembly.hpp"

#include <stdexcept>
#include <string>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

namespace flexarm {

SpatialOperator<double> make_operator(const SimulationConfig& cfg, bool /*allow_zero_tip_mass*/) {
  const auto& d = cfg.discretization;
  if (d.method == SpatialMethod::Chebyshev) return ChebyshevOperator<double>(cfg.plant.length, d.nodes);
  return FiniteDifferenceOperator<double>(cfg.plant.length, d.nodes);
}

Reference make_reference(const ReferenceConfig& r) {
  switch (r.type) {
    case Reference::Type::Constant:
      return Reference::constant(r.value);
    case Reference::Type::Quintic:
      return Reference::quintic(r.start, r.target, r.t0, r.duration);
    case Reference::Type::SpinUp:
      return Reference::spin_up(r.spin_rate, r.spin_time);
    case Reference::Type::Cosine:
      break;
  }
  return Reference::cosine(r.amplitude, r.omega, r.offset);
}

Parameters arm_parameters(const SimulationConfig& cfg) {
  Parameters p = cfg.plant;
  p.rho_A *= cfg.uncertainty.arm_rho_A;
  p.EI *= cfg.uncertainty.arm_EI;
  p.tip_mass *= cfg.uncertainty.arm_tip_mass;
  p.hub_inertia *= cfg.uncertainty.arm_hub_inertia;
  return p;
}

Parameters nominal_parameters(const SimulationConfig& cfg) {
  Parameters p = cfg.plant;
  const double f = 1.0 + cfg.uncertainty.percent / 100.0;
  p.rho_A *= f;
  p.EI *= f;
  p.tip_mass *= f;
  p.hub_inertia *= f;
  return p;
}

Model observer_model(const SimulationConfig& cfg) {
  return Model(apply_internal_model(nominal_parameters(cfg), cfg, cfg.observer.internal_model));
}

Model controller_model(const SimulationConfig& cfg) {
  return Model(apply_internal_model(nominal_parameters(cfg), cfg, cfg.controller_internal_model));
}

MpocSettings mpoc_settings(const SimulationConfig& cfg) {
  MpocSettings s = cfg.mpoc.settings;
  // auto: the implicit form where the law is sampled (the validator rejects implicit + continuous)
  const MpocDiscretizationChoice d = cfg.mpoc.discretization;
  const bool implicit = d == MpocDiscretizationChoice::Implicit ||
                        (d == MpocDiscretizationChoice::Auto && cfg.loop_mode == LoopMode::Sampled);
  s.discretization = implicit ? MpocDiscretization::Implicit : MpocDiscretization::Explicit;
  s.limits = cfg.faults;
  return s;
}

ObserverSettings observer_settings(const SimulationConfig& cfg) {
  ObserverSettings os = cfg.observer.settings;
  os.limits = cfg.faults;
  return os;
}

namespace {
// the continuous PDS runs inside the plant residual: the path runs no sampled law for it
ControllerKind controller_kind(const SimulationConfig& cfg) {
  if (cfg.controller == ControllerKind::Pds && cfg.pds.continuous) return ControllerKind::External;
  return cfg.controller;
}

OpenLoopSettings open_loop_settings(const InputsConfig& in) {
  OpenLoopSettings s;
  s.tau = in.tau;
  s.F_b = in.F_b;
  if (in.type == InputsType::Chirp) s.excitation = Excitation::chirp(in.chirp, in.tau, in.F_b);
  if (in.type == InputsType::Multisine) s.excitation = Excitation::multisine(in.multisine, in.tau, in.F_b);
  if (!in.file.empty()) s.table = InputTable::read(in.file);  // used when there is no excitation
  return s;
}
}  // namespace

RealTimePathSettings realtime_settings(const SimulationConfig& cfg) {
  RealTimePathSettings s;
  s.observer = cfg.observer.type;
  s.observer_settings = observer_settings(cfg);
  s.controller = controller_kind(cfg);
  // the chosen controller's settings (loop/block_kind.hpp, FLEXARM_CONTROLLERS: from_config)
  switch (s.controller) {
#define FLEXARM_CONTROLLER_SETTINGS(kind, word, block, settings, member, from_config) \
  case ControllerKind::kind:                                                        \
    s.member = from_config;                                                         \
    break;
    FLEXARM_CONTROLLERS(FLEXARM_CONTROLLER_SETTINGS)
#undef FLEXARM_CONTROLLER_SETTINGS
    case ControllerKind::External:  // a law inside the plant residual: no sampled controller
      break;
  }
  s.sensors = cfg.sensors;
  s.actuators = cfg.actuators;
  return s;
}

Eigen::VectorXd initial_estimate(const SimulationConfig& cfg, const SpatialOperator<double>& op) {
  return tip_load_shape(op, cfg.w_tip_hat0);
}

ActuatorPath actuator_path(const SimulationConfig& cfg) {
  return ActuatorPath{cfg.actuators.tau_max, cfg.actuators.F_max, cfg.disturbance.input_ratio, cfg.disturbance.tau,
                      cfg.disturbance.F_b};
}

InputDisturbance input_disturbance(const SimulationConfig& cfg) {
  return InputDisturbance{cfg.disturbance.input_ratio, cfg.disturbance.tau, cfg.disturbance.F_b};
}

template RealTimePath<Eigen::Dynamic> make_realtime_path(const SimulationConfig&,
                                                         const SpatialOperator<double, Eigen::Dynamic>&);

}  // namespace flexarm
