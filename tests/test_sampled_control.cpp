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

#include "test_support.hpp"

using namespace flexarm;

namespace {
struct Peaks {
  double t_last = 0;
  double th_mean = 0, wl_mean = 0;  // on [3, 5] s (NaN if not reached)
  double th_late = 0, wl_late = 0, wbeam_late = 0, tau_late = 0, F_all = 0;  // after 0.5 s (F: whole run)
  double wl_tail = 0;  // max|w(l)| over the last 5 s (a slow growth shows here first)
  double wbeam_3_5 = 0;  // max over xi of abs(w) on [3, 5] s
  double line229_early = 0, line229_last = 0;  // amplitude of the 226-232 Hz line of w(l) on [3, 4) s and in the last second
  bool finite = true;
};

// amplitude of the largest line of w(l) between f0 and f1 [Hz] (1-Hz steps) over the samples
// (t, w) of one window: Hann-windowed DFT, 4 / n scaling (a sine of amplitude a gives a)
using test_support::kPi;
double line_amplitude(const std::vector<double>& t, const std::vector<double>& w, double f0, double f1) {
  const std::size_t n = w.size();
  if (n < 16) return std::nan("");
  double mean = 0;
  for (double x : w) mean += x / n;
  double best = 0;
  for (double f = f0; f <= f1 + 1e-9; f += 1.0) {
    double re = 0, im = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double h = 0.5 - 0.5 * std::cos(2 * kPi * k / (n - 1));
      re += h * (w[k] - mean) * std::cos(2 * kPi * f * t[k]);
      im -= h * (w[k] - mean) * std::sin(2 * kPi * f * t[k]);
    }
    best = std::max(best, 4 * std::hypot(re, im) / n);
  }
  return best;
}

Peaks run(const std::string& config, double t_end, std::vector<std::string> overrides = {}) {
#ifndef FLEXARM_SOURCE_DIR
  (void)config;
  (void)t_end;
  (void)overrides;
  return {};
#else
  overrides.push_back("simulation.t_end=" + std::to_string(t_end));
  SimulationConfig cfg = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/" + config, overrides);
  Peaks p;
  double sth = 0, swl = 0;
  long n = 0;
  std::vector<double> te, we, tl, wl;  // w(l) on [3, 4) s and in the last second
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
    p.t_last = r.t;
    if (r.t >= 3 - 1e-9 && r.t < 4 - 1e-9) te.push_back(r.t), we.push_back(r.w_tip);
    if (r.t >= t_end - 1 - 1e-9 && r.t < t_end - 1e-9) tl.push_back(r.t), wl.push_back(r.w_tip);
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
      p.wbeam_3_5 = std::max(p.wbeam_3_5, r.w_beam_max);
      sth += std::abs(r.theta - r.theta_r);
      swl += std::abs(r.w_tip);
      ++n;
    }
  }));
  p.line229_early = line_amplitude(te, we, 226, 232);
  p.line229_last = line_amplitude(tl, wl, 226, 232);
  p.th_mean = n ? sth / n : std::nan("");
  p.wl_mean = n ? swl / n : std::nan("");
  std::printf("%s, %g s: after 0.5 s max|th-th_r| %.3g, max|w(l)| %.3g, max_xi|w| %.3g, max|tau| %.3g; max|F_b| %.3g; "
              "[3,5] mean|th-th_r| %.3g, mean|w(l)| %.3g; 229-Hz line %.3g m on [3, 4) s, %.3g m in the last second\n",
              config.c_str(), t_end, p.th_late, p.wl_late, p.wbeam_late, p.tau_late, p.F_all, p.th_mean, p.wl_mean,
              p.line229_early, p.line229_last);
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
// Design D of the implicit MPOC on the arm with 0.02 % damping (configs/sampled/damped/,
// docs/mpoc-implicit.md "A search over the implicit law's keys"). Measured (1 s): smooth after
// 0.5 s 1.4e-4 rad, 9.9e-5 m (= max_xi|w|), 10.4 N m, max|F_b| 42.9 N; nominal 0.167 rad (its
// lambda_theta 2.6 closes the start's hub error more slowly), 3.1e-3 m, 52.5 N m, 400 N (the limit).
TEST(SampledMpoc, DesignDOnTheLightlyDampedArmStaysBoundedWithNoise) {
  check(run("damped/smooth_1khz.yaml", 1.0), {3e-4, 2e-4, 2e-4, 25, 100, 0, 0}, 1.0);
  check(run("damped/nominal_1khz.yaml", 1.0), {0.3, 7e-3, 7e-3, 100, 400 + 1e-9, 0, 0}, 1.0);
}
// The constant 2 N m hub disturbance (from t = 0 on the smooth start), exact sensors: its
// effect on theta - theta_r 1 s after the onset, against the same run without it, is below 1e-4 rad
// (measured on [1, 1.2] s: 6.0e-5 rad; 2.5e-4 rad with the observer's stiff default injection
// kp 2500, kd 100, docs/mpoc-implicit.md "Observer gains"); design D on the lightly damped arm
// (configs/sampled/damped/): 2.0e-5 rad.
#ifdef FLEXARM_SOURCE_DIR
// theta - theta_r on [1, 1.2] s of configs/sampled/<config> with the hub disturbance d1 [N m]
// from t = 0, exact sensors
static std::vector<double> late_tracking_errors(const std::string& config, const std::string& d1) {
  SimulationConfig cfg = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/" + config,
                                     {"simulation.t_end=1.2", "disturbance.d1=" + d1, "sensors.noise.enabled=false",
                                      "sensors.quantisation.theta=0"});
  std::vector<double> e;
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
    if (r.t >= 1.0 - 1e-9) e.push_back(r.theta - r.theta_r);
  }));
  return e;
}
#endif

