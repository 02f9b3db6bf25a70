// Loading (src/io/config/schema.hpp): YAML text and --set overrides into a SimulationConfig, and
// the way back (dump_config). Types are checked here, ranges in validation.cpp.
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "io/config/schema.hpp"
#include "flexarm/io/input_table.hpp"

namespace flexarm {

using namespace config;

namespace {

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

bool is_quoted(const YAML::Node& n) { return n.Tag() == "!"; }

// ---------------------------------------------------------------------------------------------
// Loader.

class Loader {
 public:
  Loader(std::string source, std::string base_dir, SimulationConfig start = {})
      : source_(std::move(source)), base_dir_(std::move(base_dir)), cfg_(std::move(start)) {}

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
    if (!root.IsMap()) fail(at_mark(source_, root.Mark()), "", "the top level must be a map of sections, got " + describe_yaml(root));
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
      if (!key.IsScalar()) fail(kloc, prefix, "keys must be plain names, got " + describe_yaml(key));
      const std::string name = key.Scalar();
      const std::string full = prefix.empty() ? name : prefix + "." + name;
      if (!seen.insert(name).second) fail(kloc, full, "duplicate key");
      if (sections().count(full)) {
        if (value.IsNull()) continue;
        if (!value.IsMap()) fail(value_location(key, value), full, "expected a map, got " + describe_yaml(value));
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
        if (!scalar || is_quoted(v)) fail(loc, key, "expected a number, got " + describe_yaml(v));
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
        if (!scalar || is_quoted(v)) fail(loc, key, "expected an integer, got " + describe_yaml(v));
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
        if (!scalar || is_quoted(v)) fail(loc, key, "expected a bool (true or false), got " + describe_yaml(v));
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
        if (!scalar) fail(loc, key, "expected a string, got " + describe_yaml(v));
        *static_cast<std::string*>(p) = v.Scalar();
        break;
      }
      case Kind::Choice: {  // the one place where the words of an option become its enum
        if (!scalar) fail(loc, key, "expected a string, got " + describe_yaml(v));
        int value = 0;
        if (!choice_value(f, v.Scalar(), value))
          fail(loc, key, "must be " + choice_words(f) + " (got '" + v.Scalar() + "')");
        f.write(p, value);
        break;
      }
      case Kind::Path: {
        std::string s;
        if (v.IsNull() || (scalar && !is_quoted(v) && (v.Scalar() == "~" || lower(v.Scalar()) == "null"))) {
          s.clear();
        } else if (!scalar) {
          fail(loc, key, "expected a file name, got " + describe_yaml(v));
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
        if (!v.IsNull() && !v.IsSequence()) fail(loc, key, "expected a list of numbers, e.g. [1, 2], got " + describe_yaml(v));
        for (std::size_t i = 0; v.IsSequence() && i < v.size(); ++i) {
          const YAML::Node e = v[i];
          const Location eloc = (!from_file || e.Mark().is_null()) ? loc : at_mark(source_, e.Mark());
          if (!e.IsScalar() || is_quoted(e)) fail(eloc, key, "expected a list of numbers, element " + std::to_string(i + 1) + " is " + describe_yaml(e));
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

SimulationConfig finish(Loader& loader, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) loader.apply_override(o);
  SimulationConfig& cfg = loader.config();
  validate(cfg, &loader.where(), loader.source());
  // the open-loop input table is used only without a controller: check it now so that a bad
  // table is a configuration error, not a failure in the middle of a run
  if (cfg.controller == ControllerKind::None && !cfg.inputs.file.empty()) {
    try {
      (void)InputTable::read(cfg.inputs.file);
    } catch (const std::exception& e) {
      std::string msg = e.what();
      if (msg.rfind("inputs.file: ", 0) == 0) msg = msg.substr(13);
      fail_key(&loader.where(), loader.source(), "inputs.file", msg);
    }
  }
  return cfg;
}

}  // namespace

std::string config::describe_yaml(const YAML::Node& n) {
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

void validate_config(const SimulationConfig& cfg) { validate(cfg, nullptr, "config"); }

std::vector<std::string> config_warnings(const SimulationConfig& cfg) { return warnings(cfg); }

std::string config_key_suggestion(const std::string& unknown_key) { return suggestion(unknown_key); }

void set_config_value(SimulationConfig& cfg, const std::string& key, const std::string& value) {
  Loader loader("--set", "", cfg);
  loader.apply_override(key + "=" + value);
  cfg = loader.config();
}

std::vector<std::string> config_keys() {
  std::vector<std::string> out;
  for (const Field& f : fields()) out.emplace_back(f.path);
  return out;
}

namespace {
// A key's value as YAML text; quote: strings and option words in double quotes (dump_config)
std::string value_text(const Field& f, SimulationConfig& cfg, bool quote) {
  std::ostringstream out;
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
    case Kind::Choice:
      out << (quote ? yaml_quote(choice_word(f, cfg)) : choice_word(f, cfg));
      break;
    case Kind::String:
    case Kind::Path:
      out << (quote ? yaml_quote(*static_cast<std::string*>(p)) : *static_cast<std::string*>(p));
      break;
    case Kind::RealList: {
      const auto& vs = *static_cast<std::vector<double>*>(p);
      out << "[";
      for (std::size_t i = 0; i < vs.size(); ++i) out << (i ? ", " : "") << format_number(vs[i]);
      out << "]";
      break;
    }
  }
  return out.str();
}
}  // namespace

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
    out << std::string(2 * secs.size(), ' ') << parts.back() << ": " << value_text(f, cfg, true) << "\n";
  }
  return out.str();
}

std::string config_value(const SimulationConfig& cfg_in, const std::string& key) {
  const Field* f = find_field(key);
  if (!f) throw ConfigError("unknown key '" + key + "'" + suggestion(key), key);
  SimulationConfig cfg = cfg_in;
  return value_text(*f, cfg, false);
}

}  // namespace flexarm
