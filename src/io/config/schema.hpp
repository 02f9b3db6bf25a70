#pragma once
/// @file schema.hpp (private to the library)
/// The configuration schema: every leaf key of a flexarm YAML file, its kind and where it lives
/// in SimulationConfig, and for the enumerated options the words a file may use. Shared by the
/// three parts of the loader: src/io/config/schema.cpp (the table), loading.cpp (YAML to
/// SimulationConfig, dump_config) and validation.cpp (ranges and cross-key rules).
#include <map>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "flexarm/io/config_loader.hpp"

namespace YAML {
class Node;
}

namespace flexarm::config {

/// Seed: std::uint64_t >= 0; RealList: std::vector<double>; Choice: an enum (or bool) read from
/// one of a fixed set of words.
enum class Kind { Real, Int, Long, Seed, Bool, String, Path, RealList, Choice };

/// One word of an enumerated option and the value (the enum's, as int) it stands for.
struct Choice {
  const char* word;
  int value;
};

struct Field {
  const char* path;
  Kind kind;
  void* (*get)(SimulationConfig&);
  int (*read)(const void*) = nullptr;    ///< Choice: the member's value as int
  void (*write)(void*, int) = nullptr;   ///< Choice: store a value
  std::vector<Choice> choices = {};      ///< Choice: the accepted words, in the order messages list them
};

/// Read and write an enum (or bool) member through an int.
template <class T>
struct ChoiceAccess {
  static int read(const void* p) { return static_cast<int>(*static_cast<const T*>(p)); }
  static void write(void* p, int v) { *static_cast<T*>(p) = static_cast<T>(v); }
};

/// Every leaf key, in file order (dump_config writes them in this order).
const std::vector<Field>& fields();
const Field* find_field(const std::string& path);
/// Maps (sections): every proper prefix of a leaf path.
const std::set<std::string>& sections();

/// "'a', 'b' or 'c'": the words of a Choice field, for messages.
std::string choice_words(const Field& f);
/// The word of a Choice field's current value ("" if the value is none of them).
std::string choice_word(const Field& f, const SimulationConfig& c);
/// The value of `word` for a Choice field; false if the word is not one of its choices.
bool choice_value(const Field& f, const std::string& word, int& value);

/// " (did you mean 'plant.EI'?)" or "".
std::string suggestion(const std::string& unknown);
std::string lower(std::string s);
/// The shortest text that reads back as v (integral values as integers).
std::string format_number(double v);
std::string yaml_quote(const std::string& s);
/// What a YAML node is, for a message: "a list", "a map", "an empty value", '1e3' or, quoted in
/// the file, string '1e3'. The loader's and the sweep spec's messages (src/io/sweep.cpp).
std::string describe_yaml(const YAML::Node& n);

/// Where a value came from: "file:line:col", "file" or "--set 'k=v'".
struct Location {
  std::string text;
  int line = 0, column = 0;
};
[[noreturn]] void fail(const Location& loc, const std::string& key, const std::string& msg);

/// Range and cross-key checks of a loaded configuration (validation.cpp). where: the location
/// of each key that was set (nullptr for a programmatic configuration); source: the text for
/// keys without a location. Throws ConfigError naming the first offending key.
void validate(const SimulationConfig& c, const std::map<std::string, Location>* where, const std::string& source);
/// The warnings of a valid configuration (config_warnings, io/config_loader.hpp).
std::vector<std::string> warnings(const SimulationConfig& c);
/// Throws the ConfigError for `key` at its location (or at source).
[[noreturn]] void fail_key(const std::map<std::string, Location>* where, const std::string& source, const std::string& key,
                           const std::string& msg);

}  // namespace flexarm::config
