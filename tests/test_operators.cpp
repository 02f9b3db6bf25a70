// Spatial operators against independent truth: the clamped beam's characteristic equation,
// exact polynomial calculus, and the static cantilever.
#include <gtest/gtest.h>

#include <cmath>

#include "analytic.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

using namespace flexarm;

namespace {
// Generalised eigenproblem EI S w = omega^2 diag(mu) w (hub locked). Eigenvalues of
// (EI S)^-1 diag(mu) are 1/omega^2: the low modes come out to full accuracy.
Eigen::VectorXcd clamped_spectrum(const SpatialOperator<double>& op, double rhoA, double EI, double M) {
  Eigen::VectorXd mu = op.mass_weights * rhoA;
  mu(op.dofs() - 1) += M;
  Eigen::MatrixXd A = (EI * op.stiffness).fullPivLu().solve(Eigen::MatrixXd(mu.asDiagonal()));
  Eigen::VectorXcd ev = eigenvalues(A);
  return ev;
}
std::vector<double> lowest_frequencies(const SpatialOperator<double>& op, double rhoA, double EI, double M, int k) {
  const Eigen::VectorXcd ev = clamped_spectrum(op, rhoA, EI, M);
  std::vector<double> om;
  for (int i = 0; i < ev.size(); ++i)
    if (ev(i).real() > 0) om.push_back(1.0 / std::sqrt(ev(i).real()));
  std::sort(om.begin(), om.end());
  om.resize(k);
  return om;
}
const double kRhoA = 2.34, kEI = 4.5e3, kL = 1.0;
}  // namespace

TEST(ChebyshevOperator, ClampedFrequenciesMatchCharacteristicEquation) {
  for (double mu : {0.0, 0.5, 2.0 / 2.34}) {
    const double M = mu * kRhoA * kL;
    const auto ref = truth::clamped_tip_mass_frequencies(kRhoA, kEI, kL, M, 4);
    ChebyshevOperator<double> op(kL, DiscretizationConfig{}.nodes);  // the default resolution
    const auto om = lowest_frequencies(op, kRhoA, kEI, M, 4);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(om[k] / ref[k], 1.0, 1e-8) << "mu=" << mu << " mode " << k + 1;
  }
}

TEST(ChebyshevOperator, TextbookRootsForNoTipMass) {
  const auto r = truth::clamped_tip_mass_roots(0.0, 4);
  const double book[4] = {1.87510407, 4.69409113, 7.85475744, 10.99554073};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(r[k], book[k], 1e-7);
}

TEST(SpatialOperators, ClampedSpectrumIsRealAndPositiveForAllSizes) {
  for (int n = 8; n <= 48; ++n) {
    for (int method = 0; method < 2; ++method) {
      SpatialOperator<double> op = method == 0 ? SpatialOperator<double>(ChebyshevOperator<double>(kL, n))
                                               : SpatialOperator<double>(FiniteDifferenceOperator<double>(kL, n));
      const Eigen::VectorXcd ev = clamped_spectrum(op, kRhoA, kEI, 2.0);
      for (int i = 0; i < ev.size(); ++i) {
        EXPECT_GT(ev(i).real(), 0.0) << method_name(op.method) << " N=" << n;
        EXPECT_LE(std::abs(ev(i).imag()), 1e-12 * std::abs(ev(i))) << method_name(op.method) << " N=" << n << " eigenvalue " << ev(i);
      }
    }
  }
}

TEST(FiniteDifferenceOperator, FrequenciesConvergeAtSecondOrder) {
  const double M = 2.0;
  const auto ref = truth::clamped_tip_mass_frequencies(kRhoA, kEI, kL, M, 4);
  std::vector<std::vector<double>> err;
  for (int n : {32, 64, 128}) {
    FiniteDifferenceOperator<double> op(kL, n);
    const auto om = lowest_frequencies(op, kRhoA, kEI, M, 4);
    std::vector<double> e;
    for (int k = 0; k < 4; ++k) e.push_back(std::abs(om[k] / ref[k] - 1));
    err.push_back(e);
  }
  for (int k = 0; k < 4; ++k) {
    for (int r = 0; r + 1 < 3; ++r) {
      const double order = std::log2(err[r][k] / err[r + 1][k]);
      EXPECT_NEAR(order, 2.0, 0.1) << "mode " << k + 1;
    }
  }
  EXPECT_LT(err[2][0], 3e-5);
}

