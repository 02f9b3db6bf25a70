// The reduced two-degree-of-freedom form (docs/model-interpretation.md R3) against the plant's own dynamics.
#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/plant/plant.hpp"
#include "test_support.hpp"

using namespace flexarm;


TEST(ReducedModel, EqualsPlantAccelerationsOnPlantStates) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg;
    set_config_value(cfg, "discretization.method", method);
    cfg.discretization.nodes = std::string(method) == "fd" ? 24 : 20;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg));
    test_support::SmoothInputs law(1.0, 4.0, 9.0, -3.0, 13.0);
    plant.set_feedback(&law);
    plant.set_state(0.0, 0.3, 0.0);
    int checked = 0;
    for (int k = 1; k <= 40; ++k) {
      plant.advance(5e-3);
      const ArmInputs<double> u = plant.current_inputs();
      const auto rf = reduced_form(plant.beam(), plant.theta(), plant.theta_d(), plant.w(), plant.w_t());
      const Eigen::Vector2d qdd = rf.accelerations(u.tau, u.F_b);
      double thdd = 0;
      Eigen::VectorXd vd(plant.dofs());
      plant.beam().accelerations(plant.theta(), plant.theta_d(), plant.w(), plant.w_t(), u, thdd, vd);
      const double wtt = vd(plant.dofs() - 1);
      ASSERT_GT(std::abs(plant.w_tip()), 1e-6);  // a deflected, moving beam
      EXPECT_NEAR(qdd(0), thdd, 1e-9 * std::abs(thdd) + 1e-12) << method << " t=" << plant.time();
      EXPECT_NEAR(qdd(1), wtt, 1e-9 * std::abs(wtt) + 1e-12) << method << " t=" << plant.time();
      ++checked;
    }
    EXPECT_EQ(checked, 40);
  }
}

TEST(ReducedModel, DeterminantIsHubInertiaPlusDeflectionInertia) {
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  BeamDynamics<double> beam(model, op);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(op.dofs()), v = w;
  auto rf = reduced_form(beam, 0.2, 0.0, w, v);
  // at w = 0 the torque-to-acceleration gain is exactly 1 / I_h (docs/model-interpretation.md R7)
  const Eigen::Matrix2d gamma = rf.M.inverse() * rf.B;
  EXPECT_NEAR(gamma(0, 0), 1.0 / model.hub_inertia(), 1e-9);
  EXPECT_NEAR(gamma(0, 1), 0.0, 1e-9);
  EXPECT_NEAR(rf.M.determinant(), model.hub_inertia(), 1e-14);
}

TEST(ReducedModel, ConsistentBoundaryValuesMatchDifferentiation) {
  // Chebyshev: the consistent w'''(l), w''(0) are the derivatives of the reconstruction;
  // the hub term sum_{j<N} xi_j (S w)_j equals l w'''(l) + w''(0) (int xi w'''' by parts).
  SimulationConfig cfg;
  const auto op = make_operator(cfg);
  Eigen::VectorXd w(op.dofs());
  for (int j = 0; j < op.dofs(); ++j) w(j) = std::sin(1.3 * op.xi(j)) * op.xi(j) * op.xi(j) + 0.2 * std::pow(op.xi(j), 3);
  const Eigen::VectorXd d3 = op.D[3] * w, d2 = op.D[2] * w;
  EXPECT_NEAR(op.tip_third_derivative(w), d3(op.nodes() - 1), 1e-8 * std::abs(d3(op.nodes() - 1)) + 1e-8);
  EXPECT_NEAR(op.root_second_derivative(w), d2(0), 1e-8 * std::abs(d2(0)) + 1e-8);
  double hub = 0;
  for (int j = 0; j + 1 < op.dofs(); ++j) hub += op.xi(j) * op.stiffness.row(j).dot(w);
  EXPECT_NEAR(hub, op.length * d3(op.nodes() - 1) + d2(0), 1e-7);
}
