#include "flexarm/io/config_loader.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "flexarm/io/input_table.hpp"
#include "flexarm/model/parameters.hpp"

namespace flexarm {

namespace {

// ---------------------------------------------------------------------------------------------
// Schema: every leaf key, its type and where it lives in SimulationConfig.

enum class Kind { Real, Int, Long, Seed, Bool, String, Path, RealList };  // Seed: std::uint64_t >= 0; RealList: std::vector<double>

struct Field {
  const char* path;
  Kind kind;
  void* (*get)(SimulationConfig&);
};

#define FLEXARM_FIELD(PATH, KIND, MEMBER) \
  Field { PATH, Kind::KIND, [](SimulationConfig& c) -> void* { return &(c.MEMBER); } }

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
      FLEXARM_FIELD("plant.hub", String, hub),
      FLEXARM_FIELD("plant.model", String, integrator.model),
      FLEXARM_FIELD("plant.modes", Int, integrator.modes),
      FLEXARM_FIELD("discretization.method", String, discretization.method),
      FLEXARM_FIELD("discretization.nodes", Int, discretization.nodes),
      FLEXARM_FIELD("integrator.type", String, integrator.type),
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
      FLEXARM_FIELD("observer.type", String, observer.type),
      FLEXARM_FIELD("observer.modes", Int, observer.settings.modes),
      FLEXARM_FIELD("observer.kp", Real, observer.settings.kp),
      FLEXARM_FIELD("observer.kd", Real, observer.settings.kd),
      FLEXARM_FIELD("observer.rho_inf", Real, observer.settings.rho_inf),
      FLEXARM_FIELD("observer.substeps", Int, observer.settings.substeps),
      FLEXARM_FIELD("observer.joint_acceleration", String, observer.joint_acceleration),
      FLEXARM_FIELD("observer.injection", String, observer.injection),
      FLEXARM_FIELD("observer.epsilon", Real, observer.settings.epsilon),
      FLEXARM_FIELD("observer.internal_model", String, observer.internal_model),
      FLEXARM_FIELD("sensors.type", String, sensors.type),
      FLEXARM_FIELD("sensors.seed", Seed, sensors.seed),
      FLEXARM_FIELD("sensors.bias", Real, sensors.bias),
      FLEXARM_FIELD("sensors.sigma", Real, sensors.sigma),
      FLEXARM_FIELD("sensors.w3", String, sensors.w3),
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
      FLEXARM_FIELD("reference.type", String, reference.type),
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
      FLEXARM_FIELD("controller.type", String, controller),
      FLEXARM_FIELD("controller.internal_model", String, controller_internal_model),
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
      FLEXARM_FIELD("controller.mpoc.lambda_theta", Real, mpoc.settings.lambda_theta),
      FLEXARM_FIELD("controller.mpoc.lambda_omega", Real, mpoc.settings.lambda_omega),
      FLEXARM_FIELD("controller.mpoc.c_f", Real, mpoc.settings.c_f),
      FLEXARM_FIELD("controller.mpoc.c_delta1", Real, mpoc.settings.c_delta1),
      FLEXARM_FIELD("controller.mpoc.c_delta2", Real, mpoc.settings.c_delta2),
      FLEXARM_FIELD("controller.mpoc.zeta1", Real, mpoc.settings.zeta1),
      FLEXARM_FIELD("controller.mpoc.zeta2", Real, mpoc.settings.zeta2),
      FLEXARM_FIELD("controller.mpoc.regularization", String, mpoc.regularization),
      FLEXARM_FIELD("controller.mpoc.d_tau_bound", Real, mpoc.settings.d_tau_bound),
      FLEXARM_FIELD("controller.mpoc.d_F_bound", Real, mpoc.settings.d_F_bound),
      FLEXARM_FIELD("controller.mpoc.fault_action", String, mpoc.fault_action),
      FLEXARM_FIELD("controller.mpoc.discretization", String, mpoc.discretization),
      FLEXARM_FIELD("controller.mpoc.reach_min1", Real, mpoc.settings.reach_min1),
      FLEXARM_FIELD("controller.mpoc.reach_min2", Real, mpoc.settings.reach_min2),
      FLEXARM_FIELD("controller.mpoc.reach_max1", Real, mpoc.settings.reach_max1),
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
      FLEXARM_FIELD("loop.mode", String, loop_mode),
      FLEXARM_FIELD("uncertainty.percent", Real, uncertainty.percent),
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
      FLEXARM_FIELD("inputs.type", String, inputs.type),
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
      // issue 17: the damping bounds (next to the other bounds: dump_config writes one identify.bounds map)
      FLEXARM_FIELD("identify.bounds.kelvin_voigt", RealList, identify.bounds.kelvin_voigt),
      FLEXARM_FIELD("identify.bounds.air_damping", RealList, identify.bounds.air_damping),
      FLEXARM_FIELD("identify.loss", String, identify.loss),
      FLEXARM_FIELD("identify.loss_scale", Real, identify.loss_scale),
      FLEXARM_FIELD("identify.use_w3", Bool, identify.use_w3),
      FLEXARM_FIELD("identify.max_iterations", Int, identify.max_iterations),
      FLEXARM_FIELD("identify.function_tolerance", Real, identify.function_tolerance),
      FLEXARM_FIELD("identify.parameter_tolerance", Real, identify.parameter_tolerance),
      FLEXARM_FIELD("identify.gradient_tolerance", Real, identify.gradient_tolerance),
      FLEXARM_FIELD("identify.diff_step", Real, identify.diff_step),
      FLEXARM_FIELD("identify.max_relative_std", Real, identify.max_relative_std),
      FLEXARM_FIELD("identify.min_sensitivity", Real, identify.min_sensitivity),
      FLEXARM_FIELD("identify.initial_trust_region", Real, identify.initial_trust_region),
      // issue 17 (identification from any start): one block
      FLEXARM_FIELD("identify.init", String, identify.init),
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

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string last_component(const std::string& p) {
  const auto i = p.rfind('.');
  return i == std::string::npos ? p : p.substr(i + 1);
}

/// " (did you mean 'plant.EI'?)" or "".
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

std::string format_number(double v) {
  char buf[64];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {  // integral values as integers: 4500, not 4.5e+03
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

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

// ---------------------------------------------------------------------------------------------
// Locations and errors.

struct Location {
  std::string text;  ///< "file:line:col", "file" or "--set 'k=v'"
  int line = 0, column = 0;
};

[[noreturn]] void fail(const Location& loc, const std::string& key, const std::string& msg) {
  std::string m = loc.text;
  if (!m.empty()) m += ": ";
  if (!key.empty()) m += key + ": ";
  m += msg;
  throw ConfigError(m, key, loc.line, loc.column);
}

Location at_mark(const std::string& source, const YAML::Mark& mark) {
  Location l;
  if (mark.is_null() || mark.line < 0) {
    l.text = source;
    return l;
  }
  l.line = mark.line + 1;
  l.column = mark.column + 1;
  l.text = source + ":" + std::to_string(l.line) + ":" + std::to_string(l.column);
  return l;
}

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "an empty value";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Scalar:
      return (n.Tag() == "!" ? "string '" : "'") + n.Scalar() + "'";
    default:
      return "an undefined value";
  }
}

bool is_quoted(const YAML::Node& n) { return n.Tag() == "!"; }

// ---------------------------------------------------------------------------------------------
// Loader.

class Loader {
 public:
  Loader(std::string source, std::string base_dir) : source_(std::move(source)), base_dir_(std::move(base_dir)) {}

