// The finite-difference linearisation of the real-time path (linearize_realtime_path,
// loop/linear_analysis.hpp; docs/lqg.md "Linearising the real-time path"). Independent truth:
// the analytic LinearControllers of the LQG and the sampled PDS, and the nonlinear simulation of
// the MPOC loop (growth rate and frequency of the mode analyze calls unstable).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/linear_analysis.hpp"

#ifndef FLEXARM_SOURCE_DIR
#define FLEXARM_SOURCE_DIR "."
#endif

using namespace flexarm;

namespace {
// the shipped 1-ms smooth start with overrides; the arm with 0.5 % Kelvin-Voigt damping of mode 1
// (plant.kelvin_voigt = 2.2e-5, as tests/test_lqg.cpp: the undamped beam leaves unmodelled modes on
// the unit circle to ~1e-7, where the eigenvalues are ill-conditioned)
SimulationConfig smooth_1khz(std::vector<std::string> overrides) {
  overrides.push_back("plant.kelvin_voigt=2.2e-5");
  return load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/smooth_1khz.yaml", overrides);
}
double rel_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}
void expect_same_analysis(const SimulationConfig& cfg, const char* what) {
  const LoopAnalysis an = analyze_sampled_loop(cfg);
  const LoopAnalysis fd = analyze_sampled_loop(cfg, 0.0, ControllerLinearization::FiniteDifference);
  EXPECT_FALSE(an.finite_difference);
  EXPECT_TRUE(fd.finite_difference);
  EXPECT_EQ(an.controller_states, fd.controller_states);
  EXPECT_NEAR(fd.spectral_radius, an.spectral_radius, 1e-6 * an.spectral_radius) << what;
  ASSERT_EQ(fd.modes.size(), an.modes.size()) << what;
  for (std::size_t k = 0; k < 6 && k < an.modes.size(); ++k) {
    EXPECT_NEAR(fd.modes[k].freq_hz, an.modes[k].freq_hz, 1e-6 * an.modes[k].freq_hz) << what << " mode " << k;
    EXPECT_NEAR(fd.modes[k].abs_z, an.modes[k].abs_z, 1e-6) << what << " mode " << k;
  }
  EXPECT_NEAR(fd.disk_margin, an.disk_margin, 1e-6 * (1 + an.disk_margin)) << what;
  EXPECT_NEAR(fd.delay_margin, an.delay_margin, 1e-3 * cfg.sampling_period) << what;
}
// the stable range of one scanned parameter (nullptr if it was not scanned)
const LoopAnalysis::Range* range_of(const LoopAnalysis& a, const std::string& parameter) {
  for (const auto& r : a.ranges)
    if (r.parameter == parameter) return &r;
  return nullptr;
}
// max abs(w(l)) of the nonlinear sampled loop in windows of length win over [0, t_end)
std::vector<double> tip_windows(SimulationConfig cfg, double t_end, double win) {
  cfg.t_end = t_end;
  std::vector<double> w(static_cast<std::size_t>(std::lround(t_end / win)), 0.0);
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
    const auto k = static_cast<std::size_t>(r.t / win);
    if (k < w.size()) w[k] = std::max(w[k], std::abs(r.w_tip));
  });
  return w;
}
// about rest: gravity off, reference zero, exact sensors, a small initial hub angle
const std::vector<std::string> kAtRest = {"plant.gravity=0", "reference.type=constant", "reference.value=0",
                                          "initial.w_tip_hat=0", "sensors.noise.enabled=false",
                                          "sensors.quantisation.theta=0"};
std::vector<std::string> at_rest(std::vector<std::string> extra) {
  extra.insert(extra.end(), kAtRest.begin(), kAtRest.end());
  return extra;
}
}  // namespace

TEST(RealTimeLinearization, LqgMatchesTheAnalyticController) {
  for (const char* delay : {"controller.lqg.delay=0", "controller.lqg.delay=1"}) {
    const SimulationConfig cfg = smooth_1khz({"controller.type=lqg", delay});
    const SpatialOperator<double> op = make_operator(cfg);
    const LinearController an = lqg_linear_controller(design_lqg(controller_model(cfg), op, lqg_settings(cfg), cfg.sampling_period));
    const LinearController fd = linearize_realtime_path(cfg);
    ASSERT_EQ(fd.Ac.rows(), an.Ac.rows()) << delay;
    EXPECT_LT(rel_diff(fd.Ac, an.Ac), 1e-6) << delay;
    EXPECT_LT(rel_diff(fd.Bc, an.Bc), 1e-6) << delay;
    EXPECT_LT(rel_diff(fd.Cc, an.Cc), 1e-6) << delay;
    EXPECT_LT((fd.Dc - an.Dc).norm(), 1e-6 * (1 + an.Dc.norm())) << delay;
    expect_same_analysis(cfg, delay);
  }
}

