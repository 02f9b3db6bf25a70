#pragma once
/// @file run_output.hpp
/// The output files of one closed-loop run (what `flexarm-sim run` writes and what every case of
/// `flexarm-sim sweep` writes): the sample CSV (one row per SampleRecord, columns in
/// run_csv_header(), docs/config.md), optionally the deflection profiles and the metrics row.
/// All files go through CsvWriter, so they appear only when the run completed.
#include <cstddef>
#include <string>
#include <vector>

#include "flexarm/io/csv_writer.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/metrics.hpp"

namespace flexarm {

/// Columns of the run CSV: t,theta,theta_d,theta_r,w_tip,... (the SampleRecord fields).
const std::vector<std::string>& run_csv_header();

/// One SampleRecord as a run CSV row.
void write_run_row(CsvWriter& out, const SampleRecord& s);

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

/// Runs the closed loop of cfg and writes the files. The writers are opened before the run (a bad
/// path fails at once) and committed after it, in the order csv, profile, summary; on an exception
/// none of the files is created. Reentrant: runs in different threads are independent.
RunOutcome run_to_csv(const SimulationConfig& cfg, const RunOutputPaths& paths);

}  // namespace flexarm
