// The sensors' anti-alias filters in the design models (sensors/analog_filter.hpp
// append_analog_filters, the LQG design, flexarm-sim analyze; docs/lqg.md, "Anti-alias filters").
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "flexarm/beam/linear_arm.hpp"
#include "flexarm/control/lqg.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/linear_analysis.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/sensors/analog_filter.hpp"
#include "test_support.hpp"

using namespace flexarm;
using flexarm::test_support::analog_filter;

namespace {
using test_support::kPi;
using cd = std::complex<double>;

// C (jw I - A)^-1 B on a dense system
Eigen::MatrixXcd response(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, double f) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXcd M = cd(0, 2 * kPi * f) * Eigen::MatrixXcd::Identity(n, n) - A.cast<cd>();
  return C.cast<cd>() * M.partialPivLu().solve(B.cast<cd>());
}

LinearArm damped_arm() {
  Parameters p;
  p.kelvin_voigt = 8.3e-7;
  p.air_damping = 2.17;
  return linearize_at_rest(Model(p), ChebyshevOperator<double>(1.0, 12));
}


// the smooth start of configs/realistic/ at 1 kHz (the arm, the filters, an LQG)
SimulationConfig realistic_lqg() {
  SimulationConfig c;
  c.controller = ControllerKind::Lqg;
  c.observer.type = ObserverKind::None;
  c.loop_mode = LoopMode::Sampled;
  c.sampling_period = 1e-3;
  c.t_end = 1.0;
  c.plant.kelvin_voigt = 8.3e-7;
  c.plant.air_damping = 2.17;
  c.lqg.process_F = 16;
  c.lqg.r_F = 1e-5;
  for (int k : {ChannelWTip, ChannelWTipD, ChannelW3}) c.sensors.filter[k] = analog_filter(AnalogFilterType::Butterworth, 2, 200);
  return c;
}
}  // namespace

TEST(AntiAliasDesign, TheAugmentedArmIsTheFilterTimesTheArm) {
  // each filtered output of the augmented system is H_k(jw) times the bare arm's output, with
  // H_k from the sections' closed-form product (analog_filter_response), not the state space
  const LinearArm bare = damped_arm();
  AnalogFilterSettings f[kSensorChannels];
  f[ChannelWTip] = analog_filter(AnalogFilterType::Butterworth, 2, 200);
  f[ChannelWTipD] = analog_filter(AnalogFilterType::Bessel, 3, 350);
  f[ChannelW3] = analog_filter(AnalogFilterType::Butterworth, 4, 150);
  Eigen::MatrixXd A = bare.A, B = bare.B, C = bare.C, R;
  const int nf = append_analog_filters(f, A, B, C, &R);
  EXPECT_EQ(nf, 2 + 3 + 4);
  ASSERT_EQ(A.rows(), bare.A.rows() + nf);
  for (double hz : {3.0, 72.0, 230.0, 771.0}) {
    const Eigen::MatrixXcd G0 = response(bare.A, bare.B, bare.C, hz), G = response(A, B, C, hz);
    for (int k = 0; k < kSensorChannels; ++k) {
      const cd h = analog_filter_response(f[k], hz);
      for (int j = 0; j < 2; ++j)
        EXPECT_LT(std::abs(G(k, j) - h * G0(k, j)), 1e-9 * std::abs(G0(k, j)) + 1e-300)
            << sensor_channel_name(k) << " input " << j << " at " << hz << " Hz";
    }
  }
  // the rest map: filter states R C x are an equilibrium of the filters and read C x back
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(bare.A.rows(), -1.0, 2.0);
  Eigen::VectorXd xa(A.rows());
  xa << x, R * (bare.C * x);
  EXPECT_LT((A.bottomRows(nf) * xa).cwiseAbs().maxCoeff(), 1e-9 * (A.bottomRows(nf).cwiseAbs() * xa.cwiseAbs()).maxCoeff());
  EXPECT_LT((C * xa - bare.C * x).cwiseAbs().maxCoeff(), 1e-12 * (bare.C * x).cwiseAbs().maxCoeff());
  // no filter: nothing changes
  AnalogFilterSettings none[kSensorChannels];
  Eigen::MatrixXd A2 = bare.A, B2 = bare.B, C2 = bare.C;
  EXPECT_EQ(append_analog_filters(none, A2, B2, C2), 0);
  EXPECT_EQ(A2, bare.A);
  EXPECT_EQ(C2, bare.C);
  // a bad filter is named by its key
  f[ChannelW3].cutoff_hz = -1;
  try {
    append_analog_filters(f, A2, B2, C2);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.filter.w3.cutoff"), std::string::npos) << e.what();
  }
}

