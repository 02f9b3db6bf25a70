// DARE / Kalman solvers and the discrete LQG (control/riccati.hpp, control/lqg.hpp, docs/lqg.md).
#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/beam/linear_arm.hpp"
#include "flexarm/control/lqg.hpp"
#include "flexarm/control/riccati.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/linear_analysis.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"

using namespace flexarm;

namespace {
// The positive root of the scalar DARE b^2 x^2 + (r (1 - a^2) - q b^2) x - q r = 0.
double scalar_dare(double a, double b, double q, double r) {
  const double p = r * (1 - a * a) - q * b * b;
  return (-p + std::sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b);
}
// Riccati difference iteration X <- A'XA - A'XB (R + B'XB)^-1 B'XA + Q from X = Q (value iteration).
Eigen::MatrixXd riccati_iteration(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                                  const Eigen::MatrixXd& R) {
  Eigen::MatrixXd X = Q;
  for (int k = 0; k < 200000; ++k) {
    const Eigen::MatrixXd G = R + B.transpose() * X * B;
    const Eigen::MatrixXd Xn = A.transpose() * X * A - A.transpose() * X * B * G.inverse() * B.transpose() * X * A + Q;
    if ((Xn - X).norm() <= 1e-15 * Xn.norm()) return Xn;
    X = Xn;
  }
  return X;
}
}  // namespace

TEST(Dare, ScalarMatchesTheClosedForm) {
  for (double a : {0.5, 1.0, 1.7, -2.3})
    for (double q : {0.1, 1.0, 30.0}) {
      const double b = 0.7, r = 2.0;
      Eigen::MatrixXd A(1, 1), B(1, 1), Q(1, 1), R(1, 1);
      A << a;
      B << b;
      Q << q;
      R << r;
      const DareSolution s = solve_dare(A, B, Q, R);
      EXPECT_NEAR(s.X(0, 0), scalar_dare(a, b, q, r), 1e-12 * scalar_dare(a, b, q, r)) << "a " << a << " q " << q;
      EXPECT_LT(s.residual, 1e-13);
    }
}

TEST(Dare, DoubleIntegratorMatchesTheRiccatiIteration) {
  const double T = 0.1;
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R(1, 1);
  A << 1, T, 0, 1;
  B << T * T / 2, T;
  R << 0.5;
  const DareSolution s = solve_dare(A, B, Q, R);
  const Eigen::MatrixXd Xi = riccati_iteration(A, B, Q, R);
  EXPECT_LT((s.X - Xi).norm(), 1e-9 * Xi.norm());
  EXPECT_LT(dare_residual(A, B, Q, R, Eigen::MatrixXd(), s.X).norm(), 1e-10 * s.X.norm());
  EXPECT_LT(s.iterations, 30);  // quadratic convergence
  const Eigen::MatrixXd K = dlqr(A, B, Q, R);
  EXPECT_LT(spectral_radius(A - B * K), 1.0);
}

TEST(Dare, CrossTermEqualsTheShiftedProblem) {
  // cost x'Qx + 2x'Su + u'Ru with u = v - R^-1 S' x is the problem (A - B R^-1 S', Q - S R^-1 S')
  Eigen::MatrixXd A(2, 2), B(2, 1), Q(2, 2), R(1, 1), S(2, 1);
  A << 1.1, 0.2, -0.3, 0.9;
  B << 0.0, 1.0;
  Q << 2, 0.1, 0.1, 1;
  R << 1.5;
  S << 0.3, -0.2;
  const DareSolution s = solve_dare(A, B, Q, R, S);
  const DareSolution t = solve_dare(A - B * R.inverse() * S.transpose(), B, Q - S * R.inverse() * S.transpose(), R);
  EXPECT_LT((s.X - t.X).norm(), 1e-11 * s.X.norm());
  EXPECT_LT(s.residual, 1e-12);
}

