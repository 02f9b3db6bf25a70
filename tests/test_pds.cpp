// The PDS baseline: continuous-time stability, the sampled-law instability predicted by the
// linear analysis (docs/model-interpretation.md R7), and the nonlinear closed loop showing both.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "flexarm/control/pds.hpp"
#include "flexarm/loop/continuous_pds.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/linear_analysis.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"

using namespace flexarm;

TEST(PdsLinearAnalysis, ContinuousStableSampledUnstableAboveTenMicroseconds) {
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const LinearArm lin = linearize_at_rest(model, make_operator(cfg));
  const double abscissa = pds_continuous_abscissa(lin, cfg.pds);
  const double r1ms = pds_sampled_spectral_radius(lin, cfg.pds, 1e-3);
  const double r100us = pds_sampled_spectral_radius(lin, cfg.pds, 1e-4);
  const double r5us = pds_sampled_spectral_radius(lin, cfg.pds, 5e-6);
  // bisection for the stability limit
  double lo = 1e-6, hi = 1e-4;
  for (int i = 0; i < 40; ++i) {
    const double m = std::sqrt(lo * hi);
    (pds_sampled_spectral_radius(lin, cfg.pds, m) <= 1.0 + 1e-4 ? lo : hi) = m;  // undamped modes sit on |z| = 1 (+ round-off)
  }
  std::printf("PDS: continuous abscissa %.3e 1/s; rho(1 ms) = %.2f, rho(100 us) = %.2f, rho(5 us) = %.4f; limit T* = %.3e s\n",
              abscissa, r1ms, r100us, r5us, lo);
  EXPECT_LT(abscissa, 0.0);
  EXPECT_GT(r1ms, 10.0);
  EXPECT_GT(r100us, 2.0);
  EXPECT_LE(r5us, 1.0 + 1e-4);
  EXPECT_GT(lo, 7e-6);
  EXPECT_LT(lo, 1e-5);
}

TEST(PdsClosedLoop, ContinuousModeStaysBoundedOverTenSeconds) {
  SimulationConfig cfg;  // paper gains and reference, continuous PDS
  cfg.t_end = 10.0;
  double max_e_late = 0, max_tau = 0, max_F = 0, max_w = 0, max_w_late = 0;
  long rows = 0;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
    ++rows;
    max_tau = std::max(max_tau, std::abs(r.tau));
    max_F = std::max(max_F, std::abs(r.F_b));
    max_w = std::max(max_w, std::abs(r.w_tip));
    if (r.t >= 3.0) {
      max_e_late = std::max(max_e_late, std::abs(r.theta - r.theta_r));
      max_w_late = std::max(max_w_late, std::abs(r.w_tip));
    }
    ASSERT_TRUE(std::isfinite(r.theta) && std::isfinite(r.w_tip));
  });
  std::printf("PDS continuous, 10 s: max|e| on [3,10] s = %.3e rad, max|w(l)| = %.3e m (on [3,10] s: %.3e), max|tau| = %.1f N m, max|F_b| = %.1f N\n",
              max_e_late, max_w, max_w_late, max_tau, max_F);
  EXPECT_EQ(rows, 10001);
  EXPECT_LT(max_e_late, 1e-2);   // tracks the 0.62 rad cosine
  EXPECT_LT(max_w_late, 1e-2);   // tip deflection stays small
  EXPECT_NEAR(max_tau, 50000 * 0.62, 1.0);  // the initial kick kp * |theta_r(0) - theta(0)|
}

TEST(PdsClosedLoop, SampledAtOneMillisecondDiverges) {
  // rho = 80 per sample: within ten samples the commands grow far beyond the initial kick of
  // kp * 0.62 = 31 kN m and the tip deflection leaves the beam model's range (|w(l)| > 0.1 l),
  // where the continuous loop keeps |w(l)| below 2 cm.
  SimulationConfig cfg;
  cfg.pds.continuous = false;
  cfg.sampling_period = 1e-3;
  cfg.t_end = 0.01;
  double max_tau = 0, max_w = 0;
  bool failed = false;
  try {
    run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
      max_tau = std::max(max_tau, std::abs(r.tau));
      max_w = std::max(max_w, std::abs(r.w_tip));
    });
  } catch (const std::exception& e) {
    failed = true;
    std::printf("sampled PDS at 1 ms: integration stopped: %s\n", e.what());
  }
  std::printf("sampled PDS at 1 ms, 10 ms: max|tau| = %.3e N m, max|w(l)| = %.3e m (failed = %d)\n", max_tau, max_w, failed);
  EXPECT_TRUE(failed || (max_tau > 10 * 31000.0 && max_w > 0.1 * cfg.plant.length));
}

