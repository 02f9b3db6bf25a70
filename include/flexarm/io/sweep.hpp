#pragma once
/// @file sweep.hpp
/// Parameter sweeps (`flexarm-sim sweep`, docs/sweeps.md): a YAML spec names a base config, keys
/// set for every case and a grid of swept keys; every case is one closed-loop run whose outputs
/// go to OUTDIR/<name>.csv, and whose metrics row goes to OUTDIR/<name>.summary.csv; the rows
/// are assembled (sorted by case index) into OUTDIR/summary.csv.
///
///   base: nominal.yaml                # relative to the spec file
///   set: {simulation.t_end: 2.0}      # applied to every case
///   grid:
///     cartesian: {plant.EI: [4000, 4500]}
///     zip: {controller.mpoc.lambda_theta: [3, 4], controller.mpoc.c_f: [0.05, 0.05]}
///     sample:                         # Monte-Carlo block: count draws, one axis
///       count: 100
///       seed: 2026
///       plant.EI: {dist: uniform, min: 3600, max: 5400}
///   bounds: {max_w_beam: 2.0e-4}      # optional: a finished case beyond a bound has status failed
///
/// Case order: the axes are the cartesian keys in file order, then the zip block as one axis,
/// then the sample block as one axis; the last axis varies fastest (as nested loops in that
/// order). Draw j of the sample block is a pure function of (seed, key, j): see sample_uniform01.
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/csv_writer.hpp"
#include "flexarm/loop/simulation_config.hpp"