TEST(AntiAliasDesign, AFarFilterLeavesTheLqgLoopAsWithIdealSamplers) {
  // filters 100x above the sampling rate (2.3 us of lag) in the analysed plant change the loop of
  // the same controller by that lag only; the LQG designed with them recovers the ideal
  // design up to its discrete noise model (the filter reads the arm at the end of the sample
  // without the modes' small process-noise floor of that sample): measured 0.8 % in the
  // multiloop margin and 3 % in the delay margin, the same at 1e6 Hz
  SimulationConfig ideal = realistic_lqg();
  for (auto& f : ideal.sensors.filter) f = AnalogFilterSettings{};
  SimulationConfig far = realistic_lqg();
  for (int k : {ChannelWTip, ChannelWTipD, ChannelW3}) far.sensors.filter[k].cutoff_hz = 1e5;
  SimulationConfig far_unmodelled = far;
  far_unmodelled.lqg.model_filters = false;
  const LoopAnalysis a = analyze_sampled_loop(ideal), b = analyze_sampled_loop(far_unmodelled),
                     c = analyze_sampled_loop(far);
  EXPECT_EQ(a.filter_states, 0);
  EXPECT_EQ(b.filter_states, 6);
  EXPECT_NEAR(b.spectral_radius, a.spectral_radius, 1e-6);
  EXPECT_NEAR(b.multiloop_disk_margin, a.multiloop_disk_margin, 1e-3 * a.multiloop_disk_margin);
  EXPECT_LT(b.delay_margin, a.delay_margin);  // the filters' lag is spent from the delay margin
  EXPECT_GT(b.delay_margin, a.delay_margin - 1e-5);
  EXPECT_NEAR(c.spectral_radius, a.spectral_radius, 1e-6);
  EXPECT_NEAR(c.multiloop_disk_margin, a.multiloop_disk_margin, 0.02 * a.multiloop_disk_margin);
  EXPECT_NEAR(c.delay_margin, a.delay_margin, 0.05 * a.delay_margin);
  // the LQG's design carries the filter states
  const Model m{Parameters{}};
  const LqgDesign d = design_lqg(m, ChebyshevOperator<double>(1.0, 20), lqg_settings(far), 1e-3);
  EXPECT_EQ(d.nf, 6);
  EXPECT_EQ(d.nz, 2 * d.r + 6);
}

TEST(AntiAliasDesign, TheLqgThatModelsTheFilterKeepsItsTorqueLoop) {
  // 200-Hz filters on w(l), w_t(l), w''' with the default LQG weights: the design that models
  // them keeps the tau loop's margin (measured 0.99) and its delay margin (604 us); the one
  // designed for ideal samplers loses them to the filters' lag near 240 Hz (0.44, 328 us).
  // (With the margin design of configs/realistic/ the unmodelled one keeps more delay margin,
  // 835 against 595 us: docs/lqg.md, "Anti-alias filters".)
  SimulationConfig with = realistic_lqg();
  with.lqg = LqgSettings{};
  SimulationConfig without = with;
  without.lqg.model_filters = false;
  const LoopAnalysis a = analyze_sampled_loop(with), b = analyze_sampled_loop(without);
  ASSERT_TRUE(a.margins_defined && b.margins_defined);
  EXPECT_GT(a.loop_disk_margin[0], b.loop_disk_margin[0] + 0.3);
  EXPECT_GT(a.delay_margin, 1.5 * b.delay_margin);
  EXPECT_GE(a.delay_margin, 5e-4);
}

TEST(AntiAliasDesign, TheMpocLoopGrowsAtTheRateAnalyzeGivesWhenItsTipRateIsFiltered) {
  // the time-domain truth of the analysed loop with filters: design D of the implicit MPOC with a
  // 200-Hz 2nd-order filter on w_t(l) (configs/realistic/mpoc_design_d_filtered_1khz.yaml) is
  // unstable by analyze (a 99.8-Hz mode, e-folding in 6.2 ms); the nonlinear, sub-stepped run
  // grows at that rate until the actuator bounds stop it (measured 5.8 ms between the envelopes
  // of [10, 15) and [25, 30) ms); with the w_t(l) filter off analyze calls it stable and the run
  // stays small
  const std::string path = std::string(FLEXARM_SOURCE_DIR) + "/configs/realistic/mpoc_design_d_filtered_1khz.yaml";
  auto envelopes = [](const SimulationConfig& c, double& early, double& late) {
    early = late = 0;
    run_closed_loop(c, [&](const SampleRecord& r, const Plant&) {
      if (r.t >= 0.010 && r.t < 0.015) early = std::max(early, std::abs(r.w_tip));
      if (r.t >= 0.025 && r.t < 0.030) late = std::max(late, std::abs(r.w_tip));
    });
  };
  const SimulationConfig cfg = load_config(path, {"simulation.t_end=0.03"});
  const LoopAnalysis a = analyze_sampled_loop(cfg);
  ASSERT_GT(a.spectral_radius, 1.1);
  EXPECT_NEAR(a.worst_mode.freq_hz, 100, 5);
  double early = 0, late = 0;
  envelopes(cfg, early, late);
  const double e_fold = 0.015 / std::log(late / early);
  EXPECT_NEAR(e_fold, a.e_fold_s, 0.25 * a.e_fold_s) << "envelopes " << early << " -> " << late;
  const SimulationConfig stable = load_config(path, {"simulation.t_end=0.03", "sensors.filter.w_tip_d.type=none"});
  EXPECT_LT(analyze_sampled_loop(stable).spectral_radius, 1.0);
  envelopes(stable, early, late);
  EXPECT_LT(late, 3e-4);
  EXPECT_LT(late, 0.1 * 1.7e-3);  // a tenth of the unstable run's late envelope (measured 1.7e-3 m)
}
