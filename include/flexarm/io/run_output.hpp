#pragma once
/// @file run_output.hpp
/// The output files of one closed-loop run (what `flexarm-sim run` writes and what every case of
/// `flexarm-sim sweep` writes): the sample CSV (one row per SampleRecord, columns in
/// run_csv_header(), docs/config.md), optionally the deflection profiles and the metrics row.
/// All files go through CsvWriter, so they appear only when the run completed.
#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "flexarm/io/csv_writer.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/metrics.hpp"

namespace flexarm {

/// Columns of the run CSV: t,theta,theta_d,theta_r,w_tip,... (the SampleRecord fields). Not RT.
const std::vector<std::string>& run_csv_header();

/// Number of run CSV columns (run_csv_header().size()).
constexpr std::size_t kRunColumns = 34;
/// One SampleRecord as the values of a run CSV row, in run_csv_header() order. RT-safe (noexcept, no allocation).
std::array<double, kRunColumns> run_row(const SampleRecord& s) noexcept;
/// One SampleRecord as a run CSV row. Not RT.
void write_run_row(CsvWriter& out, const SampleRecord& s);
/// Columns of the profile output: t, xi, w, w_hat. Not RT.
const std::vector<std::string>& profile_header();

struct RunOutputPaths {
  std::string csv;      ///< sample CSV (required)
  std::string profile;  ///< long-format profiles t,xi,w,w_hat every simulation.profile_every-th sample ("" = none)
  std::string summary;  ///< metrics row (Metrics::names()) ("" = none)
};

struct RunOutcome {
  Metrics metrics;
  std::size_t rows = 0, profile_rows = 0;
  double t_last = 0;     ///< time of the last sample [s]
  double wall_s = 0;     ///< wall time of the run [s]
};

/// Where the rows of one run go, as they are produced (run_rows): `sample` gets every run row
/// (kRunColumns values, run_csv_header() order), `profile` (if set) the profile rows (4 values,
/// profile_header() order) every simulation.profile_every-th sample.
struct RunRowSinks {
  std::function<void(const double* row, std::size_t n)> sample;
  std::function<void(const double* row, std::size_t n)> profile;  ///< empty: no profile
};

/// Runs the closed loop of cfg, passes every row to the sinks and accumulates the metrics (the
/// one run loop behind run_to_csv and the Python module's flexarm.run). Throws what
/// run_closed_loop or a sink throws. Reentrant. Not RT.
RunOutcome run_rows(const SimulationConfig& cfg, const RunRowSinks& sinks);

/// Runs the closed loop of cfg and writes the files. The writers are opened before the run (a bad
/// path fails at once) and committed after it, in the order csv, profile, summary; on an exception
/// none of the files is created. Reentrant: runs in different threads are independent.
RunOutcome run_to_csv(const SimulationConfig& cfg, const RunOutputPaths& paths);

}  // namespace flexarm