TEST(ChebyshevOperator, ExactCalculusOnAdmissiblePolynomials) {
  // w = xi^2 (xi - a)(...) chosen to satisfy w(0) = w'(0) = 0 and w''(l) = 0:
  // w = xi^4 - 4 l xi^3 + 6 l^2 xi^2 (w'' = 12 (xi - l)^2 ... ) -> w''(l) = 0. Degree 4 <= N + 2.
  const double l = 1.3;
  ChebyshevOperator<double> op(l, 12);
  Eigen::VectorXd w(op.dofs());
  for (int j = 0; j < op.dofs(); ++j) {
    const double x = op.xi(j);
    w(j) = x * x * x * x - 4 * l * x * x * x + 6 * l * l * x * x;
  }
  for (int j = 0; j < op.nodes(); ++j) {
    const double x = op.xi_all(j);
    EXPECT_NEAR((op.D[1] * w)(j), 4 * x * x * x - 12 * l * x * x + 12 * l * l * x, 1e-9);
    EXPECT_NEAR((op.D[2] * w)(j), 12 * (x - l) * (x - l), 1e-8);
    EXPECT_NEAR((op.D[3] * w)(j), 24 * (x - l), 1e-7);
    EXPECT_NEAR((op.D[4] * w)(j), 24.0, 1e-5);
  }
  EXPECT_NEAR(op.tip_third_derivative(w), 0.0, 1e-7);
  EXPECT_NEAR(op.root_second_derivative(w), 12 * l * l, 1e-7);
  // quadrature: model rule exact to degree N-1, Clenshaw-Curtis to degree N
  Eigen::VectorXd f(op.nodes()), g(op.nodes());
  for (int j = 0; j < op.nodes(); ++j) {
    f(j) = std::pow(op.xi_all(j), 11);
    g(j) = std::pow(op.xi_all(j), 12);
  }
  EXPECT_NEAR(op.weights.dot(f), std::pow(l, 12) / 12, 1e-12 * std::pow(l, 12));
  EXPECT_NEAR(op.clenshaw_curtis_weights().dot(g), std::pow(l, 13) / 13, 1e-12 * std::pow(l, 13));
  EXPECT_EQ(op.weights(op.nodes() - 1), 0.0);
  for (int j = 1; j < op.nodes() - 1; ++j) EXPECT_GT(op.weights(j), 0.0);
}

TEST(SpatialOperators, StaticTipLoadMatchesCantilever) {
  // Hub locked, no gravity: EI S w = F e_N  ->  w(l) = F l^3 / (3 EI), w'''(l) = -F / EI.
  const double F = 37.0, l = 1.0;
  const double exact = F * l * l * l / (3 * kEI);
  auto tip = [&](const SpatialOperator<double>& op, double* w3) {
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(op.dofs());
    rhs(op.dofs() - 1) = F;
    const Eigen::VectorXd w = (kEI * op.stiffness).fullPivLu().solve(rhs);
    if (w3) *w3 = op.tip_third_derivative(w);
    return w(op.dofs() - 1);
  };
  // The cubic cantilever lies in the Chebyshev space: exact up to the round-off of cond(S).
  double w3 = 0;
  EXPECT_NEAR(tip(ChebyshevOperator<double>(l, 20), &w3) / exact, 1.0, 5e-9);  // cond(S) ~ N^8
  EXPECT_NEAR(w3 * kEI / F, -1.0, 1e-9);
  // FD: second order (the ghost-node clamp is O(h^2)); the consistent tip shear is exact.
  const double e32 = tip(FiniteDifferenceOperator<double>(l, 32), &w3) / exact - 1;
  EXPECT_NEAR(w3 * kEI / F, -1.0, 1e-9);
  const double e64 = tip(FiniteDifferenceOperator<double>(l, 64), nullptr) / exact - 1;
  EXPECT_LT(std::abs(e64), 2e-4);
  EXPECT_NEAR(std::log2(e32 / e64), 2.0, 0.05);
}

TEST(Modes, ClampedAndFreeHubColumnsMatchAnalyticCharacteristicEquations) {
  SimulationConfig cfg;  // paper's Table 3, Chebyshev at the default N
  const auto m = compute_modes(cfg, 4);
  const auto clamped = truth::clamped_tip_mass_frequencies(kRhoA, kEI, kL, 2.0, 4);
  const auto freehub = truth::free_hub_frequencies(kRhoA, kEI, kL, 2.0, 0.01, 4);
  ASSERT_EQ(m.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(m[k].clamped / clamped[k], 1.0, 1e-8) << "mode " << k + 1;
    EXPECT_NEAR(m[k].free_hub / freehub[k], 1.0, 1e-7) << "mode " << k + 1;
  }
  // a very heavy hub recovers the clamped beam
  const auto heavy = truth::free_hub_frequencies(kRhoA, kEI, kL, 2.0, 1e9, 2);
  EXPECT_NEAR(heavy[0] / clamped[0], 1.0, 1e-6);
}