  void load_yaml(const std::string& text) {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      fail(at_mark(source_, e.mark), "", "invalid YAML: " + e.msg);
    } catch (const YAML::Exception& e) {
      fail(at_mark(source_, e.mark), "", "invalid YAML: " + e.msg);
    }
    if (root.IsNull()) return;  // empty file: all defaults
    if (!root.IsMap()) fail(at_mark(source_, root.Mark()), "", "the top level must be a map of sections, got " + describe(root));
    walk(root, "");
  }

  void apply_override(const std::string& spec) {
    Location loc;
    loc.text = "--set '" + spec + "'";
    const auto eq = spec.find('=');
    if (eq == std::string::npos) fail(loc, "", "expected key=value (e.g. --set plant.EI=4500)");
    std::string key = spec.substr(0, eq);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    if (key.empty()) fail(loc, "", "expected key=value (e.g. --set plant.EI=4500)");
    const Field* f = find_field(key);
    if (!f) {
      if (sections().count(key)) fail(loc, key, "is a section; --set needs a full key path such as '" + first_leaf(key) + "'");
      fail(loc, "", "unknown key '" + key + "'" + suggestion(key));
    }
    YAML::Node value;
    try {
      value = YAML::Load(spec.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      fail(loc, key, "invalid value: " + e.msg);
    }
    set(*f, value, loc, /*from_file=*/false);
  }

  SimulationConfig& config() { return cfg_; }
  const std::map<std::string, Location>& where() const { return where_; }
  const std::string& source() const { return source_; }

 private:
  static std::string first_leaf(const std::string& section) {
    for (const Field& f : fields())
      if (std::string(f.path).rfind(section + ".", 0) == 0) return f.path;
    return section;
  }

  void walk(const YAML::Node& map, const std::string& prefix) {
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node key = it->first;
      const YAML::Node value = it->second;
      const Location kloc = at_mark(source_, key.Mark());
      if (!key.IsScalar()) fail(kloc, prefix, "keys must be plain names, got " + describe(key));
      const std::string name = key.Scalar();
      const std::string full = prefix.empty() ? name : prefix + "." + name;
      if (!seen.insert(name).second) fail(kloc, full, "duplicate key");
      if (sections().count(full)) {
        if (value.IsNull()) continue;
        if (!value.IsMap()) fail(value_location(key, value), full, "expected a map, got " + describe(value));
        walk(value, full);
      } else if (const Field* f = find_field(full)) {
        set(*f, value, value_location(key, value), /*from_file=*/true);
      } else {
        fail(kloc, "", "unknown key '" + full + "'" + suggestion(full));
      }
    }
  }

  Location value_location(const YAML::Node& key, const YAML::Node& value) const {
    // an empty value has no position of its own (its mark is where the next token starts):
    // point at the key
    const YAML::Mark m = value.Mark();
    return at_mark(source_, (value.IsNull() || m.is_null() || m.line < 0) ? key.Mark() : m);
  }

  void set(const Field& f, const YAML::Node& v, const Location& loc, bool from_file) {
    const std::string key = f.path;
    void* p = f.get(cfg_);
    const bool scalar = v.IsScalar();
    switch (f.kind) {
      case Kind::Real: {
        if (!scalar || is_quoted(v)) fail(loc, key, "expected a number, got " + describe(v));
        const std::string s = v.Scalar();
        const std::string ls = lower(s);
        if (ls == ".inf" || ls == "+.inf" || ls == "-.inf" || ls == ".nan")
          fail(loc, key, "must be a finite number, got '" + s + "'");
        char* end = nullptr;
        errno = 0;
        const double d = std::strtod(s.c_str(), &end);
        if (s.empty() || end != s.c_str() + s.size()) fail(loc, key, "expected a number, got '" + s + "'");
        if (!std::isfinite(d) || errno == ERANGE) fail(loc, key, "must be a finite number, got '" + s + "'");
        *static_cast<double*>(p) = d;
        break;
      }
      case Kind::Int:
      case Kind::Long:
      case Kind::Seed: {
        if (!scalar || is_quoted(v)) fail(loc, key, "expected an integer, got " + describe(v));
        const std::string s = v.Scalar();
        char* end = nullptr;
        errno = 0;
        const long long i = std::strtoll(s.c_str(), &end, 10);
        if (s.empty() || end != s.c_str() + s.size()) fail(loc, key, "expected an integer, got '" + s + "'");
        const long long lim = f.kind == Kind::Int ? std::numeric_limits<int>::max() : std::numeric_limits<long>::max();
        if (errno == ERANGE || i > lim || i < -lim) fail(loc, key, "integer out of range: '" + s + "'");
        if (f.kind == Kind::Seed && i < 0) fail(loc, key, "must be >= 0 (got " + s + ")");
        if (f.kind == Kind::Seed)
          *static_cast<std::uint64_t*>(p) = static_cast<std::uint64_t>(i);
        else if (f.kind == Kind::Int)
          *static_cast<int*>(p) = static_cast<int>(i);
        else
          *static_cast<long*>(p) = static_cast<long>(i);
        break;
      }
      case Kind::Bool: {
        if (!scalar || is_quoted(v)) fail(loc, key, "expected a bool (true or false), got " + describe(v));
        const std::string s = lower(v.Scalar());
        bool b;
        if (s == "true" || s == "yes" || s == "on")
          b = true;
        else if (s == "false" || s == "no" || s == "off")
          b = false;
        else
          fail(loc, key, "expected a bool (true or false), got '" + v.Scalar() + "'");
        *static_cast<bool*>(p) = b;
        break;
      }
      case Kind::String: {
        if (!scalar) fail(loc, key, "expected a string, got " + describe(v));
        *static_cast<std::string*>(p) = v.Scalar();
        break;
      }
      case Kind::Path: {
        std::string s;
        if (v.IsNull() || (scalar && !is_quoted(v) && (v.Scalar() == "~" || lower(v.Scalar()) == "null"))) {
          s.clear();
        } else if (!scalar) {
          fail(loc, key, "expected a file name, got " + describe(v));
        } else {
          s = v.Scalar();
        }
        if (from_file && !s.empty() && !base_dir_.empty()) {
          namespace fs = std::filesystem;
          fs::path fp(s);
          if (fp.is_relative()) s = fs::absolute(fs::path(base_dir_) / fp).lexically_normal().string();
        }
        *static_cast<std::string*>(p) = s;
        break;
      }
      case Kind::RealList: {  // a YAML list of plain numbers, [] or empty: no values
        std::vector<double> out;
        if (!v.IsNull() && !v.IsSequence()) fail(loc, key, "expected a list of numbers, e.g. [1, 2], got " + describe(v));
        for (std::size_t i = 0; v.IsSequence() && i < v.size(); ++i) {
          const YAML::Node e = v[i];
          const Location eloc = (!from_file || e.Mark().is_null()) ? loc : at_mark(source_, e.Mark());
          if (!e.IsScalar() || is_quoted(e)) fail(eloc, key, "expected a list of numbers, element " + std::to_string(i + 1) + " is " + describe(e));
          const std::string s = e.Scalar();
          char* end = nullptr;
          errno = 0;
          const double d = std::strtod(s.c_str(), &end);
          if (s.empty() || end != s.c_str() + s.size()) fail(eloc, key, "expected a number, got '" + s + "'");
          if (!std::isfinite(d) || errno == ERANGE) fail(eloc, key, "must be a finite number, got '" + s + "'");
          out.push_back(d);
        }
        *static_cast<std::vector<double>*>(p) = out;
        break;
      }
    }
    where_[key] = loc;
  }