TEST(Dare, UnstabilisableThrows) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2), R = Eigen::MatrixXd::Identity(1, 1);
  A << 1.5, 0, 0, 0.5;
  B << 0, 1;  // the unstable mode is not reachable
  EXPECT_THROW(solve_dare(A, B, Q, R), std::runtime_error);
  Eigen::MatrixXd Rneg = -R;
  EXPECT_THROW(solve_dare(A, B, Q, Rneg), std::runtime_error);
}

TEST(Kalman, GainSatisfiesTheFilterRiccatiEquation) {
  const double T = 0.01;
  Eigen::MatrixXd A(2, 2), C(1, 2), W(2, 2), V(1, 1);
  A << 1, T, 0, 1;
  C << 1, 0;
  W << T * T * T / 3, T * T / 2, T * T / 2, T;
  V << 1e-4;
  const KalmanGain k = kalman_gain(A, C, W, V);
  // P = A P A' - A P C' (C P C' + V)^-1 C P A' + W
  const Eigen::MatrixXd P = k.P, S = C * P * C.transpose() + V;
  const Eigen::MatrixXd res = A * P * A.transpose() - A * P * C.transpose() * S.inverse() * C * P * A.transpose() + W - P;
  EXPECT_LT(res.norm(), 1e-12 * P.norm());
  EXPECT_LT((k.L - P * C.transpose() * S.inverse()).norm(), 1e-12 * k.L.norm());
  // the predictor error dynamics A (I - L C) are stable
  EXPECT_LT(spectral_radius(A * (Eigen::MatrixXd::Identity(2, 2) - k.L * C)), 1.0);
}

namespace {
Parameters paper_arm() {
  Parameters p;  // Table 3: I_h = 0.01, gravity on
  return p;
}
}  // namespace

TEST(LinearArm, FreeHubModesDiagonaliseTheArm) {
  const Model model(paper_arm());
  const ChebyshevOperator<double> op(1.0, 20);
  const LinearArm lin = linearize_at_rest(model, op);
  const ArmModes md = free_hub_modes(lin);
  EXPECT_EQ(md.omega(0), 0.0);
  // Phi^T Mm Phi = I; Mm^-1 K Phi = Phi Omega^2
  const Eigen::MatrixXd MK = lin.Mm.fullPivLu().solve(lin.K);
  for (int j = 0; j < 6; ++j) {
    const Eigen::VectorXd res = MK * md.Phi.col(j) - md.omega(j) * md.omega(j) * md.Phi.col(j);
    EXPECT_LT(res.norm(), 1e-6 * std::max(1.0, md.omega(j) * md.omega(j)) * md.Phi.col(j).norm()) << j;
  }
  // the 96-mode study: 72, 232, 433 Hz for the first free-hub modes
  EXPECT_NEAR(md.omega(1) / (2 * M_PI), 72, 2);
  EXPECT_NEAR(md.omega(2) / (2 * M_PI), 232, 6);
  EXPECT_NEAR(md.omega(3) / (2 * M_PI), 433, 10);
}

TEST(LinearArm, KelvinVoigtDampingIsStiffnessProportional) {
  // D = c_kv K on the nodes: each free-hub mode of the linearisation gets the damping ratio
  // zeta_i = c_kv omega_i / 2 (Rayleigh damping, analytic), with omega_i the undamped frequency.
  Parameters p = paper_arm();
  p.kelvin_voigt = 2.2e-5;
  const ChebyshevOperator<double> op(1.0, 20);
  const LinearArm lin = linearize_at_rest(Model(p), op);
  const ArmModes md = free_hub_modes(linearize_at_rest(Model(paper_arm()), op));
  const Eigen::VectorXcd ev = eigenvalues(lin.A);
  for (int j = 1; j <= 4; ++j) {
    const double w = md.omega(j), zeta = p.kelvin_voigt * w / 2;
    // the eigenvalue closest to -zeta w + i w sqrt(1 - zeta^2)
    const std::complex<double> s0(-zeta * w, w * std::sqrt(1 - zeta * zeta));
    double best = 1e300;
    for (int k = 0; k < ev.size(); ++k) best = std::min(best, std::abs(ev(k) - s0));
    EXPECT_LT(best, 1e-6 * w) << "mode " << j << " zeta " << zeta;
  }
}