TEST(SampledMpoc, HubDisturbanceOf2NmIsRejectedWithin1s) {
#ifdef FLEXARM_SOURCE_DIR
  for (const std::string config : {"smooth_1khz.yaml", "damped/smooth_1khz.yaml"}) {
    const std::vector<double> with = late_tracking_errors(config, "2"), without = late_tracking_errors(config, "0");
    ASSERT_EQ(with.size(), without.size());
    ASSERT_GT(with.size(), 150u);
    double offset = 0;
    for (std::size_t i = 0; i < with.size(); ++i) offset = std::max(offset, std::abs(with[i] - without[i]));
    std::printf("2 N m hub disturbance, %s: max|effect on theta - theta_r| on [1, 1.2] s %.3g rad\n", config.c_str(), offset);
    EXPECT_LT(offset, 1e-4) << config;
  }
#endif
}

// 20 s, the horizon (issue 15): before controller.mpoc.layer_gain_max both runs diverged
// after 8-10 s (docs/mpoc-implicit.md, "The sampled layer gain"); before the soft observer
// injection (kp 100, kd 10, "Observer gains") the nominal one still diverged from about 9 s.
// Measured values: the comment of each test; the bounds are those with a margin of about 1.5-2x.
// On IDA at its default tolerance (integrator.type=ida), as measured then: its error test damps
// the undamped arm's high modes, and these runs stay flat for 20 s. On the exponential plant (the
// default since 23 Dec 2026, no numerical damping) the undamped arm's aliased modes grow as on the
// converged plant: max abs(w(l)) on [15, 20] s 8.7e-4 m (1 kHz smooth), 1.6e-3 m (2 kHz smooth),
// 4.6e-4 m (1 kHz nominal); the damped configs of design D stay flat (docs/sampled-control.md).
TEST(LongSampledMpoc, SmoothStartAt1kHzStaysBoundedFor20s) {
  // measured: after 0.5 s max|th - th_r| 2.4e-4 rad, max|w(l)| = max_xi|w| 1.9e-4 m, max|tau| 12.4 N m,
  // max|F_b| 45.8 N; on [3, 5] s mean|th - th_r| 6.7e-5 rad, mean|w(l)| 5.4e-5 m
  const Peaks p = run("smooth_1khz.yaml", 20.0, {"integrator.type=ida"});
  check(p, {5e-4, 4e-4, 4e-4, 20, 80, 1.2e-4, 1e-4}, 20.0);
  EXPECT_LE(p.wl_tail, 5e-4);  // measured 1.7e-4 m on [15, 20] s (at the default integrator tolerance)
}
TEST(LongSampledMpoc, SmoothStartAt2kHzStaysBoundedFor20s) {
  // layer_gain_max 0.2 (the same rate gain as 0.5 at 1 ms; with 0.5 this run diverged from ~2 s).
  // Measured: after 0.5 s 1.7e-4 rad, 1.2e-4 m, 1.2e-4 m, 12.1 N m; max|F_b| 45.3 N; on [3, 5] s
  // mean|th - th_r| 6.2e-5 rad, mean|w(l)| 4.7e-5 m
  check(run("smooth_2khz.yaml", 20.0, {"integrator.type=ida"}), {3.5e-4, 2.5e-4, 2.5e-4, 20, 80, 1.2e-4, 1e-4}, 20.0);
}
TEST(LongSampledMpoc, NominalScenarioAt1kHzStaysBoundedFor20s) {
  // measured: after 0.5 s max|th - th_r| 0.053 rad, max|w(l)| = max_xi|w| 3.3e-3 m, max|tau| 55 N m,
  // max|F_b| 400 N (the actuator limit, first samples); on [3, 5] s mean|th - th_r| 7.3e-4 rad,
  // mean|w(l)| 7.4e-4 m; max|w(l)| on [15, 20] s 1.7e-4 m. Without the actuator limits the start's
  // 2.1 kN excited a 229-Hz line that grew ~1.25x per second to 2.1e-3 m on [15, 20] s
  // (docs/sampled-control.md).
  const Peaks p = run("nominal_1khz.yaml", 20.0, {"integrator.type=ida"});
  check(p, {0.1, 7e-3, 7e-3, 100, 400 + 1e-9, 1.5e-3, 1.5e-3}, 20.0);
  EXPECT_LE(p.wl_tail, 5e-4);
}
// docs/mpoc-implicit.md, "the alias of the undamped free-hub mode 4": on the converged plant
// (rtol 1e-10, atol 1e-12; with the default atol the error test still damps it) the exactly undamped arm's 229-Hz line (free-hub mode 4, 771 Hz, seen through the
// 1-kHz sampler) grows about 1.3x per second, as analyze's loaded regime predicts (e-fold 4.1 s);
// 0.02 % structural damping (plant.kelvin_voigt 1e-6 s, 0.24 % at 771 Hz) holds it flat.
// Measured (nominal start, 20 s): undamped 3.8e-6 m on [3, 4) s -> 2.8e-4 m in the last second;
// damped 1.3e-6 -> 1.5e-6 m.
TEST(LongSampledMpoc, NominalAt1kHzOnTheConvergedPlantGrowsOnlyWithoutDamping) {
  const Peaks damped = run("nominal_1khz.yaml", 20.0, {"integrator.type=ida", "integrator.rtol=1e-10", "integrator.atol=1e-12", "plant.kelvin_voigt=1e-6"});
  ASSERT_TRUE(damped.finite);
  EXPECT_LT(damped.line229_last, 3 * damped.line229_early);
  EXPECT_LT(damped.line229_last, 1e-5);
  const Peaks undamped = run("nominal_1khz.yaml", 20.0, {"integrator.type=ida", "integrator.rtol=1e-10", "integrator.atol=1e-12"});
  ASSERT_TRUE(undamped.finite);
  EXPECT_GT(undamped.line229_last, 10 * undamped.line229_early);  // 1.3x per second over 16 s: ~70x
}
// Design D over 20 s on the lightly damped arm at the default tolerance: the targets on
// [3, 5] s (whole beam <= 1e-3 m on the nominal start, <= 2e-4 m on the smooth one, mean
// abs(w(l)) <= 5e-5 m on the smooth start) and a flat 229-Hz line. Measured: smooth after 0.5 s
// 3.0e-4 rad, 1.14e-4 m, 13.1 N m, max|F_b| 44.4 N, on [3, 5] s 5.9e-5 rad, 3.6e-5 m, whole beam
// 1.06e-4 m; nominal after 0.5 s 0.167 rad, 3.1e-3 m, 52.5 N m, 400 N, on [3, 5] s 7.1e-5 rad,
// 2.3e-5 m, whole beam 8.5e-5 m; the 229-Hz line 1.4e-6 m on [3, 4) s, 1.7e-6 m at 19-20 s (both).
TEST(LongSampledMpoc, DesignDOnTheLightlyDampedArmMeetsTheTargetsFor20s) {
  const Peaks s = run("damped/smooth_1khz.yaml", 20.0);
  check(s, {5e-4, 3e-4, 3e-4, 20, 80, 1e-4, 5e-5}, 20.0);
  EXPECT_LE(s.wbeam_3_5, 2e-4);
  EXPECT_LT(s.line229_last, 3 * s.line229_early + 2e-6);
  const Peaks n = run("damped/nominal_1khz.yaml", 20.0);
  check(n, {0.3, 7e-3, 7e-3, 100, 400 + 1e-9, 2e-4, 1e-4}, 20.0);
  EXPECT_LE(n.wbeam_3_5, 1e-3);
  EXPECT_LT(n.line229_last, 3 * n.line229_early + 2e-6);
}

