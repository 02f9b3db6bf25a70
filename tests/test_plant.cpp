// The plant against conservation laws, a second method, and its own reduced form.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "flexarm/plant/plant.hpp"
#include "test_support.hpp"

using namespace flexarm;

using test_support::tight;

// Free motion under gravity from rest: E = T + V conserved (docs/model-interpretation.md R1).
TEST(Plant, EnergyConservedInFreeMotionWithGravity) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg;
    set_config_value(cfg, "discretization.method", method);
    cfg.discretization.nodes = std::string(method) == "fd" ? 32 : 20;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg), tight());
    const auto [max_dev, max_kin] = test_support::free_motion_energy_drift(plant, 1000, 1e-3);
    std::printf("[%s] |E - E0|max = %.3e J, max kinetic = %.3f J, ratio %.2e, theta(1) = %.6f, steps %ld\n", method,
                max_dev, max_kin, max_dev / max_kin, plant.theta(), plant.stats().steps);
    EXPECT_GT(max_kin, 1.0);  // the arm really fell
    EXPECT_LE(max_dev, 1e-6 * max_kin) << method;
  }
}

using test_support::SmoothInputs;

// Both inputs driven: E(t1) - E(t0) = Int (tau thd + F_b (l thd + w_t(l))) dt (docs/model-interpretation.md R1).
TEST(Plant, PowerBalanceWithBothInputsDriven) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg;
    set_config_value(cfg, "discretization.method", method);
    cfg.discretization.nodes = std::string(method) == "fd" ? 32 : 20;
    const Model model(cfg.plant);
    IntegratorSettings s = tight();
    s.rtol = 1e-10;  // BDF2 damps the unresolved hub-root rattle: keep that dissipation below 1e-7
    s.atol = 1e-12;
    Plant plant(model, make_operator(cfg), s);
    SmoothInputs law(0.5, 3.0, 7.0, 2.0, 11.0);
    plant.set_feedback(&law);
    plant.set_state(0.0, 0.1, 0.0);
    const double E0 = plant.energy();
    // composite Simpson rule on the sampled input power (h = 1e-4 s over 0.25 s)
    const int K = 2500;
    const double h = 1e-4;
    double work = plant.input_power();
    for (int k = 1; k <= K; ++k) {
      plant.advance(h);
      work += (k == K ? 1.0 : (k % 2 ? 4.0 : 2.0)) * plant.input_power();
    }
    work *= h / 3.0;
    const double dE = plant.energy() - E0;
    std::printf("[%s] dE = %.9e J, work = %.9e J, rel %.2e\n", method, dE, work, std::abs(dE - work) / std::abs(work));
    EXPECT_GT(std::abs(work), 0.1);
    EXPECT_NEAR(dE, work, 1e-6 * std::abs(work)) << method;
  }
}

// Second method: Chebyshev (spectral) and FD (second order) agree on theta(t) and w(l, t),
// and the FD error falls by 4x per halving of h.
TEST(Plant, ChebyshevAndFiniteDifferencesAgreeAsFdIsRefined) {
  auto run = [](const char* method, int nodes, std::vector<double>& th, std::vector<double>& wl) {
    SimulationConfig cfg;
    set_config_value(cfg, "discretization.method", method);
    cfg.discretization.nodes = nodes;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg), tight());
    SmoothInputs law(0.5, 3.0, 7.0, 2.0, 11.0);
    plant.set_feedback(&law);
    plant.set_state(0.0, 0.2, 0.0);
    for (int k = 0; k < 25; ++k) {
      plant.advance(1e-2);
      th.push_back(plant.theta());
      wl.push_back(plant.w_tip());
    }
  };
  std::vector<double> th_ref, wl_ref;
  run("chebyshev", 20, th_ref, wl_ref);
  double wscale = 0;
  for (double v : wl_ref) wscale = std::max(wscale, std::abs(v));
  ASSERT_GT(wscale, 1e-4);
  std::vector<double> eth, ew;
  for (int n : {32, 64, 128}) {
    std::vector<double> th, wl;
    run("fd", n, th, wl);
    double a = 0, b = 0;
    for (std::size_t i = 0; i < th.size(); ++i) {
      a = std::max(a, std::abs(th[i] - th_ref[i]));
      b = std::max(b, std::abs(wl[i] - wl_ref[i]));
    }
    eth.push_back(a);
    ew.push_back(b / wscale);
    std::printf("FD N=%d: max|theta - theta_cheb| = %.3e rad, max|w(l) - w_cheb(l)| / max|w| = %.3e\n", n, a, b / wscale);
  }
  // observed order over the two refinements (phase errors of the oscillating tip make single
  // refinements erratic; over a factor 4 in h the second order shows)
  const double order_th = std::log2(eth[0] / eth[2]) / 2, order_w = std::log2(ew[0] / ew[2]) / 2;
  std::printf("FD observed order: theta %.2f, w(l) %.2f\n", order_th, order_w);
  EXPECT_GT(order_th, 1.6);
  EXPECT_GT(order_w, 1.6);
  EXPECT_LT(order_th, 2.6);
  EXPECT_LT(order_w, 2.6);
  EXPECT_LT(ew[2], 3e-2);
  EXPECT_LT(eth[2], 2e-5);
}