TEST(RealTimeLinearization, SampledPdsMatchesTheAnalyticController) {
  // the paper's gains with an integral term (the analytic form has the rectangle-rule integral)
  const SimulationConfig cfg = smooth_1khz({"controller.type=pds", "controller.pds.continuous=false", "controller.pds.ki=300"});
  const LinearController an = pds_linear_controller(cfg.pds, cfg.sampling_period);
  const LinearController fd = linearize_realtime_path(cfg);
  EXPECT_LT(rel_diff(fd.Ac, an.Ac), 1e-9);
  EXPECT_LT(rel_diff(fd.Bc, an.Bc), 1e-9);
  EXPECT_LT(rel_diff(fd.Cc, an.Cc), 1e-9);
  EXPECT_LT(rel_diff(fd.Dc, an.Dc), 1e-9);
  const LoopAnalysis a = analyze_sampled_loop(cfg);
  const LoopAnalysis f = analyze_sampled_loop(cfg, 0.0, ControllerLinearization::FiniteDifference);
  EXPECT_GT(a.spectral_radius, 10.0);  // the paper's PDS at 1 ms on I_h = 0.01 (docs/pds-sampling.md)
  EXPECT_NEAR(f.spectral_radius, a.spectral_radius, 1e-6 * a.spectral_radius);
}

TEST(RealTimeLinearization, MpocStateRoundTripsAndNeedsAnObserver) {
  const SimulationConfig cfg = smooth_1khz({});
  const SpatialOperator<double> op = make_operator(cfg);
  RealTimePath<Eigen::Dynamic> path = make_realtime_path(cfg, op);
  // PDE observer 3 N + 1 (N = 20 unknown nodes) + the MPOC's filters (2) and drift correction (4)
  const Eigen::VectorXd x0 = path.linear_state();
  EXPECT_EQ(x0.size(), 3 * op.dofs() + 1 + 6);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(x0.size(), -1e-3, 2e-3);
  path.set_linear_state(x);
  EXPECT_EQ((path.linear_state() - x).norm(), 0.0);
  EXPECT_THROW(path.set_linear_state(Eigen::VectorXd::Zero(x0.size() + 1)), std::invalid_argument);
  // the modal observer: 3 m + 2 (modal coordinates, rates, accelerations, thdd, the injection)
  const SimulationConfig modal = smooth_1khz({"observer.type=modal", "observer.internal_model=paper"});
  RealTimePath<Eigen::Dynamic> mp = make_realtime_path(modal, op);
  const Eigen::VectorXd xm = Eigen::VectorXd::LinSpaced(mp.linear_state().size(), -1e-4, 3e-4);
  EXPECT_EQ(xm.size(), 3 * modal.observer.settings.modes + 2 + 6);
  mp.set_linear_state(xm);
  EXPECT_EQ((mp.linear_state() - xm).norm(), 0.0);
  EXPECT_LT(analyze_sampled_loop(modal).spectral_radius, 1.0);  // damped arm: measured 0.999749 (PDE observer 0.999766)
  SimulationConfig none = cfg;
  none.observer.type = ObserverKind::None;
  try {
    (void)linearize_realtime_path(none);
    ADD_FAILURE() << "no error for observer none";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("observer.type"), std::string::npos) << e.what();
  }
}