  std::string source_, base_dir_;
  SimulationConfig cfg_;
  std::map<std::string, Location> where_;
};

// ---------------------------------------------------------------------------------------------
// Validation.

class Validator {
 public:
  Validator(const SimulationConfig& c, const std::map<std::string, Location>* where, std::string source)
      : c_(c), where_(where), source_(std::move(source)) {}

  void run() {
    // finite numbers (programmatic configs; the loader already rejects non-finite text)
    SimulationConfig copy = c_;
    for (const Field& f : fields())
      if (f.kind == Kind::Real) {
        const double v = *static_cast<const double*>(f.get(copy));
        require(std::isfinite(v), f.path, "must be a finite number (got " + format_number(v) + ")");
      }

    // plant: reuse the model's checks
    try {
      const Model model(c_.plant);
      (void)model;
    } catch (const ParameterError& e) {
      std::string msg = e.what();
      std::string key = msg.substr(0, msg.find(' '));
      if (key.rfind("plant.", 0) == 0) {
        msg = msg.substr(key.size() + 1);
      } else {
        key = "plant";
      }
      bad(key, msg);
    }

    const auto& d = c_.discretization;
    require(d.method == "chebyshev" || d.method == "fd", "discretization.method",
            "must be 'chebyshev' or 'fd' (got '" + d.method + "')");
    const int nmax = d.method == "chebyshev" ? 64 : 4096;
    require(d.nodes >= 4 && d.nodes <= nmax, "discretization.nodes",
            "must be in [4, " + std::to_string(nmax) + "] for method " + d.method + " (got " + std::to_string(d.nodes) + ")");

    const auto& in = c_.integrator;
    require(in.rtol > 0 && in.rtol < 1, "integrator.rtol", "must be > 0 and < 1 (got " + format_number(in.rtol) + ")");
    require(in.rtol >= 1e-14, "integrator.rtol",
            "must be >= 1e-14 (below round-off IDA cannot meet it) (got " + format_number(in.rtol) + ")");
    require(in.atol > 0, "integrator.atol", "must be > 0 (got " + format_number(in.atol) + ")");
    require(in.atol < 1, "integrator.atol", "must be < 1 (an absolute error of 1 m or 1 rad) (got " + format_number(in.atol) + ")");
    require(in.max_order >= 1 && in.max_order <= 5, "integrator.max_order",
            "must be in [1, 5] (got " + std::to_string(in.max_order) + ")");
    require(in.max_steps >= 1, "integrator.max_steps", "must be >= 1 (got " + std::to_string(in.max_steps) + ")");
    require(in.velocity_atol_scale > 0, "integrator.velocity_atol_scale",
            "must be > 0 (got " + format_number(in.velocity_atol_scale) + ")");
    require(in.type == "ida" || in.type == "generalized_alpha", "integrator.type",
            "must be 'ida' or 'generalized_alpha' (got '" + in.type + "')");
    require(in.step > 0 && std::isfinite(in.step), "integrator.step", "must be > 0 (got " + format_number(in.step) + ")");
    require(in.rho_inf >= 0 && in.rho_inf <= 1, "integrator.rho_inf", "must be in [0, 1] (got " + format_number(in.rho_inf) + ")");
    if (in.type == "generalized_alpha") {
      const double k = c_.sampling_period / in.step;
      require(in.step <= c_.sampling_period * (1 + 1e-12) && std::fabs(k - std::round(k)) <= 1e-9 * k, "integrator.step",
              "must divide sampling.period (" + format_number(c_.sampling_period) + " s) into a whole number of steps (got " +
                  format_number(in.step) + ")");
      const bool aux = (c_.controller == "mpoc" && c_.loop_mode == "continuous") ||
                       (c_.controller == "pds" && c_.pds.continuous && c_.pds.ki != 0);
      require(!aux, "integrator.type",
              "'generalized_alpha' does not integrate a feedback law's own states (loop.mode continuous, or "
              "controller.pds.continuous with controller.pds.ki != 0): use 'ida'");
    }
    require(in.model == "full" || in.model == "modal", "plant.model", "must be 'full' or 'modal' (got '" + in.model + "')");
    require(in.model == "full" || (in.modes >= 1 && in.modes <= d.nodes), "plant.modes",
            "must be in [1, discretization.nodes = " + std::to_string(d.nodes) + "] (got " + std::to_string(in.modes) + ")");

    require(c_.sampling_period > 0, "sampling.period", "must be > 0 (got " + format_number(c_.sampling_period) + ")");
    require(c_.t_end > 0, "simulation.t_end", "must be > 0 (got " + format_number(c_.t_end) + ")");
    if (!(c_.sampling_period <= c_.t_end)) {
      const std::string msg = "must be <= simulation.t_end (got " + format_number(c_.sampling_period) + " > " +
                              format_number(c_.t_end) + ")";
      if (!location("sampling.period").line && location("simulation.t_end").line)
        fail(location("simulation.t_end"), "sampling.period", msg);
      bad("sampling.period", msg);
    }
    require(c_.output_every >= 1, "simulation.output_every", "must be >= 1 (got " + std::to_string(c_.output_every) + ")");
    require(c_.profile_every >= 1, "simulation.profile_every", "must be >= 1 (got " + std::to_string(c_.profile_every) + ")");

    const auto& r = c_.reference;
    require(r.type == "cosine" || r.type == "constant" || r.type == "quintic" || r.type == "spin_up", "reference.type",
            "must be 'cosine', 'constant', 'quintic' or 'spin_up' (got '" + r.type + "')");
    require(r.duration > 0, "reference.duration", "must be > 0 (got " + format_number(r.duration) + ")");
    require(r.spin_time > 0, "reference.spin_time", "must be > 0 (got " + format_number(r.spin_time) + ")");
    check_extensions();

    const auto& ob = c_.observer;
    require(ob.type == "pde" || ob.type == "modal" || ob.type == "none", "observer.type",
            "must be 'pde', 'modal' or 'none' (got '" + ob.type + "')");
    require(ob.settings.modes >= 1 && ob.settings.modes <= c_.discretization.nodes, "observer.modes",
            "must be in [1, discretization.nodes] (got " + std::to_string(ob.settings.modes) + ")");
    require(ob.type != "modal" || ob.injection == "pd", "observer.injection",
            "the modal observer supports only 'pd' (got '" + ob.injection + "')");
    require(ob.settings.kp >= 0, "observer.kp", "must be >= 0 (got " + format_number(ob.settings.kp) + ")");
    require(ob.settings.kd >= 0, "observer.kd", "must be >= 0 (got " + format_number(ob.settings.kd) + ")");
    require(ob.settings.rho_inf >= 0 && ob.settings.rho_inf <= 1, "observer.rho_inf",
            "must be in [0, 1] (got " + format_number(ob.settings.rho_inf) + ")");
    require(ob.settings.substeps >= 1 && ob.settings.substeps <= 1000, "observer.substeps",
            "must be in [1, 1000] (got " + std::to_string(ob.settings.substeps) + ")");
    require(ob.joint_acceleration == "model" || ob.joint_acceleration == "measured", "observer.joint_acceleration",
            "must be 'model' or 'measured' (got '" + ob.joint_acceleration + "')");
    require(ob.injection == "pd" || ob.injection == "paper", "observer.injection",
            "must be 'pd' or 'paper' (got '" + ob.injection + "')");
    require(ob.settings.epsilon > 0, "observer.epsilon", "must be > 0 (got " + format_number(ob.settings.epsilon) + ")");
    require(std::abs(c_.w_tip_hat0) < c_.plant.length, "initial.w_tip_hat",
            "must be smaller than plant.length in magnitude (got " + format_number(c_.w_tip_hat0) + ")");
    check_faults();

    const auto& se = c_.sensors;
    require(se.type == "exact" || se.type == "noisy", "sensors.type", "must be 'exact' or 'noisy' (got '" + se.type + "')");
    require(se.w3 == "exact" || se.w3 == "strain_gauge" || se.w3 == "backward_difference", "sensors.w3",
            "must be 'exact', 'strain_gauge' or 'backward_difference' (got '" + se.w3 + "')");
    require(se.sigma >= 0, "sensors.sigma", "must be >= 0 (got " + format_number(se.sigma) + ")");
    for (const auto& [key, v] : {std::pair<const char*, double>{"sensors.noise.theta", se.sigma_theta},
                                 {"sensors.noise.theta_d", se.sigma_theta_d},
                                 {"sensors.noise.w_tip", se.sigma_w_tip},
                                 {"sensors.noise.w_tip_d", se.sigma_w_tip_d},
                                 {"sensors.noise.w3", se.sigma_w3}})
      require(std::isfinite(v) && v >= 0, key, "must be >= 0 (got " + format_number(v) + ")");
    require(se.gauge_spacing > 0 && (se.w3 != "strain_gauge" || se.gauge_spacing < c_.plant.length), "sensors.gauge_spacing",
            "must be > 0 (and < plant.length for the strain gauge) (got " + format_number(se.gauge_spacing) + ")");
    require(se.difference_spacing > 0 && (se.w3 != "backward_difference" || 3 * se.difference_spacing < c_.plant.length),
            "sensors.difference_spacing",
            "must be > 0 (and < plant.length / 3 for the backward difference) (got " + format_number(se.difference_spacing) + ")");
    check_inputs_and_identify();

    require(c_.controller == "none" || c_.controller == "pds" || c_.controller == "mpoc" || c_.controller == "lqg",
            "controller.type", "must be 'none', 'pds', 'mpoc' or 'lqg' (got '" + c_.controller + "')");
    check_lqg();
    const auto& mp = c_.mpoc;
    const auto& ms = mp.settings;
    require(std::isfinite(ms.lambda_theta) && ms.lambda_theta > 0, "controller.mpoc.lambda_theta",
            "must be > 0 (got " + format_number(ms.lambda_theta) + ")");
    require(std::isfinite(ms.lambda_omega) && ms.lambda_omega > 0, "controller.mpoc.lambda_omega",
            "must be > 0 (got " + format_number(ms.lambda_omega) + ")");
    require(std::isfinite(ms.c_f) && ms.c_f >= 0, "controller.mpoc.c_f", "must be >= 0 (got " + format_number(ms.c_f) + ")");
    require(std::isfinite(ms.c_delta1) && ms.c_delta1 >= 0, "controller.mpoc.c_delta1",
            "must be >= 0 (got " + format_number(ms.c_delta1) + ")");
    require(std::isfinite(ms.c_delta2) && ms.c_delta2 >= 0, "controller.mpoc.c_delta2",
            "must be >= 0 (got " + format_number(ms.c_delta2) + ")");
    require(mp.regularization == "saturation" || mp.regularization == "tanh" || mp.regularization == "none",
            "controller.mpoc.regularization", "must be 'saturation', 'tanh' or 'none' (got '" + mp.regularization + "')");
    require(std::isfinite(ms.zeta1) && ms.zeta1 >= 0 && (mp.regularization != "tanh" || ms.zeta1 > 0), "controller.mpoc.zeta1",
            "must be >= 0 (> 0 with regularization 'tanh') (got " + format_number(ms.zeta1) + ")");
    require(std::isfinite(ms.zeta2) && ms.zeta2 >= 0 && (mp.regularization != "tanh" || ms.zeta2 > 0), "controller.mpoc.zeta2",
            "must be >= 0 (> 0 with regularization 'tanh') (got " + format_number(ms.zeta2) + ")");
    require(std::isfinite(ms.d_tau_bound) && ms.d_tau_bound >= 0, "controller.mpoc.d_tau_bound",
            "must be >= 0 (got " + format_number(ms.d_tau_bound) + ")");
    require(std::isfinite(ms.d_F_bound) && ms.d_F_bound >= 0, "controller.mpoc.d_F_bound",
            "must be >= 0 (got " + format_number(ms.d_F_bound) + ")");
    require(mp.fault_action == "hold" || mp.fault_action == "zero", "controller.mpoc.fault_action",
            "must be 'hold' or 'zero' (got '" + mp.fault_action + "')");
    require(mp.discretization == "auto" || mp.discretization == "explicit" || mp.discretization == "implicit",
            "controller.mpoc.discretization", "must be 'auto', 'explicit' or 'implicit' (got '" + mp.discretization + "')");
    require(mp.discretization != "implicit" || c_.loop_mode == "sampled", "controller.mpoc.discretization",
            "'implicit' is a sampled law: needs loop.mode 'sampled'");
    require(mp.discretization != "implicit" || mp.regularization != "tanh", "controller.mpoc.discretization",
            "'implicit' resolves the saturation layer or the set-valued sign: needs regularization 'saturation' or 'none'");
    require(std::isfinite(ms.reach_min1) && ms.reach_min1 >= 0, "controller.mpoc.reach_min1",
            "must be >= 0 (0: none) (got " + format_number(ms.reach_min1) + ")");
    require(std::isfinite(ms.reach_min2) && ms.reach_min2 >= 0, "controller.mpoc.reach_min2",
            "must be >= 0 (0: none) (got " + format_number(ms.reach_min2) + ")");
    require(std::isfinite(ms.reach_max1) && ms.reach_max1 >= 0 && (ms.reach_max1 == 0 || ms.reach_max1 >= ms.reach_min1),
            "controller.mpoc.reach_max1", "must be 0 (unbounded) or >= reach_min1 (got " + format_number(ms.reach_max1) + ")");
    require(std::isfinite(ms.reach_max2) && ms.reach_max2 >= 0 && (ms.reach_max2 == 0 || ms.reach_max2 >= ms.reach_min2),
            "controller.mpoc.reach_max2", "must be 0 (unbounded) or >= reach_min2 (got " + format_number(ms.reach_max2) + ")");
    require(std::isfinite(ms.equivalent_bandwidth) && ms.equivalent_bandwidth >= 0, "controller.mpoc.equivalent_bandwidth",
            "must be >= 0 (0: unfiltered) (got " + format_number(ms.equivalent_bandwidth) + ")");
    require(std::isfinite(ms.drift_bandwidth) && ms.drift_bandwidth >= 0, "controller.mpoc.drift_bandwidth",
            "must be >= 0 (0: no drift correction) (got " + format_number(ms.drift_bandwidth) + ")");
    require(std::isfinite(ms.root_damping), "controller.mpoc.root_damping",
            "must be finite (got " + format_number(ms.root_damping) + ")");
    const char* gain_keys[4] = {"controller.mpoc.adaptation.gain_M", "controller.mpoc.adaptation.gain_s1",
                                "controller.mpoc.adaptation.gain_s2", "controller.mpoc.adaptation.gain_m"};
    for (int i = 0; i < 4; ++i)
      require(std::isfinite(ms.adaptation.gain[i]) && ms.adaptation.gain[i] >= 0, gain_keys[i],
              "must be >= 0 (got " + format_number(ms.adaptation.gain[i]) + ")");
    require(ms.adaptation.lower > 0 && ms.adaptation.lower <= 1, "controller.mpoc.adaptation.lower",
            "must be in (0, 1] (a fraction of the nominal value) (got " + format_number(ms.adaptation.lower) + ")");
    require(std::isfinite(ms.adaptation.upper) && ms.adaptation.upper >= 1, "controller.mpoc.adaptation.upper",
            "must be >= 1 (a multiple of the nominal value) (got " + format_number(ms.adaptation.upper) + ")");
    require(c_.loop_mode == "sampled" || c_.loop_mode == "continuous", "loop.mode",
            "must be 'sampled' or 'continuous' (got '" + c_.loop_mode + "')");
    require(c_.loop_mode == "sampled" || c_.controller == "mpoc", "loop.mode",
            "'continuous' is for controller.type 'mpoc' (PDS: controller.pds.continuous; none: sampled inputs)");
    require(c_.loop_mode == "sampled" || c_.observer.type != "modal", "loop.mode",
            "'continuous' supports observer.type 'pde' or 'none' (the modal observer is sampled only)");
    require(c_.loop_mode == "sampled" || c_.observer.injection == "pd", "loop.mode",
            "'continuous' supports only observer.injection 'pd' (the paper variant is explicit, sampled only)");
    require(c_.loop_mode == "sampled" || c_.sensors.w3 == "exact", "loop.mode",
            "'continuous' reads the plant's exact outputs (with sample-and-hold noise for sensors.type 'noisy'): "
            "use sensors.w3 'exact'");
    require(std::isfinite(c_.uncertainty.percent) && c_.uncertainty.percent > -90 && c_.uncertainty.percent < 900,
            "uncertainty.percent", "must be in (-90, 900) (got " + format_number(c_.uncertainty.percent) + ")");
    require(std::isfinite(c_.actuators.tau_max) && c_.actuators.tau_max >= 0, "actuators.tau_max",
            "must be >= 0 (0: unlimited) (got " + format_number(c_.actuators.tau_max) + ")");
    require(std::isfinite(c_.actuators.F_max) && c_.actuators.F_max >= 0, "actuators.F_max",
            "must be >= 0 (0: unlimited) (got " + format_number(c_.actuators.F_max) + ")");
    require(std::isfinite(c_.metrics.t_from) && c_.metrics.t_from >= 0, "metrics.t_from",
            "must be >= 0 (got " + format_number(c_.metrics.t_from) + ")");
    require(std::isfinite(c_.metrics.t_to) && c_.metrics.t_to >= c_.metrics.t_from, "metrics.t_to",
            "must be >= metrics.t_from (got " + format_number(c_.metrics.t_to) + ")");
    require(c_.metrics.tc_fraction > 0 && c_.metrics.tc_fraction < 1, "metrics.tc_fraction",
            "must be in (0, 1) (got " + format_number(c_.metrics.tc_fraction) + ")");
    require(std::isfinite(c_.disturbance.input_ratio) && std::abs(c_.disturbance.input_ratio) < 1, "disturbance.input_ratio",
            "must be in (-1, 1) (got " + format_number(c_.disturbance.input_ratio) + ")");
  }

