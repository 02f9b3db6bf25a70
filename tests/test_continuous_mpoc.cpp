// The plant's Newton-matrix solver with auxiliary states (numerics/pair_elimination.hpp: the
// observer's position/rate pairs eliminated like the plant's, other auxiliary states kept) against
// a full LU of the same matrix, and the continuous MPOC loop (loop.mode continuous: plant, PDE
// observer and adapted parameters in one IDA system) that uses it against the same run at a 100x
// tighter tolerance (docs/performance.md, "Continuous MPOC loop: what sets IDA's step").
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/numerics/pair_elimination.hpp"

using namespace flexarm;

namespace {

struct Trace {
  std::vector<double> theta, w_tip, w_tip_hat, s_hat_M;
};

Trace run(double rtol, double atol) {
  // (see the test below)
  SimulationConfig cfg;
  cfg.controller = ControllerKind::Mpoc;
  cfg.loop_mode = LoopMode::Continuous;  // the PDE observer (default) with the faulty 0.1 m estimate
  cfg.discretization.nodes = 12;
  cfg.t_end = 0.02;  // the start-up transient: the 0.62 rad tracking error at t = 0
  cfg.mpoc.settings.adaptation.enabled = true;  // four auxiliary states that are not position/rate pairs
  cfg.integrator.rtol = rtol;
  cfg.integrator.atol = atol;
  cfg.integrator.max_steps = 10000000;
  Trace tr;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
    tr.theta.push_back(r.theta);
    tr.w_tip.push_back(r.w_tip);
    tr.w_tip_hat.push_back(r.w_tip_hat);
    tr.s_hat_M.push_back(r.s_hat_M);
  });
  return tr;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

// A Newton matrix of the continuous MPOC layout: n1 = 6 plant pairs, then 4 observer positions
// with their 4 rates (kinematic rows cj e_k - e_j), 3 other auxiliary states, and one decoy row
// that looks kinematic but has a third entry (it must stay unpaired). Truth: Eigen's full-pivoting LU.
TEST(PairElimination, AgreesWithAFullLuOnTheContinuousMpocLayout) {
  const int n1 = 6, nobs = 4, nother = 3, size = 2 * n1 + 2 * nobs + nother + 1;
  const double cj = 3.7e4;
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(size, size);
  for (int i = 0; i < size; ++i)  // dynamic rows: dense, diagonally dominant in the rate/other column
    for (int c = 0; c < size; ++c) J(i, c) = u(gen);
  auto kinematic = [&](int k, int j) {
    J.row(k).setZero();
    J(k, k) = cj;
    J(k, j) = -1;
  };
  for (int i = 0; i < n1; ++i) kinematic(i, n1 + i);
  const int a0 = 2 * n1;
  for (int i = 0; i < nobs; ++i) kinematic(a0 + i, a0 + nobs + i);
  const int decoy = size - 1;
  kinematic(decoy, a0 + 2 * nobs);
  J(decoy, 0) = 0.5;  // not purely kinematic
  for (int i = 0; i < size; ++i) J(i, i) += (J(i, i) == cj ? 0.0 : 50.0 * cj / 1e3);
  const Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(size, [&]() { return u(gen); });
  const Eigen::VectorXd x_ref = J.fullPivLu().solve(b);
  PairElimination pe;
  pe.setup(J, n1);
  Eigen::VectorXd x(size);
  pe.solve(b, x);
  EXPECT_EQ(pe.pairs(), n1 + nobs);
  EXPECT_EQ(pe.reduced_size(), size - n1 - nobs);
  EXPECT_LT((x - x_ref).norm(), 1e-12 * x_ref.norm()) << "residual " << (J * x - b).norm();
  // the plant alone (no auxiliary states): the fixed (N+1)-system
  const Eigen::MatrixXd Jp = J.topLeftCorner(2 * n1, 2 * n1);
  const Eigen::VectorXd bp = b.head(2 * n1);
  pe.setup(Jp, n1);
  Eigen::VectorXd xp(2 * n1);
  pe.solve(bp, xp);
  EXPECT_EQ(pe.reduced_size(), n1);
  EXPECT_LT((xp - Jp.fullPivLu().solve(bp)).norm(), 1e-12 * xp.norm());
}

// The loop at rtol 1e-9 against rtol 1e-11 (atol 100x below each) over the 20 samples of the
// start-up: within 1e-4 in theta [rad], w(l) and w_hat(l) [m] and s_hat_M [kg]. Measured 17 Dec
// (N = 12, 50 ms, against rtol 1e-12): rtol 1e-8 / 1e-9 / 1e-10 off by 8.9e-5 / 1.6e-5 / 8.4e-7
// rad in theta, 1.6e-4 / 4.6e-5 / 1.9e-6 m in w(l): the sequence converges, and the old full-LU
// solver at rtol 1e-11 agreed with this one to 3.4e-8 rad. A wrongly assembled Newton solve makes
// IDA fail or drift far beyond the bound.
TEST(ContinuousMpocLoop, ObserverAndAdaptationConvergeWithTheTolerance) {
  const Trace ref = run(1e-11, 1e-13);
  const Trace def = run(1e-9, 1e-11);
  ASSERT_EQ(ref.theta.size(), def.theta.size());
  ASSERT_GE(ref.theta.size(), 20u);
  const double e_th = max_diff(ref.theta, def.theta), e_w = max_diff(ref.w_tip, def.w_tip);
  const double e_wh = max_diff(ref.w_tip_hat, def.w_tip_hat), e_s = max_diff(ref.s_hat_M, def.s_hat_M);
  std::printf("continuous MPOC, N = 12, 20 ms, rtol 1e-9 vs 1e-11: theta %.3g rad, w(l) %.3g m, w_hat(l) %.3g m, "
              "s_hat_M %.3g kg\n",
              e_th, e_w, e_wh, e_s);
  EXPECT_LT(e_th, 1e-4);
  EXPECT_LT(e_w, 1e-4);
  EXPECT_LT(e_wh, 1e-4);
  EXPECT_LT(e_s, 1e-4);
  // the adaptation moved (the four non-paired unknowns are exercised)
  EXPECT_GT(std::abs(ref.s_hat_M.back() - ref.s_hat_M.front()), 1e-6);
}
