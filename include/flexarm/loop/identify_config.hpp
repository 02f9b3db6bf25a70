#pragma once
/// @file identify_config.hpp
/// Settings of `flexarm-sim identify` (config keys identify.*, docs/identification.md): which
/// plant parameters are fitted, their bounds, the loss and the solver tolerances. Plain data;
/// the fit itself is flexarm/identify/identification.hpp (needs Ceres).
#include <array>
#include <cctype>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexarm/model/parameters.hpp"

namespace flexarm {

/// identify.bounds.<name>: [lower, upper] (empty: unbounded), 0 < lower < upper.
/// <name> one of EI, rho_A, tip_mass, hub_inertia, kelvin_voigt, air_damping.
struct IdentifyBounds {
  std::vector<double> EI, rho_A, tip_mass, hub_inertia, kelvin_voigt, air_damping;
};

/// identify.init: frequency (start from the measured modal frequencies) | config (plant.* as given).
enum class IdentifyInit { Frequency, Config };
/// identify.gradient: the Jacobian of the fit, by forward sensitivities of the plant (IDAS) or central differences.
enum class IdentifyGradient { Sensitivities, Central };
/// identify.loss: the robust loss on the normalised residuals (none: least squares).
enum class IdentifyLoss { None, Huber, Cauchy };

struct IdentifyConfig {
  std::string fit = "EI,rho_A,tip_mass,hub_inertia";  ///< identify.fit: comma-separated plant.* names
  IdentifyBounds bounds;                               ///< identify.bounds.{EI,rho_A,tip_mass,hub_inertia}
  IdentifyLoss loss = IdentifyLoss::None;              ///< identify.loss: none | huber | cauchy
  double loss_scale = 1.0;                             ///< identify.loss_scale (normalised residual units)
  bool use_w3 = false;                                 ///< identify.use_w3: also fit the w3_tip column
  int max_iterations = 50;                             ///< identify.max_iterations
  double function_tolerance = 1e-10;                   ///< identify.function_tolerance (Ceres)
  double parameter_tolerance = 1e-10;                  ///< identify.parameter_tolerance (Ceres)
  double gradient_tolerance = 1e-12;                   ///< identify.gradient_tolerance (Ceres)
  double diff_step = 1e-3;                             ///< identify.diff_step: central-difference step in ln(p)
  IdentifyGradient gradient = IdentifyGradient::Sensitivities;  ///< identify.gradient: sensitivities | central
  /// identify.floor_factor: the simulated outputs' error is taken as this times (atol + rtol |y|);
  /// the fit stops when its cost or a step's decrease reaches what that error resolves (0: off)
  double floor_factor = 10;
  double max_relative_std = 0.25;                      ///< identify.max_relative_std: larger std/value -> not identifiable
  double min_sensitivity = 1e-6;                       ///< identify.min_sensitivity: smaller RMS output change per unit ln(p) -> not identifiable
  double initial_trust_region = 1e4;                   ///< identify.initial_trust_region (Ceres initial_trust_region_radius)
  // issue 17: frequency-domain start, multi-start
  IdentifyInit init = IdentifyInit::Frequency;  ///< identify.init
  int init_modes = 2;              ///< identify.init_modes: at most this many flexible modes are measured and matched
  double init_f_min = 0;           ///< identify.init_f_min [Hz]: spectral peaks below are ignored; 0 = half the start model's first free-hub mode
  int starts = 1;                  ///< identify.starts: number of starts (1 = only the config / frequency start)
  int seed = 1;                    ///< identify.seed: seed of the extra starts' random factors
  double start_spread = 0.3;       ///< identify.start_spread: extra start k multiplies each fitted parameter by U(1 - s, 1 + s)
  int jobs = 1;                    ///< identify.jobs (--jobs): starts fitted in parallel
};

/// One parameter `identify` can fit: its name (the key under plant.), the short name identify.fit
/// also accepts, the member of Parameters it is, and its identify.bounds.<name>.
struct IdentifiableParameter {
  const char* name;
  const char* alias;  ///< nullptr: none
  double Parameters::*value;
  std::vector<double> IdentifyBounds::*bounds;
};

/// The parameters `identify` can fit, the one table of their names.
inline const std::array<IdentifiableParameter, 6>& identifiable_parameters() {
  static const std::array<IdentifiableParameter, 6> p = {{{"EI", nullptr, &Parameters::EI, &IdentifyBounds::EI},
                                                          {"rho_A", nullptr, &Parameters::rho_A, &IdentifyBounds::rho_A},
                                                          {"tip_mass", nullptr, &Parameters::tip_mass, &IdentifyBounds::tip_mass},
                                                          {"hub_inertia", nullptr, &Parameters::hub_inertia, &IdentifyBounds::hub_inertia},
                                                          {"kelvin_voigt", "kv", &Parameters::kelvin_voigt, &IdentifyBounds::kelvin_voigt},
                                                          {"air_damping", "air", &Parameters::air_damping, &IdentifyBounds::air_damping}}};
  return p;
}

/// The entry of `name` (not an alias); throws std::invalid_argument for another name.
inline const IdentifiableParameter& identifiable_parameter(const std::string& name) {
  for (const auto& p : identifiable_parameters())
    if (name == p.name) return p;
  throw std::invalid_argument("unknown plant parameter '" + name + "'");
}

/// The names of identifiable_parameters(), in order.
inline const std::vector<std::string>& identifiable_parameter_names() {
  static const std::vector<std::string> n = [] {
    std::vector<std::string> out;
    for (const auto& p : identifiable_parameters()) out.emplace_back(p.name);
    return out;
  }();
  return n;
}

/// "EI,rho_A,tip_mass,hub_inertia,kelvin_voigt (kv),air_damping (air)": the names and aliases, for messages.
inline std::string identifiable_parameter_list() {
  std::string out;
  for (const auto& p : identifiable_parameters()) {
    if (!out.empty()) out += ',';
    out += p.name;
    if (p.alias) out += std::string(" (") + p.alias + ")";
  }
  return out;
}

/// Splits "EI, rho_A" into names (the aliases of identifiable_parameters() become names); throws std::invalid_argument (naming `what`) on an unknown
/// name, a duplicate or an empty list.
inline std::vector<std::string> parse_parameter_list(const std::string& list, const std::string& what) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&]() {
    std::string s;
    for (char c : cur)
      if (!std::isspace(static_cast<unsigned char>(c))) s += c;
    cur.clear();
    if (s.rfind("plant.", 0) == 0) s = s.substr(6);
    if (s.empty()) throw std::invalid_argument(what + ": empty parameter name in '" + list + "'");
    bool known = false;
    for (const auto& p : identifiable_parameters()) {
      if (p.alias && s == p.alias) s = p.name;
      known = known || s == p.name;
    }
    if (!known)
      throw std::invalid_argument(what + ": unknown parameter '" + s + "' (expected a comma-separated subset of " +
                                  identifiable_parameter_list() + ")");
    for (const auto& o : out)
      if (o == s) throw std::invalid_argument(what + ": parameter '" + s + "' given twice");
    out.push_back(s);
  };
  for (char c : list) {
    if (c == ',')
      flush();
    else
      cur += c;
  }
  flush();
  return out;
}

}  // namespace flexarm
