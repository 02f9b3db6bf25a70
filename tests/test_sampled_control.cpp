// The paper's arm at a real sample rate (docs/sampled-control.md): the implicit MPOC of
// configs/sampled/ (T = 1 ms, PDE observer, gravity, additive sensor noise, 17-bit encoder) stays
// bounded on the smooth start and on the paper's nominal scenario. The bounds are the measured
// values of docs/sampled-control.md with a margin (regression bounds, not targets); the short
// horizons run in the default suite, the full 20 s as Long* tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/closed_loop.hpp"

using namespace flexarm;

namespace {
struct Peaks {
  double t_last = 0;
  double th_mean = 0, wl_mean = 0;  // on [3, 5] s (NaN if not reached)
  double th_late = 0, wl_late = 0, wbeam_late = 0, tau_late = 0, F_all = 0;  // after 0.5 s (F: whole run)
  double wl_tail = 0;  // max|w(l)| over the last 5 s (a slow growth shows here first)
  bool finite = true;
};

Peaks run(const std::string& config, double t_end) {
#ifndef FLEXARM_SOURCE_DIR
  (void)config;
  (void)t_end;
  return {};
#else
  SimulationConfig cfg = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/" + config,
                                     {"simulation.t_end=" + std::to_string(t_end)});
  Peaks p;
  double sth = 0, swl = 0;
  long n = 0;
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
    p.t_last = r.t;
    p.finite = p.finite && std::isfinite(r.tau) && std::isfinite(r.F_b) && std::isfinite(r.w_beam_max);
    p.F_all = std::max(p.F_all, std::abs(r.F_b));
    if (r.t >= t_end - 5 - 1e-9) p.wl_tail = std::max(p.wl_tail, std::abs(r.w_tip));
    if (r.t >= 0.5) {
      p.th_late = std::max(p.th_late, std::abs(r.theta - r.theta_r));
      p.wl_late = std::max(p.wl_late, std::abs(r.w_tip));
      p.wbeam_late = std::max(p.wbeam_late, r.w_beam_max);
      p.tau_late = std::max(p.tau_late, std::abs(r.tau));
    }
    if (r.t >= 3 - 1e-9 && r.t <= 5 + 1e-9) {
      sth += std::abs(r.theta - r.theta_r);
      swl += std::abs(r.w_tip);
      ++n;
    }
  }));
  p.th_mean = n ? sth / n : std::nan("");
  p.wl_mean = n ? swl / n : std::nan("");
  std::printf("%s, %g s: after 0.5 s max|th-th_r| %.3g, max|w(l)| %.3g, max_xi|w| %.3g, max|tau| %.3g; max|F_b| %.3g; "
              "[3,5] mean|th-th_r| %.3g, mean|w(l)| %.3g\n",
              config.c_str(), t_end, p.th_late, p.wl_late, p.wbeam_late, p.tau_late, p.F_all, p.th_mean, p.wl_mean);
  return p;
#endif
}
}  // namespace

// Measured (docs/sampled-control.md) and bounded with a margin of about 2x; the short horizon
// covers the start transient (the nominal scenario's faulty estimate, the smooth start's sag).
struct Bounds {
  double th_late, wl_late, wbeam_late, tau_late, F_all, th_mean, wl_mean;
};
void check(const Peaks& p, const Bounds& b, double t_end) {
  ASSERT_TRUE(p.finite);
  EXPECT_NEAR(p.t_last, t_end, 1e-6);
  EXPECT_LE(p.th_late, b.th_late);
  EXPECT_LE(p.wl_late, b.wl_late);
  EXPECT_LE(p.wbeam_late, b.wbeam_late);
  EXPECT_LE(p.tau_late, b.tau_late);
  EXPECT_LE(p.F_all, b.F_all);
  if (t_end >= 5) {
    EXPECT_LE(p.th_mean, b.th_mean);
    EXPECT_LE(p.wl_mean, b.wl_mean);
  }
}

