#pragma once
/// @file config_loader.hpp
/// YAML configuration files for flexarm-sim (docs/config.md describes every key).
///
/// The file is a nested map (plant.EI, discretization.nodes, controller.pds.kp, ...); every key
/// is optional and defaults to the value in SimulationConfig. Unknown keys, wrong types and
/// out-of-range values are rejected with a ConfigError whose message names the source, the
/// line:column (when known), the full key path and the problem, e.g.
///   configs/x.yaml:12:5: plant.EI: expected a number, got 'abc'
/// `--set key=value` overrides are applied on top of the file before validation.
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

/// Invalid configuration: bad YAML, unknown key, wrong type, value out of range.
class ConfigError : public std::runtime_error {
 public:
  /// message: the full, formatted message (what()); key: the key path ("" if none);
  /// line/column: 1-based position in the source (0 if unknown).
  explicit ConfigError(const std::string& message, std::string key = {}, int line = 0, int column = 0)
      : std::runtime_error(message), key_(std::move(key)), line_(line), column_(column) {}
  const std::string& key() const noexcept { return key_; }
  int line() const noexcept { return line_; }
  int column() const noexcept { return column_; }

 private:
  std::string key_;
  int line_ = 0, column_ = 0;
};

/// Load a configuration file and apply `key=value` overrides (values parsed as YAML scalars).
/// Relative inputs.file paths in the file resolve against the file's directory (the result is
/// absolute); relative paths given with --set resolve against the working directory.
SimulationConfig load_config(const std::string& path, const std::vector<std::string>& overrides = {});

/// As load_config, from YAML text; source_name is used in messages, relative inputs.file paths
/// are left as they are (relative to the working directory).
SimulationConfig load_config_string(const std::string& yaml, const std::vector<std::string>& overrides = {},
                                    const std::string& source_name = "<string>");

/// Range checks on a configuration (what load_config does after parsing). Throws ConfigError
/// naming the key. Does not read inputs.file.
void validate_config(const SimulationConfig& cfg);

/// Every declared range of a single key that validate_config checks whatever the other keys say
/// (the blocks' declarations, e.g. visit_ranges in control/mpoc.hpp, and the loader's own), each
/// with cfg's value, in validation order. Ranges that depend on other keys (plant.modes, the
/// Nyquist bounds, ...) are not here. For tools and the test against docs/config.md.
std::vector<std::pair<Range, double>> config_ranges(const SimulationConfig& cfg);

/// What is allowed but probably not meant in a valid configuration (an anti-alias cut-off above
/// the Nyquist frequency, the explicit MPOC at a sampling period it diverges at), one sentence
/// each, without a prefix; empty when there is nothing to say. flexarm-sim run and validate print
/// them to stderr as "flexarm-sim: warning: ...".
std::vector<std::string> config_warnings(const SimulationConfig& cfg);

/// Fully resolved YAML (every key, numbers printed so that they read back bit-identically);
/// load_config_string(dump_config(c)) == c.
std::string dump_config(const SimulationConfig& cfg);

/// " (did you mean 'plant.EI'?)" for an unknown key path (the closest known key or section, or
/// the same leaf name in another section), "" if nothing is close. Used by the sweep spec too.
std::string config_key_suggestion(const std::string& unknown_key);

/// The value of one key as the YAML text dump_config writes (an option's word, "mpoc"; a number
/// that reads back bit-identically), for messages. Throws ConfigError for an unknown key.
std::string config_value(const SimulationConfig& cfg, const std::string& key);

/// Set one key from its YAML text as `--set key=value` does (an option's word becomes its enum;
/// types are checked, ranges are not: call validate_config). Throws ConfigError naming the key.
void set_config_value(SimulationConfig& cfg, const std::string& key, const std::string& value);

/// All leaf key paths the loader knows ("plant.EI", "controller.pds.kp", ...), in file order.
std::vector<std::string> config_keys();

}  // namespace flexarm