TEST(RealTimeLinearization, MpocAnalyzeAgreesWithTheNonlinearSimulation) {
  // stable direction: the shipped implicit MPOC at 1 ms on the damped arm; analyze calls it
  // stable and the nonlinear loop (about rest, gravity off) from theta(0) = 1e-3 rad decays
  const SimulationConfig stable = smooth_1khz(at_rest({"initial.theta=1e-3"}));
  const LoopAnalysis as = analyze_sampled_loop(stable);
  EXPECT_TRUE(as.finite_difference);
  EXPECT_LT(as.spectral_radius, 1.0);
  const std::vector<double> ws = tip_windows(stable, 3.0, 1.0);
  std::printf("stable MPOC: rho %.9f; max|w(l)| per second %.3g, %.3g, %.3g m\n", as.spectral_radius, ws[0], ws[1], ws[2]);
  EXPECT_LT(ws[2], 0.01 * ws[0]);  // measured 4.4e-5 -> 1.4e-8 m

  // unstable direction: the row-2 reaching floor raised to 100 m/s^2; analyze finds a mode near
  // 228 Hz growing at 1 / e_fold; the nonlinear loop from theta(0) = 1e-7 rad grows at that rate and
  // frequency until the state-dependent gains (not in the linearisation at rest) bound it
  const SimulationConfig unstable = smooth_1khz(at_rest({"initial.theta=1e-7", "controller.mpoc.reach_min2=100"}));
  const LoopAnalysis au = analyze_sampled_loop(unstable);
  EXPECT_GT(au.spectral_radius, 1.05);
  EXPECT_NEAR(au.worst_mode.freq_hz, 228, 10);
  const double sigma = std::log(au.spectral_radius) / unstable.sampling_period;  // [1/s]
  const std::vector<double> wu = tip_windows(unstable, 0.3, 0.05);
  const double measured = std::log(wu[1] / wu[0]) / 0.05;
  std::printf("unstable MPOC: rho %.6f at %.1f Hz, predicted growth %.1f 1/s, measured %.1f 1/s on [0, 0.1] s; "
              "max|w(l)| %.3g -> %.3g m\n", au.spectral_radius, au.worst_mode.freq_hz, sigma, measured, wu[0], wu.back());
  EXPECT_NEAR(measured, sigma, 0.25 * sigma);  // measured 77 against 85 1/s
  EXPECT_GT(wu.back(), 1e3 * wu[0]);
}

TEST(RealTimeLinearization, MpocLowFrequencyMarginNeedsASoftObserverInjection) {
  // docs/mpoc-implicit.md, "Observer gains": the implicit MPOC cancels the estimate's elastic hub
  // moment (v1), so a stiff tip injection of the observer (kp 2500 1/s^2, kd 100 1/s, the
  // observer's default) feeds the measured tip into the cancelled moment and leaves a multiloop
  // disk margin of 0.06 at 0.23 Hz (EI stable only down to x0.94); the shipped configs' soft
  // injection (kp 100, kd 10) gives 0.32 and the whole EI scan. Damped arm (see smooth_1khz()).
  const LoopAnalysis soft = analyze_sampled_loop(smooth_1khz({}));
  const LoopAnalysis stiff = analyze_sampled_loop(smooth_1khz({"observer.kp=2500", "observer.kd=100"}));
  std::printf("MPOC multiloop disk margin: soft injection %.4f at %.3f Hz, stiff %.4f at %.3f Hz\n",
              soft.multiloop_disk_margin, soft.multiloop_disk_freq_hz, stiff.multiloop_disk_margin,
              stiff.multiloop_disk_freq_hz);
  ASSERT_LT(soft.spectral_radius, 1.0);
  ASSERT_LT(stiff.spectral_radius, 1.0);
  EXPECT_GT(soft.multiloop_disk_margin, 0.25);  // measured 0.316
  EXPECT_LT(stiff.multiloop_disk_margin, 0.1);  // measured 0.059
  EXPECT_LT(stiff.multiloop_disk_freq_hz, 1.0);  // the slow tip-row mode, 0.23 Hz
  ASSERT_NE(range_of(soft, "plant.EI"), nullptr);
  ASSERT_NE(range_of(stiff, "plant.EI"), nullptr);
  EXPECT_LE(range_of(soft, "plant.EI")->low, 0.9);   // EI -10 % stable; measured x0.10 (the scan's end)
  EXPECT_GT(range_of(stiff, "plant.EI")->low, 0.9);  // measured x0.94
}

