// DARE / Kalman solvers and the discrete LQG (control/riccati.hpp, control/lqg.hpp, docs/lqg.md).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "flexarm/beam/linear_arm.hpp"
#include "flexarm/control/lqg.hpp"
#include "flexarm/control/riccati.hpp"
#include "flexarm/loop/closed_loop.hpp"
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
    // the modal reduction is exact on the kept modes: Ad's eigenvalues are e^{+-i omega T}
    const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(d.Ad, false).eigenvalues();
    for (int k = 0; k < ev.size(); ++k) EXPECT_NEAR(std::abs(ev(k)), 1.0, 1e-8);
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
