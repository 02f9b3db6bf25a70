// Compile-time-sized and dynamic-sized instantiations agree; references and their derivatives.
#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/beam/beam_dynamics.hpp"
#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

using namespace flexarm;

TEST(Templates, FixedAndDynamicSizesGiveIdenticalResults) {
  const Model model;
  const ChebyshevOperator<double, 12> fixed(1.0);
  const ChebyshevOperator<double> dyn(1.0, 12);
  EXPECT_EQ((fixed.stiffness - dyn.stiffness).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((fixed.weights - dyn.weights).cwiseAbs().maxCoeff(), 0.0);
  BeamDynamics<double, 12> bf(model, fixed);
  BeamDynamics<double> bd(model, dyn);
  Eigen::Matrix<double, 12, 1> w, v, vdf = Eigen::Matrix<double, 12, 1>::Zero();
  for (int j = 0; j < 12; ++j) {
    w(j) = 1e-3 * std::sin(0.7 * j + 0.1) * fixed.xi(j) * fixed.xi(j);
    v(j) = 2e-2 * std::cos(1.1 * j);
  }
  const Eigen::VectorXd wd = w, vv = v;
  Eigen::VectorXd vdd(12);
  ArmInputs<double> u;
  u.tau = 3.0;
  u.F_b = -1.5;
  u.d1 = 0.1;
  u.d2 = 0.05;
  double thf = 0, thd = 0;
  bf.accelerations(0.3, 0.7, w, v, u, thf, vdf);
  bd.accelerations(0.3, 0.7, wd, vv, u, thd, vdd);
  // same operations, possibly different vectorised summation order: agree to round-off
  EXPECT_NEAR(thf, thd, 1e-11 * std::abs(thd));  // thdd cancels large elastic terms over det ~ I_h
  EXPECT_LE((vdf - vdd).cwiseAbs().maxCoeff(), 1e-11 * vdd.cwiseAbs().maxCoeff());
  const auto rf = reduced_form(bf, 0.3, 0.7, w, v);
  const auto rd = reduced_form(bd, 0.3, 0.7, wd, vv);
  EXPECT_LE((rf.h - rd.h).cwiseAbs().maxCoeff(), 1e-11 * rd.h.cwiseAbs().maxCoeff());
}

TEST(Templates, FloatScalarInstantiationWorks) {
  const ChebyshevOperator<float, 8> op(1.0);
  const FiniteDifferenceOperator<float> fd(1.0, 16);
  Eigen::Matrix<float, 8, 1> w;
  for (int j = 0; j < 8; ++j) w(j) = op.xi(j) * op.xi(j) * (3.0f - op.xi(j));  // cantilever shape, w''(l) != 0 off-basis
  EXPECT_TRUE(std::isfinite(op.tip_third_derivative(w)));
  EXPECT_NEAR(op.weights.sum(), 1.0f, 1e-5f);
  EXPECT_NEAR(fd.weights.sum(), 1.0f, 1e-5f);
}

TEST(Reference, CosineDerivativesAreAnalytic) {
  const Reference r = Reference::cosine(0.62, 0.9 * M_PI);
  for (double t : {0.0, 0.3, 1.7}) {
    const auto s = r.evaluate(t);
    EXPECT_DOUBLE_EQ(s.r, 0.62 * std::cos(0.9 * M_PI * t));
    const double h = 1e-5;
    EXPECT_NEAR(s.rd, (r.evaluate(t + h).r - r.evaluate(t - h).r) / (2 * h), 1e-8);
    EXPECT_NEAR(s.rdd, (r.evaluate(t + h).rd - r.evaluate(t - h).rd) / (2 * h), 1e-7);
  }
}

TEST(Reference, QuinticMoveHasRestToRestBoundaryConditions) {
  const Reference r = Reference::quintic(0.1, 0.9, 0.5, 2.0);
  EXPECT_DOUBLE_EQ(r.evaluate(0.0).r, 0.1);
  EXPECT_DOUBLE_EQ(r.evaluate(0.5).r, 0.1);
  EXPECT_NEAR(r.evaluate(2.5).r, 0.9, 1e-15);
  EXPECT_DOUBLE_EQ(r.evaluate(9.0).r, 0.9);
  EXPECT_NEAR(r.evaluate(1.5).r, 0.5, 1e-15);  // symmetric midpoint
  for (double t : {0.5, 2.5}) {
    EXPECT_NEAR(r.evaluate(t).rd, 0.0, 1e-12);
    EXPECT_NEAR(r.evaluate(t).rdd, 0.0, 1e-12);
  }
  for (double t : {0.8, 1.3, 2.2}) {
    const double h = 1e-5;
    EXPECT_NEAR(r.evaluate(t).rd, (r.evaluate(t + h).r - r.evaluate(t - h).r) / (2 * h), 1e-8);
    EXPECT_NEAR(r.evaluate(t).rdd, (r.evaluate(t + h).rd - r.evaluate(t - h).rd) / (2 * h), 1e-6);
  }
  // peak velocity of a quintic: 15/8 * distance / duration at the midpoint
  EXPECT_NEAR(r.evaluate(1.5).rd, 15.0 / 8.0 * 0.8 / 2.0, 1e-12);
  EXPECT_THROW(Reference::quintic(0, 1, 0, 0.0), std::invalid_argument);
}

TEST(Model, RejectsNonPhysicalParametersNamingThem) {
  auto expect_named = [](Parameters p, const char* key) {
    try {
      Model m(p);
      ADD_FAILURE() << "no error for " << key;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  Parameters p;
  p.length = 0;
  expect_named(p, "plant.length");
  p = Parameters{};
  p.EI = -1;
  expect_named(p, "plant.EI");
  p = Parameters{};
  p.rho_A = std::nan("");
  expect_named(p, "plant.rho_A");
  p = Parameters{};
  p.hub_inertia = 0;
  expect_named(p, "plant.hub_inertia");
  p = Parameters{};
  p.tip_mass = 0;
  expect_named(p, "plant.tip_mass");
  p = Parameters{};
  p.gravity = -9.81;
  expect_named(p, "plant.gravity");
  EXPECT_NO_THROW(Model(Parameters{}, true));
  const Model def;
  EXPECT_DOUBLE_EQ(def.rho_A(), 2.34);
  EXPECT_DOUBLE_EQ(def.EI(), 4.5e3);
  EXPECT_DOUBLE_EQ(def.length(), 1.0);
  EXPECT_DOUBLE_EQ(def.tip_mass(), 2.0);
  EXPECT_DOUBLE_EQ(def.hub_inertia(), 0.01);
  EXPECT_DOUBLE_EQ(def.gravity(), 9.81);
}