TEST(RealTimeLinearization, MpocLoadedRegimeHasTheGrowing229HzMode) {
  // docs/mpoc-implicit.md, "The loaded regime": at rest (gravity off) the reaching gains sit at
  // their floors and the shipped 1-ms loop's worst mode is at 435 Hz; on the moving, gravity-loaded
  // arm K_i = c_delta_i^2 abs(v_i) is above the floors and both layer gains sit at layer_gain_max.
  // That linearisation has the 229-Hz mode that the converged 20-s simulations grow (measured at
  // rtol 1e-10 on the undamped arm: about 1.3x per second on both starts, an e-folding time of
  // about 3.8 s), and 0.5 % structural damping removes it (flat for 20 s in those runs).
  const std::string file = std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/smooth_1khz.yaml";
  const LoopAnalysis u = analyze_sampled_loop(load_config(file, {}));
  ASSERT_TRUE(u.has_loaded);
  std::printf("loaded regime, undamped arm: rho %.9f at %.2f Hz, e-fold %.3g s (at rest: rho %.6f at %.1f Hz)\n",
              u.loaded_spectral_radius, u.loaded_worst_mode.freq_hz, u.loaded_e_fold_s, u.spectral_radius,
              u.worst_mode.freq_hz);
  EXPECT_NEAR(u.loaded_worst_mode.freq_hz, 229.0, 2.0);  // computed 228.81 Hz
  EXPECT_GT(u.loaded_e_fold_s, 2.5);                     // computed 4.12 s against the measured ~3.8 s
  EXPECT_LT(u.loaded_e_fold_s, 8.0);
  EXPECT_GT(u.worst_mode.freq_hz, 400.0);  // at rest the worst mode is another one (435 Hz)
  // the loaded regime is the loop with floors high enough that T K / zeta >= layer_gain_max
  const LoopAnalysis raised =
      analyze_sampled_loop(load_config(file, {"controller.mpoc.reach_min1=1000", "controller.mpoc.reach_min2=1000"}));
  EXPECT_NEAR(raised.spectral_radius, u.loaded_spectral_radius, 1e-12);
  // damped arm: stable in the loaded regime too
  const LoopAnalysis d = analyze_sampled_loop(smooth_1khz({}));
  ASSERT_TRUE(d.has_loaded);
  EXPECT_LT(d.loaded_spectral_radius, 1.0);  // computed 0.99953
  // no such regime for unbounded layer gains or another controller
  EXPECT_FALSE(analyze_sampled_loop(smooth_1khz({"controller.mpoc.layer_gain_max=0"})).has_loaded);
  EXPECT_FALSE(analyze_sampled_loop(smooth_1khz({"controller.type=lqg"})).has_loaded);
}