TEST(LqgDesign, GainsStabiliseTheDesignModelAndSolveTheirRiccatiEquations) {
  const Model model(paper_arm());
  const ChebyshevOperator<double> op(1.0, 20);
  for (double T : {1e-3, 5e-4, 1e-4}) {
    const LqgDesign d = design_lqg(model, op, LqgSettings{}, T);
    EXPECT_LT(d.dare_residual, 1e-9) << T;
    EXPECT_LT(d.kalman_residual, 1e-9) << T;
    EXPECT_LT(spectral_radius(d.Ax - d.Bx * d.K), 1.0) << T;
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(d.nz, d.nz);
    EXPECT_LT(spectral_radius(d.Ad * (I - d.L * d.Cm)), 1.0) << T;
    // the modal reduction is exact on the kept modes: Ad's eigenvalues are e^{+-i omega T} (the
    // rigid mode is a 2x2 Jordan block at 1: its computed eigenvalues are only sqrt(eps) accurate)
    const Eigen::VectorXcd ev = eigenvalues(d.Ad);
    for (int k = 0; k < ev.size(); ++k) EXPECT_NEAR(std::abs(ev(k)), 1.0, 1e-6);
  }
}

TEST(LqgDesign, FeedForwardHoldsTheTipStaticSagOff) {
  // gravity with the hub held at theta: the quasi-static command gives w(l) = 0 exactly, and
  // without distributed gravity the whole beam is straight (F_b = M g cos, tau = m g l / 2 cos)
  const Model model(paper_arm());
  const ChebyshevOperator<double> op(1.0, 20);
  const LqgDesign d = design_lqg(model, op, LqgSettings{}, 1e-3);
  EXPECT_NEAR(d.uff_grav(1), model.tip_mass(), 1e-9);
  EXPECT_NEAR(d.uff_grav(0), 0.5 * model.beam_mass() * model.length(), 1e-9);
  EXPECT_LT(d.zff_grav.norm(), 1e-9);
  Parameters pd = paper_arm();
  pd.distributed_gravity = true;
  const Model md(pd);
  const LqgDesign dd = design_lqg(md, op, LqgSettings{}, 1e-3);
  EXPECT_NEAR(dd.Cy.row(2).dot(dd.zff_grav), 0.0, 1e-9);  // w(l) = 0 on the kept modes too
  EXPECT_GT(dd.zff_grav.norm(), 1e-6);
}

TEST(LqgDesign, BadSettingsNameTheirKey) {
  const Model model(paper_arm());
  const ChebyshevOperator<double> op(1.0, 20);
  LqgSettings s;
  s.modes = 40;
  try {
    design_lqg(model, op, s, 1e-3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("controller.lqg.modes"), std::string::npos);
  }
  EXPECT_THROW(parse_lqg_outputs("theta,foo"), std::invalid_argument);
  EXPECT_THROW(parse_lqg_outputs("w_tip"), std::invalid_argument);
  EXPECT_EQ(parse_lqg_outputs("theta, w3_tip"), unsigned(LqgTheta | LqgW3Tip));
}

TEST(LqgController, NonFiniteInputHoldsTheLastCommand) {
  const Model model(paper_arm());
  const ChebyshevOperator<double> op(1.0, 20);
  LqgController<double> c(model, op);
  c.configure(LqgSettings{}, 1e-3);
  Measurement m;
  ReferenceSample r;
  r.r = 0.1;
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(20);
  LqgCommand last;
  for (int k = 0; k < 5; ++k) last = c.step(ControllerInput<double>{k * 1e-3, m, r, w, w, 0.0});
  EXPECT_EQ(last.fault, ControllerFault::Ok);
  m.w_tip = std::nan("");
  const LqgCommand bad = c.step(ControllerInput<double>{5e-3, m, r, w, w, 0.0});
  EXPECT_EQ(bad.fault, ControllerFault::NonFiniteInput);
  EXPECT_EQ(bad.tau, last.tau);
  EXPECT_EQ(bad.F_b, last.F_b);
}

