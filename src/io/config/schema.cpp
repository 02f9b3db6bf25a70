// The configuration schema (src/io/config/schema.hpp): the table of every key, and the text
// helpers the loader and the validator share.
#include "io/config/schema.hpp"

#include "flexarm/loop/block_kind.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace flexarm::config {

#define FLEXARM_FIELD(PATH, KIND, MEMBER) \
  Field { PATH, Kind::KIND, [](SimulationConfig& c) -> void* { return &(c.MEMBER); } }
// an enum (or bool) member and the words that stand for its values
#define FLEXARM_CHOICE(PATH, MEMBER, ...)                                                             \
  Field {                                                                                           \
    PATH, Kind::Choice, [](SimulationConfig& c) -> void* { return &(c.MEMBER); },                   \
        &ChoiceAccess<std::decay_t<decltype(std::declval<SimulationConfig&>().MEMBER)>>::read,      \
        &ChoiceAccess<std::decay_t<decltype(std::declval<SimulationConfig&>().MEMBER)>>::write, __VA_ARGS__ \
  }

namespace {
template <class E>
constexpr int v(E e) {
  return static_cast<int>(e);
}
// controller.type: the registered controllers' words (loop/block_kind.hpp, FLEXARM_CONTROLLERS)
std::vector<Choice> controller_words() {
#define FLEXARM_CONTROLLER_WORD(kind, word, block, settings, member, from_config) {word, v(ControllerKind::kind)},
  return {FLEXARM_CONTROLLERS(FLEXARM_CONTROLLER_WORD)};
#undef FLEXARM_CONTROLLER_WORD
}
std::vector<Choice> internal_models() {
  return {{"plant", v(InternalModel::Plant)}, {"paper", v(InternalModel::Paper)}, {"own", v(InternalModel::Own)}};
}
}  // namespace

