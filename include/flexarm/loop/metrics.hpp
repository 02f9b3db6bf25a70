#pragma once
/// @file metrics.hpp
/// The paper's error measures (Section 5, Table 4, Figure 6), accumulated sample by sample:
///  - ATEM: average tracking error magnitude, mean |x| over the interval [t_from, t_to];
///  - MIM: maximum input magnitude, max |u| over the interval;
///  - whole beam: max over the interval of max_xi |w(xi, t)| (SampleRecord::w_beam_max) and its mean;
///  - t_c: first time with |e1(t_c)| <= 0.05 |e1(0)| (Figure 6), and max |tau| on (0, t_c).
/// The mean is the sample mean over the output samples inside the closed interval (uniform
/// spacing: equal to the trapezoidal time average up to the end points). Settings: metrics.*
/// (MetricsSettings, loop/simulation_config.hpp).
#include <cmath>
#include <algorithm>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexarm/loop/closed_loop.hpp"

namespace flexarm {

struct Metrics {
  double atem_e1 = 0, atem_theta = 0, atem_w_tip_hat = 0, atem_w_tip = 0;  ///< mean |.| on the interval
  double mim_tau = 0, mim_F_b = 0;                                        ///< max |.| on the interval
  double t_c = std::numeric_limits<double>::quiet_NaN();                 ///< NaN if never reached
  double mim_tau_tc = 0;                                                  ///< max |tau| on (0, t_c] (whole run if not reached)
  long samples = 0;                                                       ///< samples inside the interval
  /// whole beam (SampleRecord::w_beam_max): max over the interval and over xi of |w(xi, t)|, and
  /// its mean over the interval of the per-sample maximum
  double max_w_beam = 0, atem_w_beam = 0;
  /// column names and values, in the same order (summary CSV)
  static std::vector<std::string> names() {
    return {"atem_e1", "atem_theta", "atem_w_tip_hat", "atem_w_tip", "mim_tau", "mim_F_b", "t_c", "mim_tau_tc", "samples", "max_w_beam", "atem_w_beam"};
  }
  std::vector<double> values() const {
    return {atem_e1, atem_theta, atem_w_tip_hat, atem_w_tip, mim_tau, mim_F_b, t_c, mim_tau_tc, double(samples), max_w_beam, atem_w_beam};
  }
};

/// Accumulates the metrics from the loop's records (call add() for every output sample in time order).
class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(const MetricsSettings& s = {}) : s_(s) {}
  void add(const SampleRecord& r) {
    if (first_) {
      e10_ = std::abs(r.e1);
      first_ = false;
    }
    if (std::isnan(m_.t_c)) {
      m_.mim_tau_tc = std::max(m_.mim_tau_tc, std::abs(r.tau));
      if (std::isfinite(r.e1) && std::abs(r.e1) <= s_.tc_fraction * e10_) m_.t_c = r.t;
    }
    const double eps = 1e-9 * std::max(1.0, std::abs(r.t));
    if (r.t < s_.t_from - eps || r.t > s_.t_to + eps) return;
    ++m_.samples;
    sum_e1_ += std::abs(r.e1);
    sum_th_ += std::abs(r.theta - r.theta_r);
    sum_wh_ += std::abs(r.w_tip_hat);
    sum_w_ += std::abs(r.w_tip);
    m_.mim_tau = std::max(m_.mim_tau, std::abs(r.tau));
    m_.mim_F_b = std::max(m_.mim_F_b, std::abs(r.F_b));
    m_.max_w_beam = std::max(m_.max_w_beam, r.w_beam_max);
    sum_wb_ += r.w_beam_max;
  }
  /// The metrics so far (ATEMs are NaN when no sample fell into the interval).
  Metrics result() const {
    Metrics m = m_;
    const double n = double(m_.samples);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.atem_e1 = n > 0 ? sum_e1_ / n : nan;
    m.atem_theta = n > 0 ? sum_th_ / n : nan;
    m.atem_w_tip_hat = n > 0 ? sum_wh_ / n : nan;
    m.atem_w_tip = n > 0 ? sum_w_ / n : nan;
    m.atem_w_beam = n > 0 ? sum_wb_ / n : nan;
    if (n == 0) m.mim_tau = m.mim_F_b = m.max_w_beam = nan;
    return m;
  }

 private:
  MetricsSettings s_;
  Metrics m_;
  bool first_ = true;
  double e10_ = 0, sum_e1_ = 0, sum_th_ = 0, sum_wh_ = 0, sum_w_ = 0, sum_wb_ = 0;
};

/// Largest differences of a run from a reference run of the same scenario sampled at the same
/// times (a fast plant against IDA at a tight tolerance, docs/fast-plant.md): max over the common
/// samples of |theta - theta_ref|, |w(l) - w_ref(l)|, |tau - tau_ref|, and the reference's peaks
/// max |theta_ref|, max |w_ref(l)|, max |tau_ref| (to state the errors relative to them).
struct TrajectoryError {
  double theta = 0, w_tip = 0, tau = 0;
  double theta_peak = 0, w_tip_peak = 0, tau_peak = 0;
  long samples = 0;
};

/// Compares two record sequences sample by sample (sizes may differ: the common prefix is used;
/// the times must agree to 1e-9 s, else std::invalid_argument).
inline TrajectoryError trajectory_error(const std::vector<SampleRecord>& run, const std::vector<SampleRecord>& ref) {
  TrajectoryError e;
  const std::size_t n = std::min(run.size(), ref.size());
  for (std::size_t i = 0; i < n; ++i) {
    const SampleRecord &a = run[i], &b = ref[i];
    if (std::abs(a.t - b.t) > 1e-9) throw std::invalid_argument("trajectory_error: the runs are sampled at different times");
    e.theta = std::max(e.theta, std::abs(a.theta - b.theta));
    e.w_tip = std::max(e.w_tip, std::abs(a.w_tip - b.w_tip));
    e.tau = std::max(e.tau, std::abs(a.tau - b.tau));
    e.theta_peak = std::max(e.theta_peak, std::abs(b.theta));
    e.w_tip_peak = std::max(e.w_tip_peak, std::abs(b.w_tip));
    e.tau_peak = std::max(e.tau_peak, std::abs(b.tau));
    ++e.samples;
  }
  return e;
}

/// Every output record of run_closed_loop(cfg), in time order.
inline std::vector<SampleRecord> record_run(const SimulationConfig& cfg) {
  std::vector<SampleRecord> out;
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>(
                           [&](const SampleRecord& r, const Plant&) { out.push_back(r); }));
  return out;
}

}  // namespace flexarm