  // model extensions, prescribed hub, internal models, rate limits, sensor delay and quantisation (docs/model.md)
  void check_extensions() const {
    require(c_.hub == "free" || c_.hub == "prescribed", "plant.hub", "must be 'free' or 'prescribed' (got '" + c_.hub + "')");
    require(c_.hub == "free" || c_.controller == "none", "plant.hub",
            "'prescribed' moves the hub along the reference: use controller.type 'none'");
    require(c_.hub == "free" || c_.inputs.tau == 0, "inputs.tau", "must be 0 with plant.hub 'prescribed' (the hub torque is an output)");
    const auto& im = c_.internal_model;
    require(im.kelvin_voigt >= 0, "internal_model.kelvin_voigt", "must be >= 0 (got " + format_number(im.kelvin_voigt) + ")");
    require(im.air_damping >= 0, "internal_model.air_damping", "must be >= 0 (got " + format_number(im.air_damping) + ")");
    for (const auto& [key, v] : {std::pair<const char*, const std::string*>{"observer.internal_model", &c_.observer.internal_model},
                                 {"controller.internal_model", &c_.controller_internal_model}})
      require(*v == "plant" || *v == "paper" || *v == "own", key, "must be 'plant', 'paper' or 'own' (got '" + *v + "')");
    const Parameters ob = apply_internal_model(c_.plant, c_, c_.observer.internal_model);
    require(c_.observer.type != "modal" || !ob.has_extensions(), "observer.internal_model",
            "the modal observer has only the paper's model: use 'paper' (or observer.type 'pde')");
    require(c_.observer.type != "pde" || c_.observer.injection == "pd" || !ob.has_extensions(), "observer.internal_model",
            "the paper's injection (observer.injection 'paper') runs with the paper's model only: use 'paper'");
    const auto& a = c_.actuators;
    require(a.tau_rate_max >= 0, "actuators.tau_rate_max", "must be >= 0 (0: unlimited) (got " + format_number(a.tau_rate_max) + ")");
    require(a.F_rate_max >= 0, "actuators.F_rate_max", "must be >= 0 (0: unlimited) (got " + format_number(a.F_rate_max) + ")");
    const bool in_residual = (c_.controller == "mpoc" && c_.loop_mode == "continuous") || (c_.controller == "pds" && c_.pds.continuous);
    if (in_residual) {
      const char* why = "acts per sample: not with a law inside the plant residual (loop.mode continuous, controller.pds.continuous)";
      require(a.tau_rate_max == 0, "actuators.tau_rate_max", why);
      require(a.F_rate_max == 0, "actuators.F_rate_max", why);
      require(!c_.sensors.additive, "sensors.noise.enabled",
              "the additive noise is for sampled laws: not with a law inside the plant residual (loop.mode continuous, "
              "controller.pds.continuous)");
    }
    const auto& se = c_.sensors;
    require(se.delay >= 0 && se.delay <= 100000, "sensors.delay", "must be in [0, 100000] samples (got " + std::to_string(se.delay) + ")");
    const std::pair<const char*, double> lsb[] = {{"sensors.quantisation.theta", se.lsb_theta},
                                                  {"sensors.quantisation.theta_d", se.lsb_theta_d},
                                                  {"sensors.quantisation.w_tip", se.lsb_w_tip},
                                                  {"sensors.quantisation.w_tip_d", se.lsb_w_tip_d},
                                                  {"sensors.quantisation.w3", se.lsb_w3}};
    for (const auto& [key, v] : lsb) require(v >= 0, key, "must be >= 0 (0: no quantisation) (got " + format_number(v) + ")");
    if (c_.loop_mode == "continuous" && c_.controller == "mpoc") {
      require(se.delay == 0, "sensors.delay", "the continuous loop reads the plant's exact outputs: use 0 (or loop.mode sampled)");
      for (const auto& [key, v] : lsb)
        require(v == 0, key, "the continuous loop reads the plant's exact outputs: use 0 (or loop.mode sampled)");
    }
  }

