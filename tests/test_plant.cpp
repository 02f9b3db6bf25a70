// The plant against conservation laws, a second method, and its own reduced form.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "flexarm/plant/plant.hpp"

using namespace flexarm;

namespace {
IntegratorSettings tight() {
  IntegratorSettings s;
  s.rtol = 1e-8;
  s.atol = 1e-10;
  return s;
}
}  // namespace

// Free motion under gravity from rest: E = T + V conserved (notes section 1).
TEST(Plant, EnergyConservedInFreeMotionWithGravity) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg;
    cfg.discretization.method = method;
    cfg.discretization.nodes = std::string(method) == "fd" ? 32 : 20;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg), tight());
    plant.set_state(0.0, 0.0, 0.0);
    plant.set_inputs({});
    const double E0 = plant.energy();
    double max_dev = 0, max_kin = 0;
    for (int k = 0; k < 1000; ++k) {
      plant.advance(1e-3);
      max_dev = std::max(max_dev, std::abs(plant.energy() - E0));
      max_kin = std::max(max_kin, plant.kinetic_energy());
    }
    std::printf("[%s] |E - E0|max = %.3e J, max kinetic = %.3f J, ratio %.2e, theta(1) = %.6f, steps %ld\n", method,
                max_dev, max_kin, max_dev / max_kin, plant.theta(), plant.stats().steps);
    EXPECT_GT(max_kin, 1.0);  // the arm really fell
    EXPECT_LE(max_dev, 1e-6 * max_kin) << method;
  }
}

// Both inputs driven: E(t1) - E(t0) = Int (tau thd + F_b (l thd + w_t(l))) dt.
TEST(Plant, PowerBalanceWithBothInputsDriven) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg;
    cfg.discretization.method = method;
    cfg.discretization.nodes = std::string(method) == "fd" ? 32 : 20;
    cfg.plant.gravity = 9.81;
    const Model model(cfg.plant);
    IntegratorSettings s = tight();
    s.rtol = 1e-10;
    s.atol = 1e-12;
    Plant plant(model, make_operator(cfg), s);
    plant.set_state(0.0, 0.1, 0.0);
    const double E0 = plant.energy();
    double work = 0, p_prev = 0;
    const double T = 1e-4;
    // smooth inputs, applied as a fine zero-order hold; the input power is integrated with
    // the trapezoid rule on the held input (exact hold, trapezoid on the velocities).
    for (int k = 0; k < 5000; ++k) {
      const double t = k * T;
      ArmInputs<double> u;
      u.tau = 3.0 * std::sin(7.0 * t);
      u.F_b = 2.0 * std::cos(11.0 * t);
      plant.set_inputs(u);
      p_prev = plant.input_power();
      plant.advance(T);
      work += 0.5 * T * (p_prev + plant.input_power());
    }
    const double dE = plant.energy() - E0;
    std::printf("[%s] dE = %.9e J, work = %.9e J, rel %.2e\n", method, dE, work, std::abs(dE - work) / std::abs(work));
    EXPECT_GT(std::abs(work), 0.1);
    EXPECT_NEAR(dE, work, 1e-6 * std::abs(work)) << method;
  }
}