// ---- the LQG in the closed loop (nonlinear plant, gravity on) and analyze vs simulation -----

namespace {
// the smooth start theta_r = 0.62 (1 - cos 0.9 pi t) on the reference at rest, Table 3 arm
SimulationConfig smooth_start_lqg(double T, double t_end) {
  SimulationConfig c;
  c.controller = ControllerKind::Lqg;
  c.loop_mode = LoopMode::Sampled;
  c.sampling_period = T;
  c.t_end = t_end;
  c.reference.offset = 0.62;
  c.reference.amplitude = -0.62;
  c.w_tip_hat0 = 0.0;
  return c;
}
struct LoopStats {
  double max_e_late = 0, max_w_late = 0, max_tau = 0, max_F = 0, max_beam_late = 0;
  int faults = 0;
};
LoopStats run_stats(const SimulationConfig& cfg, double t_late) {
  LoopStats s;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant& p) {
    s.max_tau = std::max(s.max_tau, std::abs(r.tau));
    s.max_F = std::max(s.max_F, std::abs(r.F_b));
    s.faults += r.controller_fault != 0;
    if (r.t >= t_late) {
      s.max_e_late = std::max(s.max_e_late, std::abs(r.theta - r.theta_r));
      s.max_w_late = std::max(s.max_w_late, std::abs(r.w_tip));
      s.max_beam_late = std::max(s.max_beam_late, p.w().cwiseAbs().maxCoeff());
    }
  });
  return s;
}
}  // namespace

TEST(LqgClosedLoop, LinearControllerIsTheStepWithoutFeedForward) {
  // lqg_linear_controller (used by analyze) reproduces LqgController::step with feedforward off
  // and gravity off, sample by sample, on an arbitrary measurement sequence.
  Parameters p = paper_arm();
  p.gravity = 0;
  const Model model(p);
  const ChebyshevOperator<double> op(1.0, 20);
  LqgSettings s;
  s.feedforward = false;
  s.tau_max = s.F_max = 0;  // the linear controller has no command limits
  for (int delay : {0, 1}) {
    s.delay = delay;
    LqgController<double> c(model, op);
    c.configure(s, 1e-3);
    const LinearController lc = lqg_linear_controller(c.design());
    Eigen::VectorXd xc = Eigen::VectorXd::Zero(lc.Ac.rows());
    const Eigen::VectorXd w = Eigen::VectorXd::Zero(20);
    double max_rel = 0;
    for (int k = 0; k < 200; ++k) {
      Measurement m;
      m.theta = 1e-2 * std::sin(0.1 * k);
      m.theta_d = 0.3 * std::cos(0.37 * k);
      m.w_tip = 1e-4 * std::sin(1.3 * k);
      m.w_tip_d = 1e-2 * std::cos(0.9 * k);
      m.w3_tip = 0.1 * std::sin(2.1 * k);
      Eigen::VectorXd y(5);
      y << m.theta, m.theta_d, m.w_tip, m.w_tip_d, m.w3_tip;
      const Eigen::VectorXd u = lc.Cc * xc + lc.Dc * y;
      xc = lc.Ac * xc + lc.Bc * y;
      const LqgCommand cmd = c.step(ControllerInput<double>{k * 1e-3, m, ReferenceSample{}, w, w, 0.0});
      max_rel = std::max({max_rel, std::abs(cmd.tau - u(0)) / (1 + std::abs(u(0))), std::abs(cmd.F_b - u(1)) / (1 + std::abs(u(1)))});
    }
    EXPECT_LT(max_rel, 1e-9) << "delay " << delay;
  }
}