TEST(RealTimeLinearization, DesignDMeetsTheMarginTargets) {
  // configs/sampled/damped/ (design D, docs/mpoc-implicit.md "A search over the implicit law's
  // keys") on the margins' arm (0.5 % damping, as every margin in docs/): the issue's targets,
  // disk margin >= 0.5 (multiloop: computed 0.658 at 0.78 Hz), extra delay >= 500 us (765 us),
  // stable for M +-20 %, EI and rho_A +-10 %, I_h x0.7..3 (computed: the whole scan but EI from x0.21)
  const LoopAnalysis a = analyze_sampled_loop(
      load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/damped/smooth_1khz.yaml", {"plant.kelvin_voigt=2.2e-5"}));
  ASSERT_LT(a.spectral_radius, 1.0);
  EXPECT_GE(a.multiloop_disk_margin, 0.5);
  EXPECT_GE(a.delay_margin, 500e-6);
  const std::pair<const char*, std::pair<double, double>> need[] = {
      {"plant.tip_mass", {0.8, 1.2}}, {"plant.EI", {0.9, 1.1}}, {"plant.rho_A", {0.9, 1.1}}, {"plant.hub_inertia", {0.7, 3.0}}};
  for (const auto& [name, lohi] : need) {
    const LoopAnalysis::Range* r = range_of(a, name);
    ASSERT_NE(r, nullptr) << name;
    EXPECT_LE(r->low, lohi.first) << name;
    EXPECT_GE(r->high, lohi.second) << name;
  }
  // the shipped undamped-arm design misses the disk margin (0.32), as docs/sampled-control.md says
  EXPECT_LT(analyze_sampled_loop(smooth_1khz({})).multiloop_disk_margin, 0.5);
  ASSERT_TRUE(a.has_loaded);
  EXPECT_LT(a.loaded_spectral_radius, 1.0);
}

TEST(RealTimeLinearization, ActuatorLimitsAreLeftOutOfTheSmallSignalPath) {
  // configs/sampled/ set actuators.tau_max 100, F_max 400; a difference step of an estimate state
  // commands beyond them (the MPOC cancels the estimate's elastic moment), which the linearisation
  // refused as "left the smooth region" before the limits were dropped from its path: the result
  // is the one without limits, exactly
  const LinearController with = linearize_realtime_path(smooth_1khz({}));
  const LinearController without = linearize_realtime_path(smooth_1khz({"actuators.tau_max=0", "actuators.F_max=0"}));
  EXPECT_EQ((with.Ac - without.Ac).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((with.Bc - without.Bc).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((with.Cc - without.Cc).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((with.Dc - without.Dc).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(with.Dc.cwiseAbs().maxCoeff(), 0.0);
}

TEST(RealTimeLinearization, AnalyzeReportsTheArmDampingAndNoMarginsOfAnUnstableLoop) {
  // the arm's damping that analyze reports (LoopAnalysis::arm_modes). Independent truth: the
  // Kelvin-Voigt damping is D = c_kv K (beam/linear_arm.hpp), i.e. stiffness-proportional, so each
  // free-hub mode of omega_k (free_hub_modes, the undamped problem) keeps |s| = omega_k and has the
  // damping ratio c_kv omega_k / 2 exactly
  const double ckv = 2.2e-5;
  const SimulationConfig damped = smooth_1khz({});
  const LoopAnalysis a = analyze_sampled_loop(damped);
  const ArmModes free = free_hub_modes(linearize_at_rest(Model(arm_parameters(damped)), make_operator(damped)));
  EXPECT_EQ(a.kelvin_voigt, ckv);
  ASSERT_GE(a.arm_modes.size(), 4u);
  // (the highest collocation modes are overdamped at this c_kv and not listed)
  for (std::size_t k = 0; k < 4; ++k) {
    const double w = free.omega(Eigen::Index(k + 1));  // omega(0) is the rigid mode
    EXPECT_NEAR(a.arm_modes[k].freq_hz, w / 6.283185307179586, 1e-6 * w) << k;
    EXPECT_NEAR(a.arm_modes[k].damping, ckv * w / 2, 1e-6 * ckv * w) << k;
  }
  // the nearest arm mode below 1 kHz (above 500 Hz by its alias) to the worst closed-loop mode
  // and the disk margin: here both at 0.24 Hz, so mode 1 (72 Hz)
  ASSERT_TRUE(a.margins_defined);
  EXPECT_EQ(a.worst_mode_arm_mode, 0);
  EXPECT_EQ(a.disk_arm_mode, 0);
  auto alias_gap = [&](std::size_t k, double f) {
    const double fk = a.arm_modes[k].freq_hz;
    return std::abs((fk > 500 ? 1000 - fk : fk) - f);
  };
  for (std::size_t k = 0; k < a.arm_modes.size() && a.arm_modes[k].freq_hz < 1000; ++k) {
    EXPECT_LE(alias_gap(std::size_t(a.worst_mode_arm_mode), a.worst_mode.freq_hz), alias_gap(k, a.worst_mode.freq_hz)) << k;
    EXPECT_LE(alias_gap(std::size_t(a.disk_arm_mode), a.multiloop_disk_freq_hz), alias_gap(k, a.multiloop_disk_freq_hz)) << k;
  }
  // the undamped arm of the shipped config: unstable at rest (rho 1.0038), so no margin exists;
  // its arm damping is exactly zero
  const LoopAnalysis u = analyze_sampled_loop(load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/smooth_1khz.yaml", {}));
  EXPECT_GT(u.spectral_radius, 1.0);
  EXPECT_FALSE(u.margins_defined);
  EXPECT_FALSE(u.scans_defined);
  EXPECT_EQ(u.disk_arm_mode, -1);
  // its worst mode at rest, 435.3 Hz, sits at mode 3 (433 Hz); the loaded regime's 229 Hz is the
  // alias of mode 4 (771 Hz), not mode 2 (232 Hz)
  EXPECT_EQ(u.worst_mode_arm_mode, 2);
  ASSERT_TRUE(u.has_loaded);
  EXPECT_EQ(u.loaded_arm_mode, 3);
  ASSERT_FALSE(u.arm_modes.empty());
  for (const auto& m : u.arm_modes) EXPECT_EQ(m.damping, 0.0);
  EXPECT_TRUE(a.scans_defined);
}