// The exponential plant (integrator.type: exponential, docs/fast-plant.md) on the sampled loops,
// against the converged IDA run of the same loop: design D's smooth start on its lightly damped
// arm ([3, 5] s metrics within 1 %), and the growth of the 229-Hz alias on the exactly undamped arm
// (nominal start, 1 kHz), a physical property of that loop: the same rate per second within 10 %.
TEST(LongSampledMpoc, ExponentialPlantMatchesTheConvergedIdaLoop) {
  const std::vector<std::string> converged = {"integrator.type=ida", "integrator.rtol=1e-10", "integrator.atol=1e-12"};
  const Peaks ida = run("damped/smooth_1khz.yaml", 20.0, converged);
  const Peaks ex = run("damped/smooth_1khz.yaml", 20.0, {"integrator.type=exponential"});
  ASSERT_TRUE(ex.finite);
  EXPECT_NEAR(ex.th_mean, ida.th_mean, 0.01 * ida.th_mean);
  EXPECT_NEAR(ex.wl_mean, ida.wl_mean, 0.01 * ida.wl_mean);
  EXPECT_NEAR(ex.wbeam_3_5, ida.wbeam_3_5, 0.01 * ida.wbeam_3_5);
  const Peaks ida_n = run("nominal_1khz.yaml", 20.0, converged);
  const Peaks ex_n = run("nominal_1khz.yaml", 20.0, {"integrator.type=exponential"});
  ASSERT_TRUE(ex_n.finite);
  const double g_ida = std::pow(ida_n.line229_last / ida_n.line229_early, 1.0 / 16.0);
  const double g_ex = std::pow(ex_n.line229_last / ex_n.line229_early, 1.0 / 16.0);
  std::printf("229-Hz line growth per second: converged IDA %.4f, exponential %.4f\n", g_ida, g_ex);
  EXPECT_GT(g_ida, 1.15);  // the undamped arm's alias grows (docs/mpoc-implicit.md)
  EXPECT_NEAR(g_ex - 1, g_ida - 1, 0.1 * (g_ida - 1));
}