  // faults.* (docs/hardening.md)
  void check_faults() const {
    const auto& f = c_.faults;
    const std::pair<const char*, double> limits[] = {{"faults.theta_max", f.theta_max},
                                                     {"faults.theta_d_max", f.theta_d_max},
                                                     {"faults.w_tip_max", f.w_tip_max},
                                                     {"faults.w_tip_d_max", f.w_tip_d_max},
                                                     {"faults.estimate_max", f.estimate_max}};
    for (const auto& [key, v] : limits) require(v >= 0, key, "must be >= 0 (0: unchecked) (got " + format_number(v) + ")");
    require(f.estimate_max == 0 || std::abs(c_.w_tip_hat0) < f.estimate_max * c_.plant.length, "initial.w_tip_hat",
            "must be smaller than faults.estimate_max * plant.length = " + format_number(f.estimate_max * c_.plant.length) +
                " in magnitude (the initial estimate would count as diverged) (got " + format_number(c_.w_tip_hat0) + ")");
    require(std::abs(c_.theta0) <= f.theta_max || f.theta_max == 0, "initial.theta",
            "must be within faults.theta_max = " + format_number(f.theta_max) + " (got " + format_number(c_.theta0) + ")");
  }

  // inputs.type and its signals, identify.* (docs/config.md, docs/identification.md)
  void check_inputs_and_identify() const {
    const auto& in = c_.inputs;
    const double nyquist = 0.5 / c_.sampling_period;
    require(in.type == "auto" || in.type == "constant" || in.type == "file" || in.type == "chirp" || in.type == "multisine",
            "inputs.type", "must be 'auto', 'constant', 'file', 'chirp' or 'multisine' (got '" + in.type + "')");
    require(in.type != "file" || !in.file.empty(), "inputs.type", "is 'file' but inputs.file is not set");
    require(in.type == "auto" || in.type == "file" || in.file.empty(), "inputs.file",
            "is set but inputs.type is '" + in.type + "' (use inputs.type file or auto, or remove inputs.file)");
    if (in.type == "chirp") {
      const auto& ch = in.chirp;
      require(ch.f0 >= 0, "inputs.chirp.f0", "must be >= 0 (got " + format_number(ch.f0) + ")");
      require(ch.f1 >= 0, "inputs.chirp.f1", "must be >= 0 (got " + format_number(ch.f1) + ")");
      require(ch.duration > 0, "inputs.chirp.duration", "must be > 0 (got " + format_number(ch.duration) + ")");
      const std::string big = ch.f1 >= ch.f0 ? "inputs.chirp.f1" : "inputs.chirp.f0";
      require(std::max(ch.f0, ch.f1) < nyquist, big,
              "must be below the Nyquist frequency 1 / (2 sampling.period) = " + format_number(nyquist) + " Hz");
    }
    if (in.type == "multisine") {
      const auto& ms = in.multisine;
      if (ms.frequencies.empty()) {
        require(ms.count >= 1, "inputs.multisine.count", "must be >= 1 (got " + std::to_string(ms.count) + ")");
        require(ms.f_min > 0, "inputs.multisine.f_min", "must be > 0 (got " + format_number(ms.f_min) + ")");
        require(ms.f_max >= ms.f_min, "inputs.multisine.f_max",
                "must be >= inputs.multisine.f_min (got " + format_number(ms.f_max) + ")");
        require(ms.f_max < nyquist, "inputs.multisine.f_max",
                "must be below the Nyquist frequency 1 / (2 sampling.period) = " + format_number(nyquist) + " Hz");
      }
      for (double f : ms.frequencies)
        require(f > 0 && f < nyquist, "inputs.multisine.frequencies",
                "every frequency must be > 0 and below the Nyquist frequency " + format_number(nyquist) + " Hz (got " +
                    format_number(f) + ")");
    }
    const auto& id = c_.identify;
    try {
      (void)parse_parameter_list(id.fit, "identify.fit");
    } catch (const std::invalid_argument& e) {
      bad("identify.fit", std::string(e.what()).substr(std::string("identify.fit: ").size()));
    }
    const std::pair<const char*, const std::vector<double>*> bounds[] = {{"identify.bounds.EI", &id.bounds.EI},
                                                                         {"identify.bounds.rho_A", &id.bounds.rho_A},
                                                                         {"identify.bounds.tip_mass", &id.bounds.tip_mass},
                                                                         {"identify.bounds.hub_inertia", &id.bounds.hub_inertia}};
    for (const auto& [key, b] : bounds)
      require(b->empty() || (b->size() == 2 && (*b)[0] > 0 && (*b)[0] < (*b)[1]), key,
              "must be [] (unbounded) or [lower, upper] with 0 < lower < upper");
    require(id.loss == "none" || id.loss == "huber" || id.loss == "cauchy", "identify.loss",
            "must be 'none', 'huber' or 'cauchy' (got '" + id.loss + "')");
    require(id.loss_scale > 0, "identify.loss_scale", "must be > 0 (got " + format_number(id.loss_scale) + ")");
    require(id.max_iterations >= 1, "identify.max_iterations", "must be >= 1 (got " + std::to_string(id.max_iterations) + ")");
    require(id.function_tolerance >= 0, "identify.function_tolerance", "must be >= 0");
    require(id.parameter_tolerance >= 0, "identify.parameter_tolerance", "must be >= 0");
    require(id.gradient_tolerance >= 0, "identify.gradient_tolerance", "must be >= 0");
    require(id.diff_step > 0 && id.diff_step <= 0.1, "identify.diff_step",
            "must be in (0, 0.1] (got " + format_number(id.diff_step) + ")");
    require(id.max_relative_std > 0, "identify.max_relative_std", "must be > 0 (got " + format_number(id.max_relative_std) + ")");
    require(id.min_sensitivity >= 0, "identify.min_sensitivity", "must be >= 0 (got " + format_number(id.min_sensitivity) + ")");
    require(id.initial_trust_region > 0, "identify.initial_trust_region",
            "must be > 0 (got " + format_number(id.initial_trust_region) + ")");
    // issue 17 (identification from any start): one block
    for (const auto& [key, bd] : {std::pair<const char*, const std::vector<double>*>{"identify.bounds.kelvin_voigt", &id.bounds.kelvin_voigt},
                                  {"identify.bounds.air_damping", &id.bounds.air_damping}})
      require(bd->empty() || (bd->size() == 2 && (*bd)[0] > 0 && (*bd)[0] < (*bd)[1]), key,
              "must be [] (unbounded) or [lower, upper] with 0 < lower < upper");
    require(id.init == "frequency" || id.init == "config", "identify.init", "must be 'frequency' or 'config' (got '" + id.init + "')");
    require(id.init_modes >= 1 && id.init_modes <= 6, "identify.init_modes", "must be in [1, 6] (got " + std::to_string(id.init_modes) + ")");
    require(id.init_f_min >= 0 && id.init_f_min < nyquist, "identify.init_f_min",
            "must be >= 0 and below the Nyquist frequency " + format_number(nyquist) + " Hz (got " + format_number(id.init_f_min) + ")");
    require(id.starts >= 1 && id.starts <= 1000, "identify.starts", "must be in [1, 1000] (got " + std::to_string(id.starts) + ")");
    require(id.start_spread > 0 && id.start_spread < 1, "identify.start_spread",
            "must be in (0, 1) (got " + format_number(id.start_spread) + ")");
    require(id.jobs >= 1 && id.jobs <= 64, "identify.jobs", "must be in [1, 64] (got " + std::to_string(id.jobs) + ")");
  }

