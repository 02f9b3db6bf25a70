#include "flexarm/loop/assembly.hpp"

#include <stdexcept>
#include <string>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

namespace flexarm {

SpatialOperator<double> make_operator(const SimulationConfig& cfg, bool /*allow_zero_tip_mass*/) {
  const auto& d = cfg.discretization;
  if (d.method == "chebyshev") return ChebyshevOperator<double>(cfg.plant.length, d.nodes);
  if (d.method == "fd") return FiniteDifferenceOperator<double>(cfg.plant.length, d.nodes);
  throw std::invalid_argument("discretization.method must be 'chebyshev' or 'fd' (got '" + d.method + "')");
}

Reference make_reference(const ReferenceConfig& r) {
  if (r.type == "cosine") return Reference::cosine(r.amplitude, r.omega, r.offset);
  if (r.type == "constant") return Reference::constant(r.value);
  if (r.type == "quintic") return Reference::quintic(r.start, r.target, r.t0, r.duration);
  if (r.type == "spin_up") return Reference::spin_up(r.spin_rate, r.spin_time);
  throw std::invalid_argument("reference.type must be 'cosine', 'constant', 'quintic' or 'spin_up' (got '" + r.type + "')");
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
  const std::string& r = cfg.mpoc.regularization;
  if (r == "saturation") s.regularization = Regularization::Saturation;
  else if (r == "tanh") s.regularization = Regularization::Tanh;
  else if (r == "none") s.regularization = Regularization::None;
  else throw std::invalid_argument("controller.mpoc.regularization must be 'saturation', 'tanh' or 'none' (got '" + r + "')");
  if (cfg.mpoc.fault_action != "hold" && cfg.mpoc.fault_action != "zero")
    throw std::invalid_argument("controller.mpoc.fault_action must be 'hold' or 'zero' (got '" + cfg.mpoc.fault_action + "')");
  s.fault_hold = cfg.mpoc.fault_action == "hold";
  const std::string& d = cfg.mpoc.discretization;
  if (d == "implicit" || (d == "auto" && cfg.loop_mode == "sampled")) s.discretization = MpocDiscretization::Implicit;
  else if (d == "explicit" || d == "auto") s.discretization = MpocDiscretization::Explicit;
  else throw std::invalid_argument("controller.mpoc.discretization must be 'auto', 'explicit' or 'implicit' (got '" + d + "')");
  if (s.discretization == MpocDiscretization::Implicit && cfg.loop_mode != "sampled")
    throw std::invalid_argument("controller.mpoc.discretization: 'implicit' is a sampled law: needs loop.mode 'sampled'");
  s.limits = cfg.faults;
  return s;
}

ObserverSettings observer_settings(const SimulationConfig& cfg) {
  ObserverSettings os = cfg.observer.settings;
  os.thdd_from_model = cfg.observer.joint_acceleration == "model";
  os.paper_injection = cfg.observer.injection == "paper";
  os.limits = cfg.faults;
  return os;
}

namespace {
ObserverKind observer_kind(const std::string& t) {
  if (t == "pde") return ObserverKind::Pde;
  if (t == "modal") return ObserverKind::Modal;
  if (t == "none") return ObserverKind::None;
  throw std::invalid_argument("observer.type must be 'pde', 'modal' or 'none' (got '" + t + "')");
}

ControllerKind controller_kind(const SimulationConfig& cfg) {
  if (cfg.controller == "mpoc") return ControllerKind::Mpoc;
  if (cfg.controller == "pds") return cfg.pds.continuous ? ControllerKind::External : ControllerKind::Pds;
  if (cfg.controller == "lqg") return ControllerKind::Lqg;
  if (cfg.controller == "none") return ControllerKind::None;
  throw std::invalid_argument("controller.type must be 'none', 'pds', 'mpoc' or 'lqg' (got '" + cfg.controller + "')");
}

OpenLoopSettings open_loop_settings(const InputsConfig& in) {
  OpenLoopSettings s;
  s.tau = in.tau;
  s.F_b = in.F_b;
  if (in.type == "chirp") s.excitation = Excitation::chirp(in.chirp, in.tau, in.F_b);
  if (in.type == "multisine") s.excitation = Excitation::multisine(in.multisine, in.tau, in.F_b);
  if (!in.file.empty()) s.table = InputTable::read(in.file);  // used when there is no excitation
  return s;
}
}  // namespace

RealTimePathSettings realtime_settings(const SimulationConfig& cfg) {
  RealTimePathSettings s;
  s.observer = observer_kind(cfg.observer.type);
  s.observer_settings = observer_settings(cfg);
  s.controller = controller_kind(cfg);
  if (s.controller == ControllerKind::Mpoc) s.mpoc = mpoc_settings(cfg);
  s.pds = cfg.pds;
  if (s.controller == ControllerKind::Lqg) s.lqg = lqg_settings(cfg);
  if (s.controller == ControllerKind::None) s.open_loop = open_loop_settings(cfg.inputs);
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

}  // namespace flexarm
