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

#include "flexarm/io/csv_writer.hpp"
#include "flexarm/io/run_output.hpp"
#include "flexarm/loop/metrics.hpp"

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

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "an empty value";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
    default: return "an undefined value";
  }
}

const std::set<std::string>& known_keys() {
  static const std::set<std::string> k = [] {
    const auto v = config_keys();
    return std::set<std::string>(v.begin(), v.end());
  }();
  return k;
}

void check_key(const std::string& source, const YAML::Node& key, const std::string& where) {
  if (!key.IsScalar()) spec_fail(source, key.Mark(), where, "keys must be configuration key paths, got " + describe(key));
  const std::string k = key.Scalar();
  if (!known_keys().count(k))
    spec_fail(source, key.Mark(), where + "." + k,
              "unknown configuration key '" + k + "'" + config_key_suggestion(k) +
                  " (keys are full paths such as plant.EI; docs/config.md)");
}

SweepValue scalar_value(const std::string& source, const YAML::Node& v, const std::string& key) {
  if (!v.IsScalar()) spec_fail(source, v.Mark(), key, "expected a scalar value, got " + describe(v));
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

/// the row prefix case,name,values... that identifies a case in its summary file
std::string row_prefix(const SweepCase& c) {
  std::vector<std::string> cells{std::to_string(c.index), c.name};
  cells.insert(cells.end(), c.values.begin(), c.values.end());
  return join_csv(cells) + ",";
}

}  // namespace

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
  if (!root.IsMap()) spec_fail(source, root.Mark(), "", "a sweep spec is a map with base, set and grid, got " + describe(root));
  SweepSpec spec;
  spec.path = source;
  std::set<std::string> used;  // keys set or swept
  YAML::Node base, set, grid;
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string k = it->first.IsScalar() ? it->first.Scalar() : "";
    if (k == "base") base = it->second;
    else if (k == "set") set = it->second;
    else if (k == "grid") grid = it->second;
    else spec_fail(source, it->first.Mark(), "", "unknown sweep spec key '" + k + "' (expected base, set, grid)");
  }
  if (!base || !base.IsScalar() || base.Scalar().empty())
    spec_fail(source, base ? base.Mark() : root.Mark(), "base", "expected the path of the base config (relative to the spec file)");
  fs::path bp(base.Scalar());
  if (bp.is_relative() && !base_dir.empty()) bp = fs::path(base_dir) / bp;
  spec.base = bp.lexically_normal().string();
  if (set && !set.IsNull()) {
    if (!set.IsMap()) spec_fail(source, set.Mark(), "set", "expected a map key: value, got " + describe(set));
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
    if (!grid.IsMap()) spec_fail(source, grid.Mark(), "grid", "expected a map with cartesian and/or zip, got " + describe(grid));
    YAML::Node cart, zip;
    for (auto it = grid.begin(); it != grid.end(); ++it) {
      const std::string k = it->first.IsScalar() ? it->first.Scalar() : "";
      if (k == "cartesian") cart = it->second;
      else if (k == "zip") zip = it->second;
      else spec_fail(source, it->first.Mark(), "grid", "unknown grid block '" + k + "' (expected cartesian, zip)");
    }
    auto read_block = [&](const YAML::Node& block, const std::string& name, bool is_zip) {
      if (!block || block.IsNull()) return;
      if (!block.IsMap()) spec_fail(source, block.Mark(), "grid." + name, "expected a map key: [values], got " + describe(block));
      SweepAxis zaxis;
      zaxis.zip = true;
      YAML::Node first_key;
      for (auto it = block.begin(); it != block.end(); ++it) {
        check_key(source, it->first, "grid." + name);
        const std::string k = it->first.Scalar();
        const std::string where = "grid." + name + "." + k;
        if (!used.insert(k).second) spec_fail(source, it->first.Mark(), where, "key is set or swept more than once");
        const YAML::Node list = it->second;
        if (!list.IsSequence()) spec_fail(source, list.Mark(), where, "expected a list of values, got " + describe(list));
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
        const SweepValue& v = spec.axes[a].values[k][pos[a]];
        c.values.push_back(v.text);
        c.overrides.push_back(spec.axes[a].keys[k] + "=" + v.override);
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
              if (a.keys[q] == k)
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
      bool ok = true;
      std::string msg;
      Metrics m;
      try {
        m = run_to_csv(configs[todo[n]], {csv.string(), "", ""}).metrics;
      } catch (const std::exception& e) {
        ok = false;
        msg = e.what();
      }
      std::vector<double> vals = m.values();
      if (!ok) std::fill(vals.begin(), vals.end(), std::numeric_limits<double>::quiet_NaN());
      for (double v : vals) row.push_back(csv_number(v));
      row.push_back(ok ? "ok" : "failed");
      try {
        if (!ok) write_text_atomically((dir / (c.name + ".error.txt")).string(), msg + "\n");
        write_text_atomically((dir / (c.name + ".summary.csv")).string(), header_line + "\n" + join_csv(row) + "\n");
      } catch (const std::exception& e) {
        if (ok) msg = e.what();
        ok = false;
      }
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      std::lock_guard<std::mutex> lock(mu);
      ++prog.done;
      if (!ok) ++prog.failed;
      prog.last = &c;
      prog.ok = ok;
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
    const bool ok = l[1].size() >= 3 && l[1].compare(l[1].size() - 3, 3, ",ok") == 0;
    if (!ok) ++rep.failed;
    std::string msg;
    if (!ok && fs::exists(dir / (c.name + ".error.txt"))) {
      msg = read_text(dir / (c.name + ".error.txt"));
      while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
    }
    log += c.name + (ok ? " ok" : " failed: " + msg) + "\n";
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
      const auto [it, fresh] = rows.emplace(idx, std::make_pair(l[i], f.string()));
      if (!fresh)
        throw SweepError("case " + std::to_string(idx) + " appears in both '" + it->second.second + "' and '" + f.string() + "'");
    }
  }
  std::string out = header + "\n";
  for (const auto& [idx, r] : rows) out += r.first + "\n";
  return out;
}

}  // namespace flexarm