  Location location(const std::string& key) const {
    if (where_) {
      const auto it = where_->find(key);
      if (it != where_->end()) return it->second;
    }
    Location l;
    l.text = source_;
    return l;
  }
  [[noreturn]] void bad(const std::string& key, const std::string& msg) const { fail(location(key), key, msg); }
  // controller.lqg.* (control/lqg.hpp): ranges here, the Riccati solvability in design_lqg
  void check_lqg() const {
    const auto& q = c_.lqg;
    require(q.modes >= 0 && (q.modes <= c_.discretization.nodes || c_.controller != "lqg"), "controller.lqg.modes",
            "must be in [0, discretization.nodes] with controller.type lqg (got " + std::to_string(q.modes) + ")");
    require(q.delay == 0 || q.delay == 1, "controller.lqg.delay", "must be 0 or 1 (got " + std::to_string(q.delay) + ")");
    const std::pair<const char*, double> nonneg[] = {
        {"controller.lqg.q_theta", q.q_theta},         {"controller.lqg.q_theta_d", q.q_theta_d},
        {"controller.lqg.q_w_tip", q.q_w_tip},         {"controller.lqg.q_w_tip_d", q.q_w_tip_d},
        {"controller.lqg.q_energy", q.q_energy},       {"controller.lqg.q_int_theta", q.q_int_theta},
        {"controller.lqg.q_int_w_tip", q.q_int_w_tip},
        {"controller.lqg.tau_max", q.tau_max},         {"controller.lqg.F_max", q.F_max}};
    for (const auto& [k, v] : nonneg) require(std::isfinite(v) && v >= 0, k, "must be finite and >= 0 (got " + format_number(v) + ")");
    const std::pair<const char*, double> pos[] = {
        {"controller.lqg.r_tau", q.r_tau},                 {"controller.lqg.r_F", q.r_F},
        {"controller.lqg.sigma_theta", q.sigma_theta},     {"controller.lqg.sigma_theta_d", q.sigma_theta_d},
        {"controller.lqg.sigma_w_tip", q.sigma_w_tip},     {"controller.lqg.sigma_w_tip_d", q.sigma_w_tip_d},
        {"controller.lqg.sigma_w3_tip", q.sigma_w3_tip},   {"controller.lqg.process_tau", q.process_tau},
        {"controller.lqg.process_F", q.process_F}};
    for (const auto& [k, v] : pos) require(std::isfinite(v) && v > 0, k, "must be finite and > 0 (got " + format_number(v) + ")");
    try {
      (void)parse_lqg_outputs(c_.lqg_outputs);
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      const std::string key = "controller.lqg.outputs";
      require(false, key, msg.rfind(key, 0) == 0 ? msg.substr(key.size() + (msg.size() > key.size() + 1 ? 1 : 0)) : msg);
    }
    require(c_.controller != "lqg" || c_.loop_mode == "sampled", "loop.mode", "controller.type 'lqg' is a sampled controller: use 'sampled'");
  }