TEST(PdsClosedLoop, SampledAtFiveMicrosecondsFollowsTheContinuousLoop) {
  // Below the predicted limit (about 9 us) the sampled law behaves like the continuous one.
  auto run = [](bool continuous) {
    SimulationConfig cfg;
    cfg.pds.continuous = continuous;
    cfg.sampling_period = 5e-6;
    cfg.t_end = 0.01;
    cfg.output_every = 200;  // every millisecond
    std::vector<double> th;
    double max_tau = 0;
    run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
      th.push_back(r.theta);
      max_tau = std::max(max_tau, std::abs(r.tau));
    });
    return std::make_pair(th, max_tau);
  };
  const auto s = run(false), c = run(true);
  ASSERT_EQ(s.first.size(), c.first.size());
  double d = 0;
  for (std::size_t i = 0; i < s.first.size(); ++i) d = std::max(d, std::abs(s.first[i] - c.first[i]));
  std::printf("sampled PDS at 5 us vs continuous, 10 ms: max|theta_s - theta_c| = %.3e rad, max|tau| %.1f vs %.1f\n", d,
              s.second, c.second);
  EXPECT_LT(d, 5e-3);
  EXPECT_LT(s.second, 1.05 * c.second);
}

TEST(PdsController, NonFiniteMeasurementHoldsTheLastFiniteCommand) {
  PdsController c;
  PdsConfig g;
  c.configure(g, 1e-3);
  Measurement m;
  m.theta = 0.1;
  const ReferenceSample r{0.0, 0.0, 0.0};
  const PdsCommand first = c.step(m, r);
  EXPECT_DOUBLE_EQ(first.tau, -g.kp * 0.1);  // the law itself
  m.w_tip = std::nan("");
  const PdsCommand held = c.step(m, r);
  EXPECT_EQ(held.tau, first.tau);
  EXPECT_EQ(held.F_b, first.F_b);
  static_assert(noexcept(c.step(m, r)), "step() must be noexcept");
}

// Continuous PDS with sample-and-hold noise (ContinuousPds::hold_noise): the law is pds_law on
// the scaled measurement f q, and the analytic gradients the plant's Newton iteration uses match
// central differences of that law with the factors on (a wrong factor in a gradient would not
// change the solution, only the convergence, so it is checked directly).
TEST(PdsNoise, HeldFactorsInLawAndGradients) {
  const Model model;
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 10);
  Plant plant(model, op);
  PdsConfig g;  // the paper's gains
  g.ki = 30;    // exercise the integral's state too
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  ContinuousPds law(g, ref, plant);
  plant.set_feedback(&law);
  const int n = op.dofs();
  Eigen::VectorXd y = Eigen::VectorXd::Zero(2 * n + 3);
  for (int k = 0; k < y.size(); ++k) y(k) = 0.01 * std::sin(1.0 + 0.7 * k);
  const NoiseFactors f{1.07, 0.91, 1.13, 0.88, 1.21};
  law.hold_noise(f);
  EXPECT_TRUE(law.jumps_at_samples());
  const double t = 0.2;
  std::vector<double> dtau(y.size(), 0.0), dF(y.size(), 0.0);
  double tau = 0, F = 0;
  law.inputs(t, y, tau, F, dtau.data(), dF.data());
  Measurement m = measurement_from_state(op, y);
  apply_noise(m, f);
  const PdsCommand c = pds_law(g, m, ref.evaluate(t), y(2 * n + 2));
  EXPECT_EQ(tau, c.tau);
  EXPECT_EQ(F, c.F_b);
  for (int k = 0; k < y.size(); ++k) {
    const double h = 1e-6;
    Eigen::VectorXd yp = y, ym = y;
    yp(k) += h;
    ym(k) -= h;
    double tp, Fp, tm, Fm;
    law.inputs(t, yp, tp, Fp, nullptr, nullptr);
    law.inputs(t, ym, tm, Fm, nullptr, nullptr);
    const double scale_t = 1 + std::abs(dtau[k]), scale_F = 1 + std::abs(dF[k]);
    EXPECT_NEAR((tp - tm) / (2 * h), dtau[k], 1e-5 * scale_t) << "d tau / d y(" << k << ")";
    EXPECT_NEAR((Fp - Fm) / (2 * h), dF[k], 1e-5 * scale_F) << "d F_b / d y(" << k << ")";
  }
  Eigen::VectorXd z(1);
  Eigen::MatrixXd dz = Eigen::MatrixXd::Zero(1, y.size());
  law.aux_rhs(t, y, z, &dz);
  EXPECT_DOUBLE_EQ(z(0), f.theta * y(0) - ref.evaluate(t).r);  // the integral of the measured error
  EXPECT_DOUBLE_EQ(dz(0, 0), f.theta);
}