TEST(LqgClosedLoop, AnalyzeAgreesWithTheNonlinearSimulation) {
  // analyze: the paper's sampled PDS at 1 ms on I_h = 0.01 is unstable, the LQG stable; the
  // nonlinear simulation (gravity on) diverges for the first and stays bounded for the second.
  SimulationConfig pds;
  pds.pds.continuous = false;
  pds.sampling_period = 1e-3;
  pds.t_end = 0.01;
  const LoopAnalysis ap = analyze_sampled_loop(pds);
  EXPECT_GT(ap.spectral_radius, 10.0);
  bool failed = false;
  double max_w = 0;
  try {
    run_closed_loop(pds, [&](const SampleRecord& r, const Plant&) { max_w = std::max(max_w, std::abs(r.w_tip)); });
  } catch (const std::exception&) {
    failed = true;
  }
  EXPECT_TRUE(failed || max_w > 0.1);

  // the stable direction on the arm with 0.5 % Kelvin-Voigt damping of mode 1 (the undamped
  // beam leaves unmodelled modes within 1e-6 of the unit circle, docs/lqg.md)
  SimulationConfig lqg = smooth_start_lqg(1e-3, 1.0);
  lqg.plant.kelvin_voigt = 2.2e-5;
  const LoopAnalysis al = analyze_sampled_loop(lqg);
  EXPECT_LT(al.spectral_radius, 1.0 - 1e-4);
  const LoopStats s = run_stats(lqg, 0.5);
  std::printf("LQG 1 ms smooth start, 1 s: max|e| %.3g rad, max|w(l)| %.3g m, max beam %.3g m after 0.5 s; max|tau| %.3g, max|F_b| %.3g\n",
              s.max_e_late, s.max_w_late, s.max_beam_late, s.max_tau, s.max_F);
  EXPECT_EQ(s.faults, 0);
  // measured (docs/lqg.md, second pass; damped arm): 5.3e-5 rad, 1.3e-6 m, 7.2e-6 m, 13.1 N m, 43.5 N;
  // bounds with margin
  EXPECT_LT(s.max_e_late, 4e-4);
  EXPECT_LT(s.max_w_late, 2e-5);
  EXPECT_LT(s.max_beam_late, 4e-5);
  EXPECT_LT(s.max_tau, 20);
  EXPECT_LT(s.max_F, 60);
}

TEST(LqgClosedLoop, PaperNominalScenarioWithCommandLimitsStaysBounded) {
  // theta(0) = 0 against theta_r(0) = 0.62 and the faulty initial estimate w_hat(l) = 0.10 m;
  // without limits the 1 ms loop leaves the small-deflection range within 0.1 s (docs/lqg.md),
  // with controller.lqg.tau_max = 100 N m, F_max = 400 N (the bounds) it settles.
  SimulationConfig cfg = smooth_start_lqg(1e-3, 1.0);
  cfg.reference.offset = 0;
  cfg.reference.amplitude = 0.62;
  cfg.w_tip_hat0 = 0.10;
  cfg.lqg.tau_max = 100;
  cfg.lqg.F_max = 400;
  const LoopStats s = run_stats(cfg, 0.8);
  std::printf("LQG 1 ms nominal, 1 s: max|e| %.3g rad, max|w(l)| %.3g m, max beam %.3g m after 0.8 s; max|tau| %.3g, max|F_b| %.3g\n",
              s.max_e_late, s.max_w_late, s.max_beam_late, s.max_tau, s.max_F);
  EXPECT_LE(s.max_tau, 100 + 1e-9);
  EXPECT_LE(s.max_F, 400 + 1e-9);
  // measured (second-pass defaults): on [0.8, 1] s max|e| 7.1e-4 rad, beam 3.0e-4 m; over 5 s
  // with noise (docs/lqg.md) mean abs(e) on [3, 5] s 7.5e-5 rad, beam 6.0e-5 m
  EXPECT_LT(s.max_e_late, 0.05);
  EXPECT_LT(s.max_beam_late, 2e-3);
}