  void require(bool ok, const std::string& key, const std::string& msg) const {
    if (!ok) bad(key, msg);
  }

 private:
  const SimulationConfig& c_;
  const std::map<std::string, Location>* where_;
  std::string source_;
};

SimulationConfig finish(Loader& loader, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) loader.apply_override(o);
  SimulationConfig& cfg = loader.config();
  Validator v(cfg, &loader.where(), loader.source());
  v.run();
  // the open-loop input table is used only without a controller: check it now so that a bad
  // table is a configuration error, not a failure in the middle of a run
  if (cfg.controller == "none" && !cfg.inputs.file.empty()) {
    try {
      (void)InputTable::read(cfg.inputs.file);
    } catch (const std::exception& e) {
      std::string msg = e.what();
      if (msg.rfind("inputs.file: ", 0) == 0) msg = msg.substr(13);
      v.bad("inputs.file", msg);
    }
  }
  return cfg;
}

}  // namespace

SimulationConfig load_config(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open configuration file (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": cannot read configuration file");
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  Loader loader(path, dir);
  loader.load_yaml(ss.str());
  return finish(loader, overrides);
}

SimulationConfig load_config_string(const std::string& yaml, const std::vector<std::string>& overrides,
                                    const std::string& source_name) {
  Loader loader(source_name, "");
  loader.load_yaml(yaml);
  return finish(loader, overrides);
}

