#include "flexarm/io/sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <limits>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "flexarm/io/csv_writer.hpp"
#include "flexarm/io/run_output.hpp"
#include "flexarm/loop/metrics.hpp"
#include "io/config/schema.hpp"

namespace fs = std::filesystem;

namespace flexarm {

namespace {

[[noreturn]] void spec_fail(const std::string& source, const YAML::Mark& mark, const std::string& key,
                            const std::string& msg) {
  std::string m = source;
  int line = 0, col = 0;
  if (!mark.is_null() && mark.line >= 0) {
    line = mark.line + 1;
    col = mark.column + 1;
    m += ":" + std::to_string(line) + ":" + std::to_string(col);
  }
  m += ": ";
  if (!key.empty()) m += key + ": ";
  m += msg;
  throw ConfigError(m, key, line, col);
}

const std::set<std::string>& known_keys() {
  static const std::set<std::string> k = [] {
    const auto v = config_keys();
    return std::set<std::string>(v.begin(), v.end());
  }();
  return k;
}

void check_key(const std::string& source, const YAML::Node& key, const std::string& where) {
  if (!key.IsScalar()) spec_fail(source, key.Mark(), where, "keys must be configuration key paths, got " + config::describe_yaml(key));
  const std::string k = key.Scalar();
  if (!known_keys().count(k))
    spec_fail(source, key.Mark(), where + "." + k,
              "unknown configuration key '" + k + "'" + config_key_suggestion(k) +
                  " (keys are full paths such as plant.EI; docs/config.md)");
}

SweepValue scalar_value(const std::string& source, const YAML::Node& v, const std::string& key) {
  if (!v.IsScalar()) spec_fail(source, v.Mark(), key, "expected a scalar value, got " + config::describe_yaml(v));
  SweepValue s;
  s.text = v.Scalar();
  if (s.text.find_first_of("\n\r") != std::string::npos) spec_fail(source, v.Mark(), key, "multi-line values are not supported");
  if (v.Tag() == "!") {  // quoted in the spec: keep it a string
    std::string q = "'";
    for (char c : s.text) q += c == '\'' ? std::string("''") : std::string(1, c);
    s.override = q + "'";
  } else {
    s.override = s.text;
  }
  s.line = v.Mark().is_null() ? 0 : v.Mark().line + 1;
  s.column = v.Mark().is_null() ? 0 : v.Mark().column + 1;
  return s;
}

double number_value(const std::string& source, const YAML::Node& v, const std::string& key) {
  if (!v.IsScalar()) spec_fail(source, v.Mark(), key, "expected a number, got " + config::describe_yaml(v));
  const std::string t = v.Scalar();
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(x))
    spec_fail(source, v.Mark(), key, "expected a finite number, got '" + t + "'");
  return x;
}

std::uint64_t unsigned_value(const std::string& source, const YAML::Node& v, const std::string& key, std::uint64_t min) {
  if (!v.IsScalar()) spec_fail(source, v.Mark(), key, "expected a non-negative integer, got " + config::describe_yaml(v));
  const std::string t = v.Scalar();
  char* end = nullptr;
  errno = 0;
  const unsigned long long x = std::strtoull(t.c_str(), &end, 10);
  if (t.empty() || t[0] == '-' || t[0] == '+' || end != t.c_str() + t.size() || errno == ERANGE || x < min)
    spec_fail(source, v.Mark(), key,
              "expected an integer >= " + std::to_string(min) + " (decimal, at most 2^64 - 1), got '" + t + "'");
  return std::uint64_t(x);
}

/// grid.sample: count, seed and one distribution map per key (docs/sweeps.md)
constexpr std::uint64_t kMaxSampleCount = 10000000;  // every case is expanded in memory before anything runs
SweepAxis read_sample_block(const std::string& source, const YAML::Node& block, std::set<std::string>& used) {
  if (!block.IsMap()) spec_fail(source, block.Mark(), "grid.sample", "expected a map with count, seed and key: {dist: ...}, got " + config::describe_yaml(block));
  SweepAxis a;
  a.sample = true;
  bool have_count = false, have_seed = false;
  for (auto it = block.begin(); it != block.end(); ++it) {
    const std::string k = it->first.IsScalar() ? it->first.Scalar() : "";
    if (k == "count") {
      const std::uint64_t n = unsigned_value(source, it->second, "grid.sample.count", 1);
      if (n > kMaxSampleCount)
        spec_fail(source, it->second.Mark(), "grid.sample.count",
                  "at most " + std::to_string(kMaxSampleCount) + " draws, got " + std::to_string(n));
      a.count = std::size_t(n);
      have_count = true;
      continue;
    }
    if (k == "seed") {
      a.seed = unsigned_value(source, it->second, "grid.sample.seed", 0);
      have_seed = true;
      continue;
    }
    check_key(source, it->first, "grid.sample");
    const std::string where = "grid.sample." + k;
    if (!used.insert(k).second) spec_fail(source, it->first.Mark(), where, "key is set or swept more than once");
    const YAML::Node m = it->second;
    if (!m.IsMap())
      spec_fail(source, m.Mark(), where,
                "expected a distribution map such as {dist: uniform, min: 1, max: 2}, got " + config::describe_yaml(m));
    SampleDistribution d;
    d.line = it->first.Mark().is_null() ? 0 : it->first.Mark().line + 1;
    d.column = it->first.Mark().is_null() ? 0 : it->first.Mark().column + 1;
    const YAML::Node dist = m["dist"];
    if (!dist || !dist.IsScalar())
      spec_fail(source, m.Mark(), where + ".dist", "missing dist (uniform, normal, lognormal or choice)");
    const std::string dn = dist.Scalar();
    std::vector<std::string> params;
    if (dn == "uniform") d.kind = SampleDistribution::Kind::Uniform, params = {"min", "max"};
    else if (dn == "normal") d.kind = SampleDistribution::Kind::Normal, params = {"mean", "sd"};
    else if (dn == "lognormal") d.kind = SampleDistribution::Kind::Lognormal, params = {"mu", "sigma"};
    else if (dn == "choice") d.kind = SampleDistribution::Kind::Choice, params = {"values", "weights"};
    else spec_fail(source, dist.Mark(), where + ".dist", "unknown distribution '" + dn + "' (uniform, normal, lognormal, choice)");
    for (auto p = m.begin(); p != m.end(); ++p) {
      const std::string pn = p->first.IsScalar() ? p->first.Scalar() : "";
      if (pn != "dist" && std::find(params.begin(), params.end(), pn) == params.end())
        spec_fail(source, p->first.Mark(), where + "." + pn,
                  "unknown parameter '" + pn + "' of dist " + dn + " (expected " + params[0] + ", " + params[1] + ")");
    }
    if (d.kind != SampleDistribution::Kind::Choice) {
      for (const auto& pn : params)
        if (!m[pn]) spec_fail(source, m.Mark(), where + "." + pn, "missing parameter " + pn + " of dist " + dn);
      d.a = number_value(source, m[params[0]], where + "." + params[0]);
      d.b = number_value(source, m[params[1]], where + "." + params[1]);
      if (d.kind == SampleDistribution::Kind::Uniform && !(d.b > d.a))
        spec_fail(source, m[params[1]].Mark(), where + ".max", "max must be greater than min");
      if (d.kind != SampleDistribution::Kind::Uniform && !(d.b >= 0))
        spec_fail(source, m[params[1]].Mark(), where + "." + params[1], params[1] + " must be >= 0");
    } else {
      const YAML::Node vals = m["values"];
      if (!vals || !vals.IsSequence() || vals.size() == 0)
        spec_fail(source, vals ? vals.Mark() : m.Mark(), where + ".values", "expected a non-empty list of values");
      for (const auto& v : vals) d.values.push_back(scalar_value(source, v, where + ".values"));
      const YAML::Node w = m["weights"];
      if (w) {
        if (!w.IsSequence() || w.size() != vals.size())
          spec_fail(source, w.Mark(), where + ".weights",
                    "expected a list of " + std::to_string(vals.size()) + " weights (one per value)");
        double total = 0;
        for (const auto& x : w) {
          const double v = number_value(source, x, where + ".weights");
          if (v < 0) spec_fail(source, x.Mark(), where + ".weights", "weights must be >= 0");
          d.weights.push_back(v);
          total += v;
        }
        if (!(total > 0)) spec_fail(source, w.Mark(), where + ".weights", "at least one weight must be > 0");
      } else {
        d.weights.assign(vals.size(), 1.0);
      }
    }
    a.keys.push_back(k);
    a.dists.push_back(std::move(d));
  }
  if (!have_count) spec_fail(source, block.Mark(), "grid.sample.count", "missing count (the number of draws)");
  if (!have_seed) spec_fail(source, block.Mark(), "grid.sample.seed", "missing seed (an integer; the draws are a function of it)");
  if (a.keys.empty()) spec_fail(source, block.Mark(), "grid.sample", "no key to draw (add e.g. plant.EI: {dist: uniform, min: 3600, max: 5400})");
  return a;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string join_csv(const std::vector<std::string>& cells) {
  std::string l;
  for (std::size_t i = 0; i < cells.size(); ++i) l += (i ? "," : "") + csv_field(cells[i]);
  return l;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw SweepError("cannot read '" + p.string() + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

/// splits one CSV line as written by join_csv (quoted fields with doubled quotes)
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

/// the row prefix case,name,values... that identifies a case in its summary file
std::string row_prefix(const SweepCase& c) {
  std::vector<std::string> cells{std::to_string(c.index), c.name};
  cells.insert(cells.end(), c.values.begin(), c.values.end());
  return join_csv(cells) + ",";
}

}  // namespace

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double sample_uniform01(std::uint64_t seed, const std::string& key, std::uint64_t j, std::uint64_t stream) {
  std::uint64_t fnv = 0xCBF29CE484222325ull;  // FNV-1a 64 of the key's bytes
  for (unsigned char c : key) fnv = (fnv ^ c) * 0x100000001B3ull;
  const std::uint64_t h = splitmix64(splitmix64(splitmix64(splitmix64(seed) ^ fnv) ^ j) ^ stream);
  return (double(h >> 11) + 0.5) * 0x1.0p-53;  // in (0, 1), exact
}

std::size_t sample_draw(const SampleDistribution& d, std::uint64_t seed, const std::string& key, std::uint64_t j, double* x) {
  const double u0 = sample_uniform01(seed, key, j, 0);
  constexpr double two_pi = 6.283185307179586476925286766559;
  switch (d.kind) {
    case SampleDistribution::Kind::Uniform:
      *x = d.a + (d.b - d.a) * u0;
      return 0;
    case SampleDistribution::Kind::Normal:
    case SampleDistribution::Kind::Lognormal: {
      const double z = std::sqrt(-2.0 * std::log(u0)) * std::cos(two_pi * sample_uniform01(seed, key, j, 1));
      *x = d.kind == SampleDistribution::Kind::Normal ? d.a + d.b * z : std::exp(d.a + d.b * z);
      return 0;
    }
    case SampleDistribution::Kind::Choice: {
      double total = 0;
      for (double w : d.weights) total += w;
      const double t = u0 * total;
      double cum = 0;
      std::size_t last = 0;
      for (std::size_t i = 0; i < d.weights.size(); ++i) {
        if (d.weights[i] <= 0) continue;
        last = i;
        cum += d.weights[i];
        if (t < cum) return i;
      }
      return last;  // t rounded up to the total
    }
  }
  return 0;
}

std::vector<std::string> SweepSpec::keys() const {
  std::vector<std::string> k;
  for (const auto& a : axes) k.insert(k.end(), a.keys.begin(), a.keys.end());
  return k;
}

SweepSpec parse_sweep_spec(const std::string& yaml, const std::string& source, const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    spec_fail(source, e.mark, "", "invalid YAML: " + e.msg);
  }
  if (!root.IsMap()) spec_fail(source, root.Mark(), "", "a sweep spec is a map with base, set and grid, got " + config::describe_yaml(root));
  SweepSpec spec;
  spec.path = source;
  std::set<std::string> used;  // keys set or swept
  YAML::Node base, set, grid, bounds;
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string k = it->first.IsScalar() ? it->first.Scalar() : "";
    if (k == "base") base = it->second;
    else if (k == "set") set = it->second;
    else if (k == "grid") grid = it->second;
    else if (k == "bounds") bounds = it->second;
    else spec_fail(source, it->first.Mark(), "", "unknown sweep spec key '" + k + "' (expected base, set, grid, bounds)");
  }
  if (bounds && !bounds.IsNull()) {
    if (!bounds.IsMap())
      spec_fail(source, bounds.Mark(), "bounds", "expected a map metric: bound (e.g. max_w_beam: 2.0e-4), got " + config::describe_yaml(bounds));
    const std::vector<std::string> names = Metrics::names();
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    for (auto it = bounds.begin(); it != bounds.end(); ++it) {
      if (!it->first.IsScalar()) spec_fail(source, it->first.Mark(), "bounds", "keys must be metric names, got " + config::describe_yaml(it->first));
      const std::string m = it->first.Scalar();
      const std::string where = "bounds." + m;
      if (std::find(names.begin(), names.end(), m) == names.end())
        spec_fail(source, it->first.Mark(), where, "unknown metric '" + m + "' (the summary's metrics: " + list + ")");
      for (const auto& b : spec.bounds)
        if (b.metric == m) spec_fail(source, it->first.Mark(), where, "duplicate bound");
      SweepBound b;
      b.metric = m;
      b.max = number_value(source, it->second, where);
      if (!(b.max > 0)) spec_fail(source, it->second.Mark(), where, "a bound must be > 0, got '" + it->second.Scalar() + "'");
      b.line = it->first.Mark().is_null() ? 0 : it->first.Mark().line + 1;
      spec.bounds.push_back(b);
    }
  }
  if (!base || !base.IsScalar() || base.Scalar().empty())
    spec_fail(source, base ? base.Mark() : root.Mark(), "base", "expected the path of the base config (relative to the spec file)");
  fs::path bp(base.Scalar());
  if (bp.is_relative() && !base_dir.empty()) bp = fs::path(base_dir) / bp;
  spec.base = bp.lexically_normal().string();
  if (set && !set.IsNull()) {
    if (!set.IsMap()) spec_fail(source, set.Mark(), "set", "expected a map key: value, got " + config::describe_yaml(set));
    for (auto it = set.begin(); it != set.end(); ++it) {
      check_key(source, it->first, "set");
      const std::string k = it->first.Scalar();
      if (!used.insert(k).second) spec_fail(source, it->first.Mark(), "set." + k, "duplicate key");
      const SweepValue v = scalar_value(source, it->second, "set." + k);
      spec.set.push_back(k + "=" + v.override);
      spec.set_lines.push_back(v.line);
    }
  }
  if (grid && !grid.IsNull()) {
    if (!grid.IsMap()) spec_fail(source, grid.Mark(), "grid", "expected a map with cartesian, zip and/or sample, got " + config::describe_yaml(grid));
    YAML::Node cart, zip, sample;
    for (auto it = grid.begin(); it != grid.end(); ++it) {
      const std::string k = it->first.IsScalar() ? it->first.Scalar() : "";
      if (k == "cartesian") cart = it->second;
      else if (k == "zip") zip = it->second;
      else if (k == "sample") sample = it->second;
      else spec_fail(source, it->first.Mark(), "grid", "unknown grid block '" + k + "' (expected cartesian, zip, sample)");
    }
    auto read_block = [&](const YAML::Node& block, const std::string& name, bool is_zip) {
      if (!block || block.IsNull()) return;
      if (!block.IsMap()) spec_fail(source, block.Mark(), "grid." + name, "expected a map key: [values], got " + config::describe_yaml(block));
      SweepAxis zaxis;
      zaxis.zip = true;
      YAML::Node first_key;
      for (auto it = block.begin(); it != block.end(); ++it) {
        check_key(source, it->first, "grid." + name);
        const std::string k = it->first.Scalar();
        const std::string where = "grid." + name + "." + k;
        if (!used.insert(k).second) spec_fail(source, it->first.Mark(), where, "key is set or swept more than once");
        const YAML::Node list = it->second;
        if (!list.IsSequence()) spec_fail(source, list.Mark(), where, "expected a list of values, got " + config::describe_yaml(list));
        if (list.size() == 0) spec_fail(source, list.Mark(), where, "empty list of values");
        std::vector<SweepValue> vals;
        for (const auto& v : list) vals.push_back(scalar_value(source, v, where));
        if (is_zip) {
          if (!zaxis.keys.empty() && vals.size() != zaxis.size())
            spec_fail(source, it->first.Mark(), where,
                      "zip lists must have equal length: " + std::to_string(vals.size()) + " values, but " +
                          zaxis.keys.front() + " has " + std::to_string(zaxis.size()));
          zaxis.keys.push_back(k);
          zaxis.values.push_back(std::move(vals));
        } else {
          SweepAxis a;
          a.keys = {k};
          a.values.push_back(std::move(vals));
          spec.axes.push_back(std::move(a));
        }
      }
      if (is_zip && !zaxis.keys.empty()) spec.axes.push_back(std::move(zaxis));
    };
    read_block(cart, "cartesian", false);
    read_block(zip, "zip", true);
    if (sample && !sample.IsNull())
      spec.axes.push_back(read_sample_block(source, sample, used));
  }
  return spec;
}

SweepSpec load_sweep_spec(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot read the sweep spec");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_sweep_spec(ss.str(), path, fs::path(path).parent_path().string());
}

std::string sweep_case_name(int index, int count) {
  int width = 1;
  for (int n = std::max(count - 1, 0); n >= 10; n /= 10) ++width;
  width = std::max(width, 4);
  std::string d = std::to_string(index);
  if (int(d.size()) < width) d.insert(0, std::size_t(width) - d.size(), '0');
  return "case_" + d;
}

std::vector<SweepCase> expand_sweep(const SweepSpec& spec) {
  std::size_t total = 1;
  for (const auto& a : spec.axes) total *= a.size();
  std::vector<SweepCase> cases(total);
  for (std::size_t i = 0; i < total; ++i) {
    SweepCase& c = cases[i];
    c.index = int(i);
    c.name = sweep_case_name(int(i), int(total));
    c.overrides = spec.set;
    // mixed-radix digits, last axis fastest
    std::vector<std::size_t> pos(spec.axes.size());
    std::size_t rest = i;
    for (std::size_t a = spec.axes.size(); a-- > 0;) {
      pos[a] = rest % spec.axes[a].size();
      rest /= spec.axes[a].size();
    }
    for (std::size_t a = 0; a < spec.axes.size(); ++a)
      for (std::size_t k = 0; k < spec.axes[a].keys.size(); ++k) {
        const SweepAxis& ax = spec.axes[a];
        if (ax.sample) {
          double x = 0;
          const std::size_t ci = sample_draw(ax.dists[k], ax.seed, ax.keys[k], pos[a], &x);
          if (ax.dists[k].kind == SampleDistribution::Kind::Choice) {
            c.values.push_back(ax.dists[k].values[ci].text);
            c.overrides.push_back(ax.keys[k] + "=" + ax.dists[k].values[ci].override);
          } else {
            c.values.push_back(csv_number(x));  // shortest round-trip decimal: the loader reads back the same double
            c.overrides.push_back(ax.keys[k] + "=" + c.values.back());
          }
          continue;
        }
        const SweepValue& v = ax.values[k][pos[a]];
        c.values.push_back(v.text);
        c.overrides.push_back(ax.keys[k] + "=" + v.override);
      }
  }
  return cases;
}

std::vector<SimulationConfig> load_sweep_configs(const SweepSpec& spec, const std::vector<SweepCase>& cases) {
  std::vector<SimulationConfig> out;
  out.reserve(cases.size());
  const std::vector<std::string> keys = spec.keys();
  for (const SweepCase& c : cases) {
    try {
      out.push_back(load_config(spec.base, c.overrides));
    } catch (const ConfigError& e) {
      // point at the spec's value when the offending key is set or swept here
      const std::string& k = e.key();
      for (std::size_t j = 0; j < keys.size() && !k.empty(); ++j)
        if (keys[j] == k) {
          for (const auto& a : spec.axes)
            for (std::size_t q = 0; q < a.keys.size(); ++q)
              if (a.keys[q] == k && a.sample)
                throw ConfigError(spec.path + ":" + std::to_string(a.dists[q].line) + ":" +
                                      std::to_string(a.dists[q].column) + ": grid.sample." + k + ": " + c.name +
                                      " (drawn " + k + "=" + c.values[j] + "): " + e.what(),
                                  k, a.dists[q].line, a.dists[q].column);
              else if (a.keys[q] == k)
                for (const auto& v : a.values[q])
                  if (v.text == c.values[j])
                    throw ConfigError(spec.path + ":" + std::to_string(v.line) + ":" + std::to_string(v.column) + ": " +
                                          k + ": " + c.name + ": " + e.what(),
                                      k, v.line, v.column);
        }
      for (std::size_t j = 0; j < spec.set.size() && !k.empty(); ++j)
        if (spec.set[j].rfind(k + "=", 0) == 0)
          throw ConfigError(spec.path + ":" + std::to_string(spec.set_lines[j]) + ": set." + k + ": " + e.what(), k,
                            spec.set_lines[j]);
      throw ConfigError(spec.path + ": " + c.name + " (base " + spec.base + "): " + e.what(), k, e.line(), e.column());
    }
  }
  return out;
}

std::vector<std::string> sweep_summary_header(const SweepSpec& spec) {
  std::vector<std::string> h{"case", "name"};
  for (const auto& k : spec.keys()) h.push_back(k);
  for (const auto& n : Metrics::names()) h.push_back(n);
  h.push_back("status");
  return h;
}

std::string sweep_bound_violation(const SweepSpec& spec, const std::vector<double>& values) {
  const std::vector<std::string> names = Metrics::names();
  std::string out;
  for (const SweepBound& b : spec.bounds) {
    const std::size_t k = std::size_t(std::find(names.begin(), names.end(), b.metric) - names.begin());
    if (k >= values.size()) throw std::invalid_argument("sweep_bound_violation: no value of metric " + b.metric);
    const double v = values[k];
    if (std::isfinite(v) && v <= b.max) continue;
    out += (out.empty() ? "" : "; ") + b.metric + " " + csv_number(v) + (std::isfinite(v) ? " > bound " : ", not finite (bound ") +
           csv_number(b.max) + (std::isfinite(v) ? "" : ")");
  }
  return out;
}

std::string sweep_summary_name(int k, int n) {
  if (n <= 1) return "summary.csv";
  return "summary_shard_" + std::to_string(k) + "_of_" + std::to_string(n) + ".csv";
}

SweepReport run_sweep(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                      const std::vector<SimulationConfig>& configs, const SweepOptions& opts,
                      const std::function<void(const SweepProgress&)>& progress) {
  if (configs.size() != cases.size()) throw std::invalid_argument("run_sweep: one config per case expected");
  if (opts.shard_n < 1 || opts.shard_k < 1 || opts.shard_k > opts.shard_n)
    throw std::invalid_argument("--shard K/N needs 1 <= K <= N");
  const fs::path dir(opts.outdir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw SweepError("cannot create the output directory '" + opts.outdir + "'");
  const std::vector<std::string> header = sweep_summary_header(spec);
  const std::string header_line = join_csv(header);

  // the shard's summary is (re)written only when all its cases have run: an interrupted shard
  // leaves none, so that merge notices it (the per-case files stay for --resume)
  fs::remove(dir / sweep_summary_name(opts.shard_k, opts.shard_n), ec);

  SweepReport rep;
  std::vector<std::size_t> mine, todo;
  for (std::size_t i = 0; i < cases.size(); ++i)
    if (int(i % std::size_t(opts.shard_n)) == opts.shard_k - 1) mine.push_back(i);
  rep.cases = int(mine.size());
  for (std::size_t i : mine) {
    const SweepCase& c = cases[i];
    const fs::path csv = dir / (c.name + ".csv"), sum = dir / (c.name + ".summary.csv");
    bool done = false;
    if (opts.resume && fs::exists(csv) && fs::exists(sum)) {
      const auto l = split_lines(read_text(sum));
      done = l.size() == 2 && l[0] == header_line && l[1].rfind(row_prefix(c), 0) == 0;
      if (done) {  // a case run under other bounds is run again (its status would be stale)
        const std::vector<std::string> cells = split_csv(l[1]);
        const std::size_t first = 2 + c.values.size(), nm = Metrics::names().size();
        std::vector<double> v;
        for (std::size_t k = first; k < first + nm && k < cells.size(); ++k) v.push_back(std::strtod(cells[k].c_str(), nullptr));
        done = cells.size() == header.size() && v.size() == nm &&
               cells.back() == (sweep_bound_violation(spec, v).empty() ? "ok" : "failed");
      }
    }
    if (done) {
      ++rep.skipped;
    } else {
      todo.push_back(i);
      // stale files of an interrupted or earlier run of this case
      for (const fs::path& p : {csv, sum, dir / (c.name + ".error.txt"), fs::path(csv.string() + ".tmp"),
                                fs::path(sum.string() + ".tmp")})
        fs::remove(p, ec);
    }
  }

  std::mutex mu;
  std::atomic<std::size_t> next{0};
  SweepProgress prog;
  prog.total = int(todo.size());
  const auto t0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (;;) {
      const std::size_t n = next.fetch_add(1);
      if (n >= todo.size()) return;
      const SweepCase& c = cases[todo[n]];
      const auto c0 = std::chrono::steady_clock::now();
      const fs::path csv = dir / (c.name + ".csv");
      std::vector<std::string> row{std::to_string(c.index), c.name};
      row.insert(row.end(), c.values.begin(), c.values.end());
      // status: error (the run threw), failed (a metric beyond its bound), ok
      std::string status = "ok", msg;
      Metrics m;
      try {
        m = run_to_csv(configs[todo[n]], {csv.string(), "", ""}).metrics;
      } catch (const std::exception& e) {
        status = "error";
        msg = e.what();
      }
      std::vector<double> vals = m.values();
      if (status == "error") {
        std::fill(vals.begin(), vals.end(), std::numeric_limits<double>::quiet_NaN());
      } else {
        const std::string v = sweep_bound_violation(spec, vals);
        if (!v.empty()) status = "failed", msg = "beyond bounds: " + v;
      }
      for (double v : vals) row.push_back(csv_number(v));
      row.push_back(status);
      try {
        if (status != "ok") write_text_atomically((dir / (c.name + ".error.txt")).string(), msg + "\n");
        write_text_atomically((dir / (c.name + ".summary.csv")).string(), header_line + "\n" + join_csv(row) + "\n");
      } catch (const std::exception& e) {
        if (status != "error") msg = e.what();
        status = "error";
      }
      const bool ok = status == "ok";
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      std::lock_guard<std::mutex> lock(mu);
      ++prog.done;
      if (!ok) ++prog.failed;
      prog.last = &c;
      prog.ok = ok;
      prog.status = status;
      prog.message = msg;
      prog.seconds = secs;
      prog.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (progress) progress(prog);
    }
  };
  const int jobs = std::max(1, std::min<int>(opts.jobs, int(todo.size())));
  if (jobs <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  rep.run = prog.done;

  // assemble the summary and the cases log from the per-case files, in index order
  std::string summary = header_line + "\n", log;
  for (std::size_t i : mine) {
    const SweepCase& c = cases[i];
    const fs::path sum = dir / (c.name + ".summary.csv");
    const auto l = fs::exists(sum) ? split_lines(read_text(sum)) : std::vector<std::string>{};
    if (l.size() != 2 || l[0] != header_line) throw SweepError("missing or inconsistent '" + sum.string() + "'");
    summary += l[1] + "\n";
    const std::string status = l[1].substr(l[1].rfind(',') + 1);
    const bool ok = status == "ok";
    if (status == "failed") ++rep.failed;
    else if (!ok) ++rep.errors;
    std::string msg;
    if (!ok && fs::exists(dir / (c.name + ".error.txt"))) {
      msg = read_text(dir / (c.name + ".error.txt"));
      while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
    }
    log += c.name + " " + status + (ok ? "" : ": " + msg) + "\n";
  }
  rep.summary_path = (dir / sweep_summary_name(opts.shard_k, opts.shard_n)).string();
  rep.log_path = (dir / (opts.shard_n <= 1 ? std::string("cases.log")
                                           : "cases_shard_" + std::to_string(opts.shard_k) + "_of_" +
                                                 std::to_string(opts.shard_n) + ".log"))
                     .string();
  write_text_atomically(rep.log_path, log);
  write_text_atomically(rep.summary_path, summary);
  return rep;
}

namespace {

/// K and N of a file named summary_shard_K_of_N.csv; false for other names
bool parse_shard_name(const std::string& name, int* k, int* n) {
  char tail[8] = {0};
  return std::sscanf(name.c_str(), "summary_shard_%d_of_%d.cs%7s", k, n, tail) == 3 && std::string(tail) == "v" &&
         name == sweep_summary_name(*k, *n) && *n > 1 && *k >= 1 && *k <= *n;
}

/// a directory's shard summaries: one N, every K = 1..N present (the missing ones are named)
void check_shard_set(const std::string& dir, const std::vector<fs::path>& shards) {
  std::map<int, std::set<int>> by_n;
  for (const fs::path& f : shards) {
    int k = 0, n = 0;
    if (!parse_shard_name(f.filename().string(), &k, &n))
      throw SweepError("'" + f.string() + "': not a shard summary name (expected summary_shard_K_of_N.csv, 1 <= K <= N)");
    by_n[n].insert(k);
  }
  if (by_n.size() > 1) {
    std::string counts;
    for (const auto& [n, ks] : by_n) counts += (counts.empty() ? "" : ", ") + std::to_string(n);
    throw SweepError("'" + dir + "': shard summaries of different shard counts N (" + counts +
                     "): stale files of an earlier sweep? Use one output directory per sharding");
  }
  for (const auto& [n, ks] : by_n) {
    std::string missing;
    for (int k = 1; k <= n; ++k)
      if (!ks.count(k)) missing += (missing.empty() ? "" : ", ") + sweep_summary_name(k, n);
    if (!missing.empty())
      throw SweepError("'" + dir + "': missing shard summary " + missing + " (" + std::to_string(ks.size()) + " of " +
                       std::to_string(n) + " shards present; run the missing shards, with --resume to keep their finished cases)");
  }
}

}  // namespace

std::string merge_sweep_summaries(const std::vector<std::string>& inputs) {
  std::vector<fs::path> files;
  for (const std::string& in : inputs) {
    const fs::path p(in);
    if (fs::is_directory(p)) {
      std::vector<fs::path> shards;
      for (const auto& e : fs::directory_iterator(p)) {
        const std::string n = e.path().filename().string();
        if (n.rfind("summary_shard_", 0) == 0 && n.size() > 4 && n.compare(n.size() - 4, 4, ".csv") == 0)
          shards.push_back(e.path());
      }
      std::sort(shards.begin(), shards.end());
      check_shard_set(in, shards);
      if (shards.empty()) {
        if (!fs::exists(p / "summary.csv")) throw SweepError("'" + in + "': no summary_shard_*_of_*.csv or summary.csv");
        shards.push_back(p / "summary.csv");
      }
      files.insert(files.end(), shards.begin(), shards.end());
    } else if (fs::exists(p)) {
      files.push_back(p);
    } else {
      throw SweepError("'" + in + "': no such file or directory");
    }
  }
  if (files.empty()) throw SweepError("nothing to merge");
  std::string header;
  std::map<long, std::pair<std::string, std::string>> rows;  // index -> (row, file)
  for (const fs::path& f : files) {
    const auto l = split_lines(read_text(f));
    if (l.empty()) throw SweepError("'" + f.string() + "': empty file (no header)");
    if (header.empty()) header = l[0];
    else if (l[0] != header)
      throw SweepError("'" + f.string() + "': header differs from '" + files.front().string() + "' (different sweep specs?)");
    if (header.rfind("case,name,", 0) != 0) throw SweepError("'" + f.string() + "': not a sweep summary (header must start with case,name)");
    for (std::size_t i = 1; i < l.size(); ++i) {
      const std::string first = l[i].substr(0, l[i].find(','));
      long idx = -1;
      try {
        std::size_t used = 0;
        idx = std::stol(first, &used);
        if (used != first.size() || idx < 0) idx = -1;
      } catch (const std::exception&) {
        idx = -1;
      }
      if (idx < 0) throw SweepError("'" + f.string() + "' line " + std::to_string(i + 1) + ": bad case index '" + first + "'");
      int sk = 0, sn = 0;
      if (parse_shard_name(f.filename().string(), &sk, &sn) && idx % sn != sk - 1)
        throw SweepError("'" + f.string() + "' line " + std::to_string(i + 1) + ": case " + std::to_string(idx) +
                         " does not belong to shard " + std::to_string(sk) + " of " + std::to_string(sn));
      const auto [it, fresh] = rows.emplace(idx, std::make_pair(l[i], f.string()));
      if (!fresh)
        throw SweepError("case " + std::to_string(idx) + " appears in both '" + it->second.second + "' and '" + f.string() + "'");
    }
  }
  std::string out = header + "\n";
  for (const auto& [idx, r] : rows) out += r.first + "\n";
  return out;
}

double quantile_type7(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = double(sorted.size() - 1) * p;
  const std::size_t lo = std::size_t(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - double(lo)) * (sorted[lo + 1] - sorted[lo]);
}

std::string sweep_statistics(const std::string& summary_csv, const std::string& source) {
  const auto lines = split_lines(summary_csv);
  if (lines.empty() || lines[0].rfind("case,name,", 0) != 0)
    throw SweepError("'" + source + "': not a sweep summary (header must start with case,name)");
  const auto header = split_csv(lines[0]);
  if (header.back() != "status") throw SweepError("'" + source + "': not a sweep summary (last column must be status)");
  std::vector<std::size_t> cols;
  const auto names = Metrics::names();
  for (const auto& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) throw SweepError("'" + source + "': no metric column '" + n + "'");
    cols.push_back(std::size_t(it - header.begin()));
  }
  std::vector<std::vector<double>> vals(cols.size());
  std::vector<long> nonfinite(cols.size(), 0);
  long cases = 0, ok = 0, failed = 0, errors = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto cells = split_csv(lines[i]);
    if (cells.size() != header.size())
      throw SweepError("'" + source + "' line " + std::to_string(i + 1) + ": " + std::to_string(cells.size()) +
                       " cells, header has " + std::to_string(header.size()));
    ++cases;
    const std::string& status = cells.back();
    if (status == "failed" || status == "error") {
      ++(status == "failed" ? failed : errors);
      continue;
    }
    if (status != "ok")
      throw SweepError("'" + source + "' line " + std::to_string(i + 1) + ": status '" + status +
                       "' (expected ok, failed or error)");
    ++ok;
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const std::string& t = cells[cols[c]];
      char* end = nullptr;
      const double x = std::strtod(t.c_str(), &end);
      if (t.empty() || end != t.c_str() + t.size())
        throw SweepError("'" + source + "' line " + std::to_string(i + 1) + ": " + names[c] + ": not a number '" + t + "'");
      if (std::isfinite(x)) vals[c].push_back(x);
      else ++nonfinite[c];
    }
  }
  std::string out = "metric,cases,ok,failed,error,nonfinite,n,mean,sd,min,q05,q50,q95,max\n";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t c = 0; c < cols.size(); ++c) {
    std::vector<double>& v = vals[c];
    std::sort(v.begin(), v.end());
    const double n = double(v.size());
    double mean = nan, sd = nan;
    if (!v.empty()) {
      mean = 0;
      for (double x : v) mean += x;
      mean /= n;
    }
    if (v.size() >= 2) {
      double ss = 0;  // two-pass: sum of squared deviations from the mean
      for (double x : v) ss += (x - mean) * (x - mean);
      sd = std::sqrt(ss / (n - 1));
    }
    const std::vector<std::string> row{names[c], std::to_string(cases), std::to_string(ok), std::to_string(failed),
                                       std::to_string(errors), std::to_string(nonfinite[c]),
                                       std::to_string(v.size()), csv_number(mean), csv_number(sd),
                                       csv_number(v.empty() ? nan : v.front()), csv_number(quantile_type7(v, 0.05)),
                                       csv_number(quantile_type7(v, 0.5)), csv_number(quantile_type7(v, 0.95)),
                                       csv_number(v.empty() ? nan : v.back())};
    out += join_csv(row) + "\n";
  }
  return out;
}

}  // namespace flexarm