const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      FLEXARM_FIELD("plant.rho_A", Real, plant.rho_A),
      FLEXARM_FIELD("plant.EI", Real, plant.EI),
      FLEXARM_FIELD("plant.length", Real, plant.length),
      FLEXARM_FIELD("plant.tip_mass", Real, plant.tip_mass),
      FLEXARM_FIELD("plant.hub_inertia", Real, plant.hub_inertia),
      FLEXARM_FIELD("plant.gravity", Real, plant.gravity),
      FLEXARM_FIELD("plant.distributed_gravity", Bool, plant.distributed_gravity),
      FLEXARM_FIELD("plant.kelvin_voigt", Real, plant.kelvin_voigt),
      FLEXARM_FIELD("plant.air_damping", Real, plant.air_damping),
      FLEXARM_FIELD("plant.geometric_stiffening", Bool, plant.geometric_stiffening),
      FLEXARM_CHOICE("plant.hub", hub, {{"free", v(HubMode::Free)}, {"prescribed", v(HubMode::Prescribed)}}),
      FLEXARM_CHOICE("plant.model", integrator.model, {{"full", v(PlantModel::Full)}, {"modal", v(PlantModel::Modal)}}),
      FLEXARM_FIELD("plant.modes", Int, integrator.modes),
      FLEXARM_CHOICE("discretization.method", discretization.method, {{"chebyshev", v(SpatialMethod::Chebyshev)}, {"fd", v(SpatialMethod::FiniteDifference)}}),
      FLEXARM_FIELD("discretization.nodes", Int, discretization.nodes),
      FLEXARM_CHOICE("integrator.type", integrator.type, {{"ida", v(IntegratorType::Ida)}, {"generalized_alpha", v(IntegratorType::GeneralizedAlpha)}, {"exponential", v(IntegratorType::Exponential)}, {"auto", v(IntegratorType::Auto)}}),
      FLEXARM_FIELD("integrator.exp_max_level", Int, integrator.exp_max_level),
      FLEXARM_FIELD("integrator.exp_max_substep", Real, integrator.exp_max_substep),
      FLEXARM_FIELD("integrator.step", Real, integrator.step),
      FLEXARM_FIELD("integrator.rho_inf", Real, integrator.rho_inf),
      FLEXARM_FIELD("integrator.rtol", Real, integrator.rtol),
      FLEXARM_FIELD("integrator.atol", Real, integrator.atol),
      FLEXARM_FIELD("integrator.max_order", Int, integrator.max_order),
      FLEXARM_FIELD("integrator.max_steps", Long, integrator.max_steps),
      FLEXARM_FIELD("integrator.velocity_atol_scale", Real, integrator.velocity_atol_scale),
      FLEXARM_FIELD("integrator.error_test_positions_only", Bool, integrator.error_test_positions_only),
      FLEXARM_FIELD("sampling.period", Real, sampling_period),
      FLEXARM_FIELD("simulation.t_end", Real, t_end),
      FLEXARM_FIELD("simulation.output_every", Int, output_every),
      FLEXARM_FIELD("simulation.profile_every", Int, profile_every),
      FLEXARM_FIELD("initial.theta", Real, theta0),
      FLEXARM_FIELD("initial.theta_d", Real, theta_d0),
      FLEXARM_FIELD("initial.w_tip_hat", Real, w_tip_hat0),
      FLEXARM_CHOICE("observer.type", observer.type, {{"pde", v(ObserverKind::Pde)}, {"modal", v(ObserverKind::Modal)}, {"none", v(ObserverKind::None)}}),
      FLEXARM_FIELD("observer.modes", Int, observer.settings.modes),
      FLEXARM_FIELD("observer.kp", Real, observer.settings.kp),
      FLEXARM_FIELD("observer.kd", Real, observer.settings.kd),
      FLEXARM_FIELD("observer.rho_inf", Real, observer.settings.rho_inf),
      FLEXARM_FIELD("observer.substeps", Int, observer.settings.substeps),
      FLEXARM_CHOICE("observer.joint_acceleration", observer.settings.thdd_from_model, {{"model", 1}, {"measured", 0}}),
      FLEXARM_CHOICE("observer.injection", observer.settings.paper_injection, {{"pd", 0}, {"paper", 1}}),
      FLEXARM_FIELD("observer.epsilon", Real, observer.settings.epsilon),
      FLEXARM_CHOICE("observer.internal_model", observer.internal_model, internal_models()),
      FLEXARM_CHOICE("sensors.type", sensors.type, {{"exact", v(SensorType::Exact)}, {"noisy", v(SensorType::Noisy)}}),
      FLEXARM_FIELD("sensors.seed", Seed, sensors.seed),
      FLEXARM_FIELD("sensors.bias", Real, sensors.bias),
      FLEXARM_FIELD("sensors.sigma", Real, sensors.sigma),
      FLEXARM_CHOICE("sensors.w3", sensors.w3, {{"exact", v(W3Source::Exact)}, {"strain_gauge", v(W3Source::StrainGauge)}, {"backward_difference", v(W3Source::BackwardDifference)}}),
      FLEXARM_FIELD("sensors.gauge_spacing", Real, sensors.gauge_spacing),
      FLEXARM_FIELD("sensors.difference_spacing", Real, sensors.difference_spacing),
      FLEXARM_FIELD("sensors.delay", Int, sensors.delay),
      FLEXARM_FIELD("sensors.quantisation.theta", Real, sensors.lsb_theta),
      FLEXARM_FIELD("sensors.quantisation.theta_d", Real, sensors.lsb_theta_d),
      FLEXARM_FIELD("sensors.quantisation.w_tip", Real, sensors.lsb_w_tip),
      FLEXARM_FIELD("sensors.quantisation.w_tip_d", Real, sensors.lsb_w_tip_d),
      FLEXARM_FIELD("sensors.quantisation.w3", Real, sensors.lsb_w3),
      FLEXARM_FIELD("sensors.noise.enabled", Bool, sensors.additive),
      FLEXARM_FIELD("sensors.noise.seed", Seed, sensors.noise_seed),
      FLEXARM_FIELD("sensors.noise.theta", Real, sensors.sigma_theta),
      FLEXARM_FIELD("sensors.noise.theta_d", Real, sensors.sigma_theta_d),
      FLEXARM_FIELD("sensors.noise.w_tip", Real, sensors.sigma_w_tip),
      FLEXARM_FIELD("sensors.noise.w_tip_d", Real, sensors.sigma_w_tip_d),
      FLEXARM_FIELD("sensors.noise.w3", Real, sensors.sigma_w3),
      FLEXARM_CHOICE("sensors.filter.theta.type", sensors.filter[0].type, {{"none", v(AnalogFilterType::None)}, {"butterworth", v(AnalogFilterType::Butterworth)}, {"bessel", v(AnalogFilterType::Bessel)}}),
      FLEXARM_FIELD("sensors.filter.theta.order", Int, sensors.filter[0].order),
      FLEXARM_FIELD("sensors.filter.theta.cutoff", Real, sensors.filter[0].cutoff_hz),
      FLEXARM_CHOICE("sensors.filter.theta_d.type", sensors.filter[1].type, {{"none", v(AnalogFilterType::None)}, {"butterworth", v(AnalogFilterType::Butterworth)}, {"bessel", v(AnalogFilterType::Bessel)}}),
      FLEXARM_FIELD("sensors.filter.theta_d.order", Int, sensors.filter[1].order),
      FLEXARM_FIELD("sensors.filter.theta_d.cutoff", Real, sensors.filter[1].cutoff_hz),
      FLEXARM_CHOICE("sensors.filter.w_tip.type", sensors.filter[2].type, {{"none", v(AnalogFilterType::None)}, {"butterworth", v(AnalogFilterType::Butterworth)}, {"bessel", v(AnalogFilterType::Bessel)}}),
      FLEXARM_FIELD("sensors.filter.w_tip.order", Int, sensors.filter[2].order),
      FLEXARM_FIELD("sensors.filter.w_tip.cutoff", Real, sensors.filter[2].cutoff_hz),
      FLEXARM_CHOICE("sensors.filter.w_tip_d.type", sensors.filter[3].type, {{"none", v(AnalogFilterType::None)}, {"butterworth", v(AnalogFilterType::Butterworth)}, {"bessel", v(AnalogFilterType::Bessel)}}),
      FLEXARM_FIELD("sensors.filter.w_tip_d.order", Int, sensors.filter[3].order),
      FLEXARM_FIELD("sensors.filter.w_tip_d.cutoff", Real, sensors.filter[3].cutoff_hz),
      FLEXARM_CHOICE("sensors.filter.w3.type", sensors.filter[4].type, {{"none", v(AnalogFilterType::None)}, {"butterworth", v(AnalogFilterType::Butterworth)}, {"bessel", v(AnalogFilterType::Bessel)}}),
      FLEXARM_FIELD("sensors.filter.w3.order", Int, sensors.filter[4].order),
      FLEXARM_FIELD("sensors.filter.w3.cutoff", Real, sensors.filter[4].cutoff_hz),
      FLEXARM_FIELD("sensors.filter.substeps", Int, sensors.filter_substeps),
      FLEXARM_CHOICE("reference.type", reference.type, {{"cosine", v(Reference::Type::Cosine)}, {"constant", v(Reference::Type::Constant)}, {"quintic", v(Reference::Type::Quintic)}, {"spin_up", v(Reference::Type::SpinUp)}}),
      FLEXARM_FIELD("reference.amplitude", Real, reference.amplitude),
      FLEXARM_FIELD("reference.omega", Real, reference.omega),
      FLEXARM_FIELD("reference.offset", Real, reference.offset),
      FLEXARM_FIELD("reference.value", Real, reference.value),
      FLEXARM_FIELD("reference.start", Real, reference.start),
      FLEXARM_FIELD("reference.target", Real, reference.target),
      FLEXARM_FIELD("reference.t0", Real, reference.t0),
      FLEXARM_FIELD("reference.duration", Real, reference.duration),
      FLEXARM_FIELD("reference.spin_rate", Real, reference.spin_rate),
      FLEXARM_FIELD("reference.spin_time", Real, reference.spin_time),
      FLEXARM_CHOICE("controller.type", controller, controller_words()),
      FLEXARM_CHOICE("controller.internal_model", controller_internal_model, internal_models()),
      FLEXARM_FIELD("controller.pds.kp", Real, pds.kp),
      FLEXARM_FIELD("controller.pds.kd", Real, pds.kd),
      FLEXARM_FIELD("controller.pds.ki", Real, pds.ki),
      FLEXARM_FIELD("controller.pds.kpw", Real, pds.kpw),
      FLEXARM_FIELD("controller.pds.kdw", Real, pds.kdw),
      FLEXARM_FIELD("controller.pds.ksw", Real, pds.ksw),
      FLEXARM_FIELD("controller.pds.continuous", Bool, pds.continuous),
      FLEXARM_FIELD("controller.lqg.modes", Int, lqg.modes),
      FLEXARM_FIELD("controller.lqg.delay", Int, lqg.delay),
      FLEXARM_FIELD("controller.lqg.q_theta", Real, lqg.q_theta),
      FLEXARM_FIELD("controller.lqg.q_theta_d", Real, lqg.q_theta_d),
      FLEXARM_FIELD("controller.lqg.q_w_tip", Real, lqg.q_w_tip),
      FLEXARM_FIELD("controller.lqg.q_w_tip_d", Real, lqg.q_w_tip_d),
      FLEXARM_FIELD("controller.lqg.q_energy", Real, lqg.q_energy),
      FLEXARM_FIELD("controller.lqg.q_int_theta", Real, lqg.q_int_theta),
      FLEXARM_FIELD("controller.lqg.q_int_w_tip", Real, lqg.q_int_w_tip),
      FLEXARM_FIELD("controller.lqg.r_tau", Real, lqg.r_tau),
      FLEXARM_FIELD("controller.lqg.r_F", Real, lqg.r_F),
      FLEXARM_FIELD("controller.lqg.sigma_theta", Real, lqg.sigma_theta),
      FLEXARM_FIELD("controller.lqg.sigma_theta_d", Real, lqg.sigma_theta_d),
      FLEXARM_FIELD("controller.lqg.sigma_w_tip", Real, lqg.sigma_w_tip),
      FLEXARM_FIELD("controller.lqg.sigma_w_tip_d", Real, lqg.sigma_w_tip_d),
      FLEXARM_FIELD("controller.lqg.sigma_w3_tip", Real, lqg.sigma_w3_tip),
      FLEXARM_FIELD("controller.lqg.process_tau", Real, lqg.process_tau),
      FLEXARM_FIELD("controller.lqg.process_F", Real, lqg.process_F),
      FLEXARM_FIELD("controller.lqg.feedforward", Bool, lqg.feedforward),
      FLEXARM_FIELD("controller.lqg.outputs", String, lqg_outputs),
      FLEXARM_FIELD("controller.lqg.tau_max", Real, lqg.tau_max),
      FLEXARM_FIELD("controller.lqg.F_max", Real, lqg.F_max),
      FLEXARM_FIELD("controller.lqg.model_filters", Bool, lqg.model_filters),
      FLEXARM_FIELD("controller.mpoc.lambda_theta", Real, mpoc.settings.lambda_theta),
      FLEXARM_FIELD("controller.mpoc.lambda_omega", Real, mpoc.settings.lambda_omega),
      FLEXARM_FIELD("controller.mpoc.c_f", Real, mpoc.settings.c_f),
      FLEXARM_FIELD("controller.mpoc.c_delta1", Real, mpoc.settings.c_delta1),
      FLEXARM_FIELD("controller.mpoc.c_delta2", Real, mpoc.settings.c_delta2),
      FLEXARM_FIELD("controller.mpoc.zeta1", Real, mpoc.settings.zeta1),
      FLEXARM_FIELD("controller.mpoc.zeta2", Real, mpoc.settings.zeta2),
      FLEXARM_CHOICE("controller.mpoc.regularization", mpoc.settings.regularization, {{"saturation", v(Regularization::Saturation)}, {"tanh", v(Regularization::Tanh)}, {"none", v(Regularization::None)}}),
      FLEXARM_FIELD("controller.mpoc.d_tau_bound", Real, mpoc.settings.d_tau_bound),
      FLEXARM_FIELD("controller.mpoc.d_F_bound", Real, mpoc.settings.d_F_bound),
      FLEXARM_CHOICE("controller.mpoc.fault_action", mpoc.settings.fault_hold, {{"hold", 1}, {"zero", 0}}),
      FLEXARM_CHOICE("controller.mpoc.discretization", mpoc.discretization, {{"auto", v(MpocDiscretizationChoice::Auto)}, {"explicit", v(MpocDiscretizationChoice::Explicit)}, {"implicit", v(MpocDiscretizationChoice::Implicit)}}),
      FLEXARM_FIELD("controller.mpoc.reach_min1", Real, mpoc.settings.reach_min1),
      FLEXARM_FIELD("controller.mpoc.reach_min2", Real, mpoc.settings.reach_min2),
      FLEXARM_FIELD("controller.mpoc.reach_max1", Real, mpoc.settings.reach_max1),
      FLEXARM_FIELD("controller.mpoc.layer_gain_max", Real, mpoc.settings.layer_gain_max),
      FLEXARM_FIELD("controller.mpoc.reach_max2", Real, mpoc.settings.reach_max2),
      FLEXARM_FIELD("controller.mpoc.equivalent_bandwidth", Real, mpoc.settings.equivalent_bandwidth),
      FLEXARM_FIELD("controller.mpoc.drift_bandwidth", Real, mpoc.settings.drift_bandwidth),
      FLEXARM_FIELD("controller.mpoc.root_damping", Real, mpoc.settings.root_damping),
      FLEXARM_FIELD("controller.mpoc.adaptation.enabled", Bool, mpoc.settings.adaptation.enabled),
      FLEXARM_FIELD("controller.mpoc.adaptation.gain_M", Real, mpoc.settings.adaptation.gain[0]),
      FLEXARM_FIELD("controller.mpoc.adaptation.gain_s1", Real, mpoc.settings.adaptation.gain[1]),
      FLEXARM_FIELD("controller.mpoc.adaptation.gain_s2", Real, mpoc.settings.adaptation.gain[2]),
      FLEXARM_FIELD("controller.mpoc.adaptation.gain_m", Real, mpoc.settings.adaptation.gain[3]),
      FLEXARM_FIELD("controller.mpoc.adaptation.lower", Real, mpoc.settings.adaptation.lower),
      FLEXARM_FIELD("controller.mpoc.adaptation.upper", Real, mpoc.settings.adaptation.upper),
      FLEXARM_FIELD("faults.theta_max", Real, faults.theta_max),
      FLEXARM_FIELD("faults.theta_d_max", Real, faults.theta_d_max),
      FLEXARM_FIELD("faults.w_tip_max", Real, faults.w_tip_max),
      FLEXARM_FIELD("faults.w_tip_d_max", Real, faults.w_tip_d_max),
      FLEXARM_FIELD("faults.estimate_max", Real, faults.estimate_max),
      FLEXARM_CHOICE("loop.mode", loop_mode, {{"sampled", v(LoopMode::Sampled)}, {"continuous", v(LoopMode::Continuous)}}),
      FLEXARM_FIELD("uncertainty.percent", Real, uncertainty.percent),
      FLEXARM_FIELD("uncertainty.arm.rho_A", Real, uncertainty.arm_rho_A),
      FLEXARM_FIELD("uncertainty.arm.EI", Real, uncertainty.arm_EI),
      FLEXARM_FIELD("uncertainty.arm.tip_mass", Real, uncertainty.arm_tip_mass),
      FLEXARM_FIELD("uncertainty.arm.hub_inertia", Real, uncertainty.arm_hub_inertia),
      FLEXARM_FIELD("actuators.tau_max", Real, actuators.tau_max),
      FLEXARM_FIELD("actuators.F_max", Real, actuators.F_max),
      FLEXARM_FIELD("actuators.tau_rate_max", Real, actuators.tau_rate_max),
      FLEXARM_FIELD("actuators.F_rate_max", Real, actuators.F_rate_max),
      FLEXARM_FIELD("internal_model.distributed_gravity", Bool, internal_model.distributed_gravity),
      FLEXARM_FIELD("internal_model.kelvin_voigt", Real, internal_model.kelvin_voigt),
      FLEXARM_FIELD("internal_model.air_damping", Real, internal_model.air_damping),
      FLEXARM_FIELD("internal_model.geometric_stiffening", Bool, internal_model.geometric_stiffening),
      FLEXARM_FIELD("inputs.tau", Real, inputs.tau),
      FLEXARM_FIELD("inputs.F_b", Real, inputs.F_b),
      FLEXARM_FIELD("inputs.file", Path, inputs.file),
      // inputs.* rows stay together: dump_config opens each section once
      FLEXARM_CHOICE("inputs.type", inputs.type, {{"auto", v(InputsType::Auto)}, {"constant", v(InputsType::Constant)}, {"file", v(InputsType::File)}, {"chirp", v(InputsType::Chirp)}, {"multisine", v(InputsType::Multisine)}}),
      FLEXARM_FIELD("inputs.chirp.amplitude_tau", Real, inputs.chirp.amplitude_tau),
      FLEXARM_FIELD("inputs.chirp.amplitude_F_b", Real, inputs.chirp.amplitude_F_b),
      FLEXARM_FIELD("inputs.chirp.f0", Real, inputs.chirp.f0),
      FLEXARM_FIELD("inputs.chirp.f1", Real, inputs.chirp.f1),
      FLEXARM_FIELD("inputs.chirp.duration", Real, inputs.chirp.duration),
      FLEXARM_FIELD("inputs.multisine.amplitude_tau", Real, inputs.multisine.amplitude_tau),
      FLEXARM_FIELD("inputs.multisine.amplitude_F_b", Real, inputs.multisine.amplitude_F_b),
      FLEXARM_FIELD("inputs.multisine.frequencies", RealList, inputs.multisine.frequencies),
      FLEXARM_FIELD("inputs.multisine.f_min", Real, inputs.multisine.f_min),
      FLEXARM_FIELD("inputs.multisine.f_max", Real, inputs.multisine.f_max),
      FLEXARM_FIELD("inputs.multisine.count", Int, inputs.multisine.count),
      FLEXARM_FIELD("inputs.multisine.seed", Seed, inputs.multisine.seed),
      FLEXARM_FIELD("disturbance.d1", Real, disturbance.d1),
      FLEXARM_FIELD("disturbance.d2", Real, disturbance.d2),
      FLEXARM_FIELD("disturbance.input_ratio", Real, disturbance.input_ratio),
      FLEXARM_FIELD("disturbance.tau", Real, disturbance.tau),
      FLEXARM_FIELD("disturbance.F_b", Real, disturbance.F_b),
      FLEXARM_FIELD("metrics.t_from", Real, metrics.t_from),
      FLEXARM_FIELD("metrics.t_to", Real, metrics.t_to),
      FLEXARM_FIELD("metrics.tc_fraction", Real, metrics.tc_fraction),
      FLEXARM_FIELD("identify.fit", String, identify.fit),
      FLEXARM_FIELD("identify.bounds.EI", RealList, identify.bounds.EI),
      FLEXARM_FIELD("identify.bounds.rho_A", RealList, identify.bounds.rho_A),
      FLEXARM_FIELD("identify.bounds.tip_mass", RealList, identify.bounds.tip_mass),
      FLEXARM_FIELD("identify.bounds.hub_inertia", RealList, identify.bounds.hub_inertia),
      FLEXARM_FIELD("identify.bounds.kelvin_voigt", RealList, identify.bounds.kelvin_voigt),
      FLEXARM_FIELD("identify.bounds.air_damping", RealList, identify.bounds.air_damping),
      FLEXARM_CHOICE("identify.loss", identify.loss, {{"none", v(IdentifyLoss::None)}, {"huber", v(IdentifyLoss::Huber)}, {"cauchy", v(IdentifyLoss::Cauchy)}}),
      FLEXARM_FIELD("identify.loss_scale", Real, identify.loss_scale),
      FLEXARM_FIELD("identify.use_w3", Bool, identify.use_w3),
      FLEXARM_FIELD("identify.max_iterations", Int, identify.max_iterations),
      FLEXARM_FIELD("identify.function_tolerance", Real, identify.function_tolerance),
      FLEXARM_FIELD("identify.parameter_tolerance", Real, identify.parameter_tolerance),
      FLEXARM_FIELD("identify.gradient_tolerance", Real, identify.gradient_tolerance),
      FLEXARM_FIELD("identify.diff_step", Real, identify.diff_step),
      FLEXARM_FIELD("identify.floor_factor", Real, identify.floor_factor),
      FLEXARM_CHOICE("identify.gradient", identify.gradient, {{"sensitivities", v(IdentifyGradient::Sensitivities)}, {"central", v(IdentifyGradient::Central)}}),
      FLEXARM_FIELD("identify.max_relative_std", Real, identify.max_relative_std),
      FLEXARM_FIELD("identify.min_sensitivity", Real, identify.min_sensitivity),
      FLEXARM_FIELD("identify.initial_trust_region", Real, identify.initial_trust_region),
      FLEXARM_CHOICE("identify.init", identify.init, {{"frequency", v(IdentifyInit::Frequency)}, {"config", v(IdentifyInit::Config)}}),
      FLEXARM_FIELD("identify.init_modes", Int, identify.init_modes),
      FLEXARM_FIELD("identify.init_f_min", Real, identify.init_f_min),
      FLEXARM_FIELD("identify.starts", Int, identify.starts),
      FLEXARM_FIELD("identify.seed", Int, identify.seed),
      FLEXARM_FIELD("identify.start_spread", Real, identify.start_spread),
      FLEXARM_FIELD("identify.jobs", Int, identify.jobs),
  };
  return f;
}
#undef FLEXARM_FIELD
#undef FLEXARM_CHOICE