void validate_config(const SimulationConfig& cfg) { Validator(cfg, nullptr, "config").run(); }

std::string config_key_suggestion(const std::string& unknown_key) { return suggestion(unknown_key); }

std::vector<std::string> config_keys() {
  std::vector<std::string> out;
  for (const Field& f : fields()) out.emplace_back(f.path);
  return out;
}

std::string dump_config(const SimulationConfig& cfg_in) {
  SimulationConfig cfg = cfg_in;
  std::ostringstream out;
  out << "# flexarm-sim configuration, fully resolved (docs/config.md)\n";
  std::vector<std::string> open;  // currently open sections
  for (const Field& f : fields()) {
    std::vector<std::string> parts;
    {
      std::string p = f.path;
      for (std::size_t i; (i = p.find('.')) != std::string::npos; p = p.substr(i + 1)) parts.push_back(p.substr(0, i));
      parts.push_back(p);
    }
    const std::vector<std::string> secs(parts.begin(), parts.end() - 1);
    std::size_t common = 0;
    while (common < open.size() && common < secs.size() && open[common] == secs[common]) ++common;
    for (std::size_t i = common; i < secs.size(); ++i) out << std::string(2 * i, ' ') << secs[i] << ":\n";
    open = secs;
    out << std::string(2 * secs.size(), ' ') << parts.back() << ": ";
    void* p = f.get(cfg);
    switch (f.kind) {
      case Kind::Real:
        out << format_number(*static_cast<double*>(p));
        break;
      case Kind::Int:
        out << *static_cast<int*>(p);
        break;
      case Kind::Long:
        out << *static_cast<long*>(p);
        break;
      case Kind::Seed:
        out << *static_cast<std::uint64_t*>(p);
        break;
      case Kind::Bool:
        out << (*static_cast<bool*>(p) ? "true" : "false");
        break;
      case Kind::String:
      case Kind::Path:
        out << yaml_quote(*static_cast<std::string*>(p));
        break;
      case Kind::RealList: {
        const auto& vs = *static_cast<std::vector<double>*>(p);
        out << "[";
        for (std::size_t i = 0; i < vs.size(); ++i) out << (i ? ", " : "") << format_number(vs[i]);
        out << "]";
        break;
      }
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace flexarm