// Measured (1 s, layer_gain_max 0.5, observer kp 100, kd 10, actuators 100 N m / 400 N): smooth
// start after 0.5 s max|th - th_r| 1.3e-4 rad, max|w(l)| = max_xi|w| 8.2e-5 m, max|tau| 10.4 N m,
// max|F_b| 43.3 N; nominal after 0.5 s 0.053 rad, 3.3e-3 m, 55 N m, max|F_b| 400 N (the F_b limit,
// in the first samples against the faulty estimate; 2.12e3 N without it).
TEST(SampledMpoc, SmoothStartAt1kHzStaysBoundedWithNoise) {
  check(run("smooth_1khz.yaml", 1.0), {3e-4, 2e-4, 2e-4, 25, 150, 0, 0}, 1.0);
}
TEST(SampledMpoc, NominalScenarioAt1kHzStaysBoundedWithNoise) {
  check(run("nominal_1khz.yaml", 1.0), {0.1, 0.01, 0.01, 100, 400 + 1e-9, 0, 0}, 1.0);
}
// The constant 2 N m hub disturbance (from t = 0 on the smooth start), exact sensors: its
// effect on theta - theta_r 1 s after the onset, against the same run without it, is below 1e-4 rad
// (measured on [1, 1.2] s: 6.0e-5 rad; 2.5e-4 rad with the observer's stiff default injection
// kp 2500, kd 100, docs/mpoc-implicit.md "Observer gains").
TEST(SampledMpoc, HubDisturbanceOf2NmIsRejectedWithin1s) {
#ifdef FLEXARM_SOURCE_DIR
  auto errors = [](const std::string& d1) {
    SimulationConfig cfg = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/smooth_1khz.yaml",
                                       {"simulation.t_end=1.2", "disturbance.d1=" + d1, "sensors.noise.enabled=false",
                                        "sensors.quantisation.theta=0"});
    std::vector<double> e;
    run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
      if (r.t >= 1.0 - 1e-9) e.push_back(r.theta - r.theta_r);
    }));
    return e;
  };
  const std::vector<double> with = errors("2"), without = errors("0");
  ASSERT_EQ(with.size(), without.size());
  ASSERT_GT(with.size(), 150u);
  double offset = 0;
  for (std::size_t i = 0; i < with.size(); ++i) offset = std::max(offset, std::abs(with[i] - without[i]));
  std::printf("2 N m hub disturbance: max|effect on theta - theta_r| on [1, 1.2] s %.3g rad\n", offset);
  EXPECT_LT(offset, 1e-4);
#endif
}

// 20 s, the horizon (issue 15): before controller.mpoc.layer_gain_max both runs diverged
// after 8-10 s (docs/mpoc-implicit.md, "The sampled layer gain"); before the soft observer
// injection (kp 100, kd 10, "Observer gains") the nominal one still diverged from about 9 s.
// Measured values: the comment of each test; the bounds are those with a margin of about 1.5-2x.
TEST(LongSampledMpoc, SmoothStartAt1kHzStaysBoundedFor20s) {
  // measured: after 0.5 s max|th - th_r| 2.4e-4 rad, max|w(l)| = max_xi|w| 1.9e-4 m, max|tau| 12.4 N m,
  // max|F_b| 45.8 N; on [3, 5] s mean|th - th_r| 6.7e-5 rad, mean|w(l)| 5.4e-5 m
  const Peaks p = run("smooth_1khz.yaml", 20.0);
  check(p, {5e-4, 4e-4, 4e-4, 20, 80, 1.2e-4, 1e-4}, 20.0);
  EXPECT_LE(p.wl_tail, 5e-4);  // measured 1.7e-4 m on [15, 20] s (at the default integrator tolerance)
}
TEST(LongSampledMpoc, SmoothStartAt2kHzStaysBoundedFor20s) {
  // layer_gain_max 0.2 (the same rate gain as 0.5 at 1 ms; with 0.5 this run diverged from ~2 s).
  // Measured: after 0.5 s 1.7e-4 rad, 1.2e-4 m, 1.2e-4 m, 12.1 N m; max|F_b| 45.3 N; on [3, 5] s
  // mean|th - th_r| 6.2e-5 rad, mean|w(l)| 4.7e-5 m
  check(run("smooth_2khz.yaml", 20.0), {3.5e-4, 2.5e-4, 2.5e-4, 20, 80, 1.2e-4, 1e-4}, 20.0);
}
TEST(LongSampledMpoc, NominalScenarioAt1kHzStaysBoundedFor20s) {
  // measured: after 0.5 s max|th - th_r| 0.053 rad, max|w(l)| = max_xi|w| 3.3e-3 m, max|tau| 55 N m,
  // max|F_b| 400 N (the actuator limit, first samples); on [3, 5] s mean|th - th_r| 7.3e-4 rad,
  // mean|w(l)| 7.4e-4 m; max|w(l)| on [15, 20] s 1.7e-4 m. Without the actuator limits the start's
  // 2.1 kN excited a 229-Hz line that grew ~1.25x per second to 2.1e-3 m on [15, 20] s
  // (docs/sampled-control.md).
  const Peaks p = run("nominal_1khz.yaml", 20.0);
  check(p, {0.1, 7e-3, 7e-3, 100, 400 + 1e-9, 1.5e-3, 1.5e-3}, 20.0);
  EXPECT_LE(p.wl_tail, 5e-4);
}