namespace flexarm {

/// Run-time errors of a sweep or a merge (I/O, inconsistent summaries). Spec errors are ConfigError.
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One value of a swept key as written in the spec.
struct SweepValue {
  std::string text;      ///< the scalar as written (summary column)
  std::string override;  ///< the value as an override (quoted strings stay strings)
  int line = 0, column = 0;
};

/// A distribution of the sample block (docs/sweeps.md, "Monte-Carlo sampling").
struct SampleDistribution {
  enum class Kind { Uniform, Normal, Lognormal, Choice };
  Kind kind = Kind::Uniform;
  double a = 0, b = 1;               ///< uniform: min, max; normal: mean, sd; lognormal: mu, sigma of ln X
  std::vector<SweepValue> values;    ///< choice: the values as written
  std::vector<double> weights;       ///< choice: relative weights (all 1 when not given)
  int line = 0, column = 0;          ///< of the key in the spec (messages)
};

struct SweepAxis {
  bool zip = false;
  bool sample = false;                            ///< the sample block (values drawn, not listed)
  std::vector<std::string> keys;                 ///< one key (cartesian) or the zipped keys
  std::vector<std::vector<SweepValue>> values;   ///< values[k][i]: key k, position i (not for sample)
  std::vector<SampleDistribution> dists;         ///< sample: one per key
  std::uint64_t seed = 0;                        ///< sample: the block's seed
  std::size_t count = 0;                         ///< sample: number of draws
  std::size_t size() const { return sample ? count : values.empty() ? 0 : values.front().size(); }
};

/// The counter-based generator of the sample block: a uniform number in (0, 1) that depends only
/// on (seed, key, draw index j, stream) -- never on other draws, the case order, sharding or
/// resuming. Bits: h = sm(sm(sm(sm(seed) ^ fnv1a64(key)) ^ j) ^ stream), with sm the SplitMix64
/// step (x += 0x9E3779B97F4A7C15, then its finaliser); u = ((h >> 11) + 0.5) / 2^53. Integer
/// arithmetic only, so the same on every platform. RT-safe (no allocation).
double sample_uniform01(std::uint64_t seed, const std::string& key, std::uint64_t j, std::uint64_t stream);
/// One SplitMix64 step (x + golden gamma, then the finaliser); exposed for tests.
std::uint64_t splitmix64(std::uint64_t x);
/// Draw j of distribution d for key: uniform a + (b - a) u0; normal a + b z, lognormal exp(a + b z)
/// with z = sqrt(-2 ln u0) cos(2 pi u1) (Box-Muller, first branch; u0, u1 = streams 0, 1); choice:
/// the first value whose cumulative weight exceeds u0 times the total weight. Returns the value
/// index for choice, and the number in *x otherwise.
std::size_t sample_draw(const SampleDistribution& d, std::uint64_t seed, const std::string& key, std::uint64_t j, double* x);

/// An upper bound on a metric of the summary (spec key bounds, docs/sweeps.md): a case whose
/// value exceeds max, or is not finite, has status failed.
struct SweepBound {
  std::string metric;  ///< one of Metrics::names()
  double max = 0;      ///< > 0
  int line = 0;
};

struct SweepSpec {
  std::string path;                     ///< spec file (messages)
  std::string base;                     ///< base config, resolved against the spec's directory
  std::vector<std::string> set;         ///< key=value overrides of every case
  std::vector<int> set_lines;           ///< line of each set entry
  std::vector<SweepAxis> axes;          ///< cartesian keys (file order), then the zip block
  std::vector<SweepBound> bounds;       ///< bounds: metric: max, in file order (none: every finished case is ok)
  /// the swept keys in summary column order (the axes' keys in axis order)
  std::vector<std::string> keys() const;
};

struct SweepCase {
  int index = 0;
  std::string name;                     ///< case_0007
  std::vector<std::string> values;      ///< swept values as written, in keys() order
  std::vector<std::string> overrides;   ///< set + swept key=value, what load_config gets
};

/// Parses a spec file. Throws ConfigError "spec.yaml:LINE:COL: key: problem" on a bad spec
/// (unknown key, zip lists of different lengths, empty list, non-scalar value, missing base;
/// bounds.X: an unknown metric name, a bound that is not a number > 0, a duplicate).
SweepSpec load_sweep_spec(const std::string& path);
/// As load_sweep_spec from text; base is resolved against base_dir.
SweepSpec parse_sweep_spec(const std::string& yaml, const std::string& source, const std::string& base_dir);

/// The cases of the spec in index order (product of the axis sizes; one case without a grid).
std::vector<SweepCase> expand_sweep(const SweepSpec& spec);
/// "case_" + index zero-padded to max(4, digits of count - 1).
std::string sweep_case_name(int index, int count);
/// Loads the config of every case (validation before anything runs). A ConfigError on a swept
/// or set key is rethrown pointing at the spec's line; otherwise it names the case.
std::vector<SimulationConfig> load_sweep_configs(const SweepSpec& spec, const std::vector<SweepCase>& cases);

/// The bounds of spec that the metric values (Metrics::values() order) violate, as
/// "max_w_beam 0.0031 > bound 0.001; t_c nan, not finite (bound 1)"; empty when none (or no bounds).
std::string sweep_bound_violation(const SweepSpec& spec, const std::vector<double>& values);

/// summary.csv header: case,name,<swept keys>,<Metrics::names()>,status
/// status: ok; failed (the run finished, a metric beyond its bound); error (the run threw: an
/// integration failure, I/O; NaN metrics, no case CSV)
std::vector<std::string> sweep_summary_header(const SweepSpec& spec);

struct SweepOptions {
  std::string outdir;
  int jobs = 1;
  int shard_k = 1, shard_n = 1;  ///< run cases with index % shard_n == shard_k - 1
  bool resume = false;           ///< skip cases whose CSV and per-case summary exist (and match the spec)
};

struct SweepProgress {
  int done = 0, total = 0, failed = 0;  ///< cases finished in this invocation / to run / failed so far
  const SweepCase* last = nullptr;      ///< the case just finished
  bool ok = true;                       ///< status == "ok"
  std::string status = "ok";            ///< the case's status: ok, failed or error
  std::string message;                  ///< the violated bounds or the error message when !ok
  double seconds = 0;                   ///< wall time of that case
  double elapsed = 0;                   ///< since the start of the sweep
};

struct SweepReport {
  int cases = 0;    ///< cases of this shard
  int skipped = 0;  ///< already done (--resume)
  int run = 0;
  int failed = 0;  ///< cases of status failed (beyond a bound)
  int errors = 0;  ///< cases of status error (the run threw)
  std::string summary_path, log_path;
};

/// Name of the summary written by a shard: summary.csv (1/1) or summary_shard_K_of_N.csv.
std::string sweep_summary_name(int shard_k, int shard_n);

/// Runs the cases of the shard with opts.jobs threads, writes per-case files and the summary.
/// The configs must come from load_sweep_configs(spec, cases). progress is called (serialised)
/// after every case. Results do not depend on opts.jobs.
SweepReport run_sweep(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                      const std::vector<SimulationConfig>& configs, const SweepOptions& opts,
                      const std::function<void(const SweepProgress&)>& progress = {});

/// Merges summary CSVs (files, or directories: their summary_shard_*_of_*.csv, else summary.csv):
/// identical headers, no duplicate case index; returns the CSV text sorted by case index.
/// A directory's shard summaries must all have the same N and all K = 1..N (a missing shard is
/// named), and shard K's rows must have index % N == K - 1. Throws SweepError naming the file.
std::string merge_sweep_summaries(const std::vector<std::string>& inputs);

/// Statistics of a summary CSV (`flexarm-sim stats`, `merge --stats`): one row per metric column
/// (Metrics::names()) over the finite values of the rows with status ok:
///   metric,cases,ok,failed,error,nonfinite,n,mean,sd,min,q05,q50,q95,max
/// cases = rows, ok / failed / error = rows of that status (another status is an error),
/// nonfinite = ok rows whose value is NaN/inf,
/// n = the values used; sd is the sample standard deviation (divisor n - 1; NaN for n < 2);
/// quantiles are Hyndman-Fan type 7 (numpy's default "linear", R's default): with the sorted
/// values x_0..x_{n-1} and h = (n - 1) p, q_p = x_floor(h) + (h - floor(h)) (x_floor(h)+1 - x_floor(h)).
/// Throws SweepError on a text that is not a sweep summary.
std::string sweep_statistics(const std::string& summary_csv, const std::string& source = "summary");
/// Type-7 quantile of sorted values (see sweep_statistics); NaN when empty.
double quantile_type7(const std::vector<double>& sorted, double p);

}  // namespace flexarm