namespace {
// the margin-oriented design of docs/lqg.md ("Second pass"): the default weights and filter plus
// a larger input-disturbance std on F_b (loop-transfer recovery at the F_b input) and a smaller
// F_b rate penalty
SimulationConfig margin_design(SimulationConfig c) {
  c.lqg.process_F = 16;
  c.lqg.r_F = 1e-5;
  return c;
}
void expect_margin_targets(const LoopAnalysis& a, double min_disk) {
  EXPECT_LT(a.spectral_radius, 1.0);
  EXPECT_GE(a.multiloop_disk_margin, min_disk);
  EXPECT_GE(a.delay_margin, 5e-4);
  ASSERT_EQ(a.ranges.size(), 4u);
  const double want_low[4] = {0.8, 0.9, 0.9, 0.7}, want_high[4] = {1.2, 1.1, 1.1, 3.0};
  for (int k = 0; k < 4; ++k) {
    EXPECT_LE(a.ranges[k].low, want_low[k]) << a.ranges[k].parameter;
    EXPECT_GE(a.ranges[k].high, want_high[k]) << a.ranges[k].parameter;
  }
  // the disk margins are ordered: full block <= multiloop (mu) <= each loop at a time
  EXPECT_LE(a.disk_margin, a.multiloop_disk_margin * (1 + 1e-9));
  EXPECT_LE(a.multiloop_disk_margin, std::min(a.loop_disk_margin[0], a.loop_disk_margin[1]) * (1 + 1e-9));
}
}  // namespace

TEST(LqgClosedLoop, LongMarginsOnTheDampedArm) {
  // analyze on the Table 3 arm with 0.5 % Kelvin-Voigt damping of mode 1 (plant.kelvin_voigt =
  // 2.2e-5 s, modelled by the design), docs/lqg.md "Second pass". The margin design meets every
  // issue-15 margin target (measured: multiloop 0.625, delay 943 us, M x0.10..6.6, EI
  // x0.76..1.86, rho_A x0.37..1.51, I_h x0.10..3.7); the default design all but the disk margin
  // (measured 0.406, the F_b loop near 5 Hz).
  SimulationConfig c = smooth_start_lqg(1e-3, 1.0);
  c.plant.kelvin_voigt = 2.2e-5;
  expect_margin_targets(analyze_sampled_loop(margin_design(c)), 0.5);
  expect_margin_targets(analyze_sampled_loop(c), 0.38);
  // the undamped paper beam: the aliased, nearly undamped modes leave microseconds of delay
  // margin (or none: strictly the loop is then at rho = 1 + 1e-6)
  const LoopAnalysis u = analyze_sampled_loop(smooth_start_lqg(1e-3, 1.0));
  EXPECT_LT(std::abs(u.spectral_radius - 1.0), 1e-5);
  EXPECT_LT(u.delay_margin, 1e-4);
  EXPECT_LT(u.multiloop_disk_margin, 0.3);
}

TEST(LqgClosedLoop, LongHubDisturbanceAndSensorNoise) {
  // a constant 2 N m hub disturbance from t = 0 on the smooth start: max abs(theta - theta_r) on
  // [1, 1.2] s below 1e-4 rad (issue 15); then the additive sensor noise (docs/sensors.md
  // defaults) stays bounded with small errors.
  SimulationConfig c = smooth_start_lqg(1e-3, 1.2);
  c.disturbance.d1 = 2;
  const LoopStats d = run_stats(c, 1.0);
  SimulationConfig n = smooth_start_lqg(1e-3, 1.0);
  n.sensors.additive = true;
  const LoopStats s = run_stats(n, 0.5);
  std::printf("LQG 1 ms: 2 N m disturbance max|e| on [1, 1.2] s %.3g rad; noise, after 0.5 s: max|e| %.3g, max|w(l)| %.3g, beam %.3g\n",
              d.max_e_late, s.max_e_late, s.max_w_late, s.max_beam_late);
  // measured: 2.39e-5 rad; with noise 1.54e-4 rad, 5.61e-5 m, 5.61e-5 m
  EXPECT_LT(d.max_e_late, 1e-4);
  EXPECT_EQ(s.faults, 0);
  EXPECT_LT(s.max_e_late, 1e-3);
  EXPECT_LT(s.max_w_late, 2e-4);
  EXPECT_LT(s.max_beam_late, 2e-4);
}
