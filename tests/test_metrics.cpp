// Metrics (loop/metrics.hpp) on synthetic series with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/loop/metrics.hpp"

using namespace flexarm;

namespace {
SampleRecord rec(double t, double e1, double th, double thr, double w, double wh, double tau, double F) {
  SampleRecord r;
  r.t = t;
  r.e1 = e1;
  r.theta = th;
  r.theta_r = thr;
  r.w_tip = w;
  r.w_tip_hat = wh;
  r.tau = tau;
  r.F_b = F;
  return r;
}
}  // namespace

// e1 = 2 exp(-t): t_c = ln(20) exactly for the 5 % threshold (sampled: the first sample at or after);
// sin signals over whole periods: mean |sin| = 2/pi; max |.| = amplitude.
TEST(Metrics, KnownAnswersOnSyntheticSeries) {
  MetricsSettings s;
  s.t_from = 1.0;
  s.t_to = 3.0;
  MetricsAccumulator acc(s);
  const double dt = 1e-4, w = 2 * M_PI;  // one period per second: [1, 3] holds two periods
  for (int k = 0; k <= 40000; ++k) {
    const double t = k * dt;
    const double tau = 10 * std::cos(w * t) + (t < 0.5 ? 100 * t : 0.0);  // a 50 N m start-up peak
    acc.add(rec(t, 2 * std::exp(-t), 0.3 * std::sin(w * t) + 1.0, 1.0, -0.01 * std::sin(w * t), 0.02 * std::sin(w * t), tau,
                -7 * std::sin(w * t)));
  }
  const Metrics m = acc.result();
  EXPECT_EQ(m.samples, 20001);
  const double mean_abs_sin = 2 / M_PI;
  // the sample mean over the closed interval: end points add O(dt) to the exact time average
  EXPECT_NEAR(m.atem_theta, 0.3 * mean_abs_sin, 1e-4);
  EXPECT_NEAR(m.atem_w_tip, 0.01 * mean_abs_sin, 1e-6);
  EXPECT_NEAR(m.atem_w_tip_hat, 0.02 * mean_abs_sin, 1e-6);
  const double atem_e1 = 2 * (std::exp(-1.0) - std::exp(-3.0)) / 2.0;  // mean of 2 e^-t on [1, 3]
  EXPECT_NEAR(m.atem_e1, atem_e1, 1e-4);
  EXPECT_NEAR(m.mim_tau, 10.0, 1e-9);  // the start-up peak is outside [1, 3]
  EXPECT_NEAR(m.mim_F_b, 7.0, 1e-6);
  EXPECT_NEAR(m.t_c, std::log(20.0), dt);
  EXPECT_GE(m.t_c, std::log(20.0));
  EXPECT_NEAR(m.mim_tau_tc, 10 * std::cos(w * 0.4999) + 49.99, 0.5);  // the peak near t = 0.5 lies inside (0, t_c]
}

TEST(Metrics, EmptyIntervalAndUnreachedThreshold) {
  MetricsSettings s;
  s.t_from = 10;
  s.t_to = 20;
  MetricsAccumulator acc(s);
  for (int k = 0; k < 100; ++k) acc.add(rec(0.01 * k, 1.0, 0, 0, 0, 0, 3.0 + k, 0));  // e1 never decays
  const Metrics m = acc.result();
  EXPECT_EQ(m.samples, 0);
  EXPECT_TRUE(std::isnan(m.atem_e1));
  EXPECT_TRUE(std::isnan(m.mim_tau));
  EXPECT_TRUE(std::isnan(m.t_c));
  EXPECT_EQ(m.mim_tau_tc, 102.0);  // whole run when t_c is not reached
  EXPECT_EQ(Metrics::names().size(), m.values().size());
}
