#include "flexarm/io/run_output.hpp"

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>

namespace flexarm {

const std::vector<std::string>& run_csv_header() {
  static const std::vector<std::string> h = {
      "t",     "theta",   "theta_d",     "theta_r",  "w_tip",    "w_tip_d", "tau",      "F_b",
      "energy", "w3_tip", "w2_root",     "input_power", "w_tip_hat", "w_tip_hat_d", "u_ob", "V_ob",
      "z_l2",  "e1",      "e2",          "V",        "V_t",      "V_f",     "delta1",   "delta2",
      "xi0",   "s_hat_M", "s_hat_s1",    "s_hat_s2", "s_hat_m",  "controller_fault", "saturated", "observer_status",
      "w_beam_max", "xi_beam_max"};
  return h;
}

std::array<double, kRunColumns> run_row(const SampleRecord& s) noexcept {
  return {s.t, s.theta, s.theta_d, s.theta_r, s.w_tip, s.w_tip_d, s.tau, s.F_b, s.energy, s.w3_tip, s.w2_root,
          s.input_power, s.w_tip_hat, s.w_tip_hat_d, s.u_ob, s.V_ob, s.z_l2, s.e1, s.e2, s.V, s.V_t, s.V_f,
          s.delta1, s.delta2, s.xi0, s.s_hat_M, s.s_hat_s1, s.s_hat_s2, s.s_hat_m, double(s.controller_fault),
          double(s.saturated), double(s.observer_status), s.w_beam_max, s.xi_beam_max};
}

void write_run_row(CsvWriter& out, const SampleRecord& s) {
  const auto row = run_row(s);
  out.row(row.data(), row.size());
}

const std::vector<std::string>& profile_header() {
  static const std::vector<std::string> h = {"t", "xi", "w", "w_hat"};
  return h;
}

RunOutcome run_rows(const SimulationConfig& cfg, const RunRowSinks& sinks) {
  if (run_csv_header().size() != kRunColumns) throw std::logic_error("run_rows: run_csv_header() and run_row() disagree");
  MetricsAccumulator metrics(cfg.metrics);
  RunOutcome r;
  long calls = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::function<void(const SampleRecord&, const LoopView&)> on_sample = [&](const SampleRecord& s,
                                                                                const LoopView& view) {
    metrics.add(s);
    const auto row = run_row(s);
    sinks.sample(row.data(), row.size());
    ++r.rows;
    r.t_last = s.t;
    if (sinks.profile && calls % cfg.profile_every == 0) {
      const auto& xi = view.plant.beam().op().xi_all;
      const auto w = view.plant.w();
      // xi_all[0] = 0 is the clamped root (w = 0, not an unknown), xi_all[j] carries w[j-1]
      for (Eigen::Index j = 0; j < xi.size(); ++j) {
        const double w_hat = view.w_hat ? (j == 0 ? 0.0 : (*view.w_hat)(j - 1)) : std::nan("");
        const double p[4] = {s.t, xi(j), j == 0 ? 0.0 : w(j - 1), w_hat};
        sinks.profile(p, 4);
        ++r.profile_rows;
      }
    }
    ++calls;
  };
  run_closed_loop(cfg, on_sample);
  r.metrics = metrics.result();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

RunOutcome run_to_csv(const SimulationConfig& cfg, const RunOutputPaths& paths) {
  const auto wall0 = std::chrono::steady_clock::now();
  CsvWriter out(paths.csv, run_csv_header());
  std::unique_ptr<CsvWriter> profile, summary;
  if (!paths.summary.empty()) summary = std::make_unique<CsvWriter>(paths.summary, Metrics::names());
  if (!paths.profile.empty()) profile = std::make_unique<CsvWriter>(paths.profile, profile_header());
  RunRowSinks sinks;
  sinks.sample = [&](const double* row, std::size_t n) { out.row(row, n); };
  if (profile) sinks.profile = [&](const double* row, std::size_t n) { profile->row(row, n); };
  RunOutcome r = run_rows(cfg, sinks);
  if (summary) summary->row(r.metrics.values());
  out.commit();
  if (profile) profile->commit();
  if (summary) summary->commit();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

}  // namespace flexarm