const Field* find_field(const std::string& path) {
  for (const Field& f : fields())
    if (path == f.path) return &f;
  return nullptr;
}

// Maps (sections): every proper prefix of a leaf path.
const std::set<std::string>& sections() {
  static const std::set<std::string> s = [] {
    std::set<std::string> out;
    for (const Field& f : fields()) {
      const std::string p = f.path;
      for (std::size_t i = p.find('.'); i != std::string::npos; i = p.find('.', i + 1)) out.insert(p.substr(0, i));
    }
    return out;
  }();
  return s;
}

namespace {

std::size_t levenshtein(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

namespace {
std::string last_component(const std::string& p) {
  const auto i = p.rfind('.');
  return i == std::string::npos ? p : p.substr(i + 1);
}

}  // namespace

std::string suggestion(const std::string& unknown) {
  std::vector<std::string> known;
  for (const Field& f : fields()) known.emplace_back(f.path);
  for (const std::string& s : sections()) known.push_back(s);
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& k : known) {
    const std::size_t d = std::min(levenshtein(unknown, k), levenshtein(lower(unknown), lower(k)));
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  if (best_d <= 3) return " (did you mean '" + best + "'?)";
  // e.g. a top-level "EI:" -> plant.EI
  const std::string tail = lower(last_component(unknown));
  for (const Field& f : fields())
    if (lower(last_component(f.path)) == tail) return " (did you mean '" + std::string(f.path) + "'?)";
  return "";
}

std::string format_number(double v) { return shortest_number(v); }

std::string yaml_quote(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string choice_words(const Field& f) {
  std::string s;
  for (std::size_t i = 0; i < f.choices.size(); ++i) {
    if (i) s += i + 1 == f.choices.size() ? " or " : ", ";
    s += std::string("'") + f.choices[i].word + "'";
  }
  return s;
}

std::string choice_word(const Field& f, const SimulationConfig& c) {
  SimulationConfig copy = c;
  const int value = f.read(f.get(copy));
  for (const Choice& ch : f.choices)
    if (ch.value == value) return ch.word;
  return "";
}

bool choice_value(const Field& f, const std::string& word, int& value) {
  for (const Choice& ch : f.choices)
    if (word == ch.word) {
      value = ch.value;
      return true;
    }
  return false;
}

[[noreturn]] void fail(const Location& loc, const std::string& key, const std::string& msg) {
  std::string m = loc.text;
  if (!m.empty()) m += ": ";
  if (!key.empty()) m += key + ": ";
  m += msg;
  throw ConfigError(m, key, loc.line, loc.column);
}

}  // namespace flexarm::config
