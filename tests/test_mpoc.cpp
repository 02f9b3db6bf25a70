// MPOC (include/flexarm/control/mpoc.hpp): the law against the paper's literal 2x2 system, the
// Lyapunov identity (instantaneous and along a continuous closed-loop run), the boundary layer,
// the projection of Lemma 1, fault handling, and the nominal closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/mpoc.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/continuous_mpoc.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

using namespace flexarm;

namespace {

// A deflected, moving beam state (first two clamped-beam-like shapes) that is not at rest.
struct State {
  double theta = 0.3, thd = 0.7;
  Eigen::VectorXd w, v;
};
State some_state(const SpatialOperator<double>& op, double a = 1.0) {
  State s;
  const Eigen::ArrayXd x = op.xi.array() / op.length;
  s.w = (a * (0.02 * x.square() * (3 - x) - 0.004 * x.square() * (1 - x) * (2 - x))).matrix();
  s.v = (a * (-0.3 * x.square() * (3 - x) + 0.05 * x.cube())).matrix();
  return s;
}

MpocSettings settings_without_layer() {
  MpocSettings s;
  s.zeta1 = s.zeta2 = 0;
  s.regularization = Regularization::Saturation;  // zeta = 0: the exact law
  return s;
}

// Everything needed to check the law from the outside: V of (85)-(87) and the state derivative.
struct MpocRig {
  Model model;
  SpatialOperator<double> op;
  BeamDynamics<double> beam;
  MpocController<double> ctl;
  MpocRig(const SpatialOperator<double>& o, const MpocSettings& s) : model(), op(o), beam(model, op), ctl(model, op) {
    ctl.configure(s, 1e-3);
  }
  MpocOutput eval(double t, const State& x, const Reference& ref) {
    return ctl.evaluate(x.theta, x.thd, x.w, x.v, 0.0, ref.evaluate(t), ctl.nominal());
  }
};

}  // namespace

// The closed form gamma u = rho solves the paper's (99)-(100) with the corrected row 2 (docs/model-interpretation.md R4):
// built here literally from the reduced form of the beam (an independent evaluation path).
TEST(MpocLaw, SolvesTheCorrectedTwoByTwoSystem) {
  for (int method = 0; method < 2; ++method) {
    const SpatialOperator<double> op = method == 0 ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 16))
                                                   : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 40));
    MpocSettings s = settings_without_layer();
    s.d_tau_bound = 3.0;
    s.d_F_bound = 1.5;
    MpocRig rig(op, s);
    const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
    for (double a : {1.0, -0.5, 2.0}) {
      const State x = some_state(op, a);
      const ReferenceSample r = ref.evaluate(0.4);
      const MpocOutput o = rig.eval(0.4, x, ref);
      const ReducedForm<double> rf = reduced_form(rig.beam, x.theta, x.thd, x.w, x.v);
      const Eigen::Matrix2d Minv = rf.M.inverse(), gamma = Minv * rf.B;
      const Eigen::Vector2d v0 = -Minv * rf.h;
      const double lt = s.lambda_theta, lw = s.lambda_omega, cf = s.c_f, s1 = rig.model.s1();
      const int n = op.dofs();
      const double e1 = (x.thd - r.rd) + lt * (x.theta - r.r), e2 = x.v(n - 1) + lw * x.w(n - 1);
      const double v1 = v0(0) - r.rdd + lt * (x.thd - r.rd), v2 = v0(1) + lw * x.v(n - 1);
      double Iww = 0, Ixi = 0;
      for (int j = 0; j < n - 1; ++j) {
        Iww += op.mass_weights(j) * x.w(j) * x.v(j);
        Ixi += op.mass_weights(j) * op.xi(j) * x.v(j);
      }
      const double w3 = op.tip_third_derivative(x.w);
      const double xi0 = e2 * v2 + cf * (x.thd * x.thd * Iww - v0(0) * Ixi - s1 * w3 * x.v(n - 1));
      Eigen::Matrix2d Mcal;
      Mcal << e1 * gamma(0, 0), e1 * gamma(0, 1), e2 * gamma(1, 0) - cf * gamma(0, 0) * Ixi,
          e2 * gamma(1, 1) - cf * gamma(0, 1) * Ixi;
      const double d1sq = std::pow(s.c_delta1, 2) * std::abs(e1 * v1), d2sq = std::pow(s.c_delta2, 2) * std::abs(xi0);
      const double xid1 = std::abs(e1) * (std::abs(gamma(0, 0)) * s.d_tau_bound + std::abs(gamma(0, 1)) * s.d_F_bound);
      const double xid2 = std::abs(Mcal(1, 0)) * s.d_tau_bound + std::abs(Mcal(1, 1)) * s.d_F_bound;
      const Eigen::Vector2d kappa(-d1sq - e1 * v1 - xid1, -d2sq - xi0 - xid2);
      const Eigen::Vector2d u(o.tau, o.F_b);
      const Eigen::Vector2d res = Mcal * u - kappa;
      EXPECT_LT(res.norm(), 1e-9 * (kappa.norm() + (Mcal * u).norm())) << method_name(op.method) << " a=" << a;
      EXPECT_NEAR(o.e1, e1, 1e-12);
      EXPECT_NEAR(o.e2, e2, 1e-12);
      EXPECT_NEAR(o.xi0, xi0, 1e-9 * std::abs(xi0));
      EXPECT_NEAR(o.delta1 * o.delta1, d1sq, 1e-9 * d1sq);
      // gamma12 = 0 identically for this model (docs/mpoc.md): the hub row does not see F_b
      EXPECT_LT(std::abs(gamma(0, 1)), 1e-12 * std::abs(gamma(0, 0)));
      // the determinant of (99) is e1 e2 det(gamma): singular at e1 = 0 or e2 = 0 (Remark 13)
      EXPECT_NEAR(Mcal.determinant(), e1 * e2 * gamma.determinant(), 1e-9 * std::abs(e1 * e2 * gamma.determinant()));
    }
  }
}

// dV/dt = -delta1^2 - delta2^2 at an instant: V evaluated along the plant's own state derivative
// with the law's command (central difference in time), exact state, both e_i outside any layer.
TEST(MpocLaw, InstantaneousLyapunovDerivative) {
  for (double cf : {0.05, 0.0}) {
    MpocSettings s = settings_without_layer();
    s.c_f = cf;
    const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 16);
    MpocRig rig(op, s);
    const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
    const double t = 0.4;
    const State x = some_state(op);
    const MpocOutput o = rig.eval(t, x, ref);
    ArmInputs<double> u;
    u.tau = o.tau;
    u.F_b = o.F_b;
    double thdd = 0;
    Eigen::VectorXd vd(op.dofs());
    rig.beam.accelerations(x.theta, x.thd, x.w, x.v, u, thdd, vd);
    auto V_at = [&](double eps) {
      State y = x;
      y.theta += eps * x.thd;
      y.thd += eps * thdd;
      y.w += eps * x.v;
      y.v += eps * vd;
      return rig.eval(t + eps, y, ref).V;
    };
    const double h = 1e-6;
    const double dV = (V_at(h) - V_at(-h)) / (2 * h);
    const double expect = -o.delta1 * o.delta1 - o.delta2 * o.delta2;
    EXPECT_NEAR(dV, expect, 1e-4 * std::abs(expect)) << "c_f = " << cf;
    if (cf == 0.0) {
      EXPECT_DOUBLE_EQ(o.V, 0.5 * o.e1 * o.e1 + 0.5 * o.e2 * o.e2);  // Remark 14
    }
  }
}

// Along a closed-loop run (continuous mode: the law inside the plant residual, exact-state
// feedback, no disturbance), started from a deflected, moving beam so that both e_i are away
// from zero: the finite-difference dV/dt equals -delta1^2 - delta2^2 while |e_i| > zeta_i.
TEST(MpocLoop, LyapunovIdentityAlongContinuousRun) {
  const Model model;
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 16);
  IntegratorSettings is;
  is.rtol = 1e-10;
  is.atol = 1e-12;
  Plant plant(model, op, is);
  MpocSettings s;
  s.zeta1 = s.zeta2 = 0.02;
  MpocController<double> ctl(model, op);
  ctl.configure(s, 1e-3);
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  ContinuousMpoc law(ctl, nullptr, ref, plant, ActuatorPath{});
  plant.set_feedback(&law);
  const State x = some_state(op);
  plant.set_state(0.0, x.theta, x.thd, x.w, x.v);
  std::vector<MpocOutput> out;
  std::vector<double> t;
  // the reaching phase is fast (|de2/dt| ~ c_delta2^2 |v2| ~ 1e4 m/s^2): sample it finely
  const double h = 1e-7;
  out.push_back(law.evaluate(0.0, plant.state()));
  t.push_back(0.0);
  for (int k = 0; k < 150; ++k) {
    plant.advance(h);
    out.push_back(law.evaluate(plant.time(), plant.state()));
    t.push_back(plant.time());
  }
  int checked = 0;
  double worst = 0;
  for (std::size_t k = 1; k + 1 < out.size(); ++k) {
    bool outside = true;
    for (std::size_t i = k - 1; i <= k + 1; ++i) outside = outside && std::abs(out[i].e1) > 0.02 && std::abs(out[i].e2) > 0.02;
    if (!outside) continue;
    const double dV = (out[k + 1].V - out[k - 1].V) / (t[k + 1] - t[k - 1]);
    const double expect = -(out[k].delta1 * out[k].delta1 + out[k].delta2 * out[k].delta2);
    worst = std::max(worst, std::abs(dV - expect) / std::abs(expect));
    ++checked;
  }
  EXPECT_GE(checked, 20) << "too few samples outside the boundary layer";
  EXPECT_LT(worst, 1e-3) << "max relative deviation of dV/dt from -delta1^2 - delta2^2 over " << checked << " samples";
  EXPECT_LT(out.back().V, 0.5 * out.front().V);  // and V decays
  std::printf("Lyapunov identity along the run: %d samples, max rel. deviation %.2e, V %.4g -> %.4g\n", checked, worst,
              out.front().V, out.back().V);
}

// Remark 13: sgn and 1/e replaced inside the layer; exact outside (saturation), continuous at 0.
TEST(MpocLaw, BoundaryLayerFunctions) {
  const double z = 0.1;
  for (double e : {0.5, -0.3, 0.1000001}) {
    EXPECT_DOUBLE_EQ(regularized_sign(e, z, Regularization::Saturation), e > 0 ? 1.0 : -1.0);
    EXPECT_DOUBLE_EQ(regularized_inverse(e, z, Regularization::Saturation), 1.0 / e);
  }
  EXPECT_DOUBLE_EQ(regularized_sign(0.05, z, Regularization::Saturation), 0.5);
  EXPECT_DOUBLE_EQ(regularized_inverse(0.05, z, Regularization::Saturation), 0.05 / (z * z));
  EXPECT_EQ(regularized_inverse(0.0, z, Regularization::Saturation), 0.0);
  EXPECT_EQ(regularized_inverse(0.0, z, Regularization::Tanh), 0.0);
  EXPECT_NEAR(regularized_inverse(1.0, z, Regularization::Tanh), 1.0, 1e-7);  // 10 layers away
  EXPECT_NEAR(regularized_sign(-1.0, z, Regularization::Tanh), -1.0, 1e-7);
  // bounded by 1/zeta everywhere (saturation) and continuous through 0 (both)
  double worst = 0;
  for (double e = -0.3; e <= 0.3; e += 1e-4) worst = std::max(worst, std::abs(regularized_inverse(e, z, Regularization::Saturation)));
  EXPECT_LE(worst, 1.0 / z + 1e-12);
  EXPECT_NEAR(regularized_inverse(1e-9, z, Regularization::Tanh), 0.0, 1e-6);
  EXPECT_TRUE(std::isinf(regularized_inverse(0.0, z, Regularization::None)));
}

// Lemma 1 as a property: for arbitrary (also huge or non-finite) update directions the sampled
// projected update never leaves [lo, hi], and (s - s_hat)(e - P(s_hat, e)) <= 0 for s in Q (20).
TEST(MpocAdaptation, ProjectionKeepsEstimatesInsideBounds) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  int inside_moves = 0;
  for (int k = 0; k < 20000; ++k) {
    const double lo = 0.1 + 10 * U(rng), hi = lo * (1 + 3 * U(rng));
    double s_hat = lo + (hi - lo) * U(rng);
    if (k % 10 == 0) s_hat = (k % 20 == 0) ? lo : hi;  // on the boundary
    const double e = std::pow(10.0, 8 * U(rng) - 4) * (U(rng) < 0.5 ? -1 : 1);
    const double T = std::pow(10.0, -6 * U(rng));
    const double s_true = lo + (hi - lo) * U(rng);
    const double p = projection(s_hat, lo, hi, e);
    EXPECT_LE((s_true - s_hat) * (e - p), 0.0);
    double s = s_hat;
    for (int i = 0; i < 5; ++i) s = projected_update(s, lo, hi, e * (i % 2 ? 1.0 : 3.0), T);
    EXPECT_GE(s, lo);
    EXPECT_LE(s, hi);
    if (s > lo && s < hi) ++inside_moves;
  }
  EXPECT_GT(inside_moves, 100);  // the property was exercised away from the bounds too
  const double nan = std::nan("");
  EXPECT_EQ(projected_update(1.0, 0.5, 2.0, nan, 1e-3), 1.0);
  EXPECT_EQ(projected_update(1.0, 0.5, 2.0, std::numeric_limits<double>::infinity(), 1e-3), 1.0);
}

// Non-finite inputs and a singular law never reach the actuator: the safe command is returned
// with a fault flag (hold the last finite command, or zero).
TEST(MpocController, FaultsGiveTheSafeCommand) {
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 12);
  const Model model;
  const State x = some_state(op);
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  for (bool hold : {true, false}) {
    MpocSettings s;
    s.fault_hold = hold;
    MpocController<double> ctl(model, op);
    ctl.configure(s, 1e-3);
    Measurement m;
    m.theta = x.theta;
    m.theta_d = x.thd;
    const MpocOutput good = ctl.step(m, ref.evaluate(0.1), x.w, x.v, 0.0);
    ASSERT_EQ(good.fault, ControllerFault::Ok);
    ASSERT_TRUE(std::isfinite(good.tau) && std::isfinite(good.F_b));
    Measurement bad = m;
    bad.theta_d = std::nan("");
    const MpocOutput f1 = ctl.step(bad, ref.evaluate(0.101), x.w, x.v, 0.0);
    EXPECT_EQ(f1.fault, ControllerFault::NonFiniteInput);
    EXPECT_EQ(f1.tau, hold ? good.tau : 0.0);
    EXPECT_EQ(f1.F_b, hold ? good.F_b : 0.0);
    Eigen::VectorXd wbad = x.w;
    wbad(3) = INFINITY;
    EXPECT_EQ(ctl.step(m, ref.evaluate(0.102), wbad, x.v, 0.0).fault, ControllerFault::NonFiniteInput);
  }
  // No boundary layer and e2 = 0 exactly with c_f > 0: the law is singular (1/e2)
  MpocSettings s;
  s.regularization = Regularization::None;
  MpocController<double> ctl(model, op);
  ctl.configure(s, 1e-3);
  Measurement m;
  m.theta = 0.2;
  m.theta_d = 0.1;
  Eigen::VectorXd w = x.w, v = x.v;
  const int n = op.dofs();
  const MpocOutput ok = ctl.step(m, ref.evaluate(0.0), w, v, 0.0);
  ASSERT_EQ(ok.fault, ControllerFault::Ok);
  v(n - 1) = -s.lambda_omega * w(n - 1);  // e2 = 0
  const MpocOutput f2 = ctl.step(m, ref.evaluate(0.0), w, v, 0.0);
  EXPECT_EQ(f2.fault, ControllerFault::NonFiniteCommand);
  EXPECT_EQ(f2.tau, ok.tau);
  EXPECT_EQ(f2.F_b, ok.F_b);
  // with the (default) saturation layer the same state gives a finite command
  MpocController<double> reg(model, op);
  reg.configure(MpocSettings{}, 1e-3);
  const MpocOutput f3 = reg.step(m, ref.evaluate(0.0), w, v, 0.0);
  EXPECT_EQ(f3.fault, ControllerFault::Ok);
  EXPECT_TRUE(std::isfinite(f3.tau) && std::isfinite(f3.F_b));
}

// Adaptation: with a 20 % model error and adaptation on, the estimates move and stay inside
// Q = [s_l, s_h] (Assumption 6) along a closed-loop run.
TEST(MpocAdaptation, EstimatesStayInBoundsInClosedLoop) {
  SimulationConfig cfg;
  cfg.controller = ControllerKind::Mpoc;
  cfg.loop_mode = LoopMode::Continuous;
  cfg.observer.type = ObserverKind::None;
  cfg.discretization.nodes = 12;
  cfg.t_end = 0.3;
  cfg.uncertainty.percent = 20;
  cfg.mpoc.settings.adaptation.enabled = true;
  cfg.mpoc.settings.adaptation.lower = 0.7;
  cfg.mpoc.settings.adaptation.upper = 1.3;
  const Model nominal(nominal_parameters(cfg));
  const double nom[4] = {nominal.tip_mass(), nominal.s1(), nominal.s2(), nominal.beam_mass()};
  double moved = 0;
  bool inside = true, finite = true;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
    const double s[4] = {r.s_hat_M, r.s_hat_s1, r.s_hat_s2, r.s_hat_m};
    for (int i = 0; i < 4; ++i) {
      inside = inside && s[i] >= 0.7 * nom[i] * (1 - 1e-9) && s[i] <= 1.3 * nom[i] * (1 + 1e-9);
      moved = std::max(moved, std::abs(s[i] / nom[i] - 1));
    }
    finite = finite && std::isfinite(r.tau) && std::isfinite(r.F_b);
  });
  EXPECT_TRUE(inside);
  EXPECT_TRUE(finite);
  EXPECT_GT(moved, 1e-3) << "adaptation did not move any estimate";
}

// The nominal scenario of Section 5 (Figures 3-5) with the observer, continuous mode: theta
// converges to theta_r, the deflection decays, the estimate converges, inputs stay bounded.
TEST(MpocLoop, NominalScenarioConverges) {
  SimulationConfig cfg;
  cfg.controller = ControllerKind::Mpoc;
  cfg.loop_mode = LoopMode::Continuous;
  cfg.t_end = 2.0;
  double e_late = 0, w_early = 0, w_late = 0, z_late = 0, tau_late = 0, F_late = 0;
  int n_late = 0, n_early = 0;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
    ASSERT_TRUE(std::isfinite(r.tau) && std::isfinite(r.F_b)) << "t = " << r.t;
    if (r.t <= 0.5) {
      w_early += std::abs(r.w_tip);
      ++n_early;
    }
    if (r.t >= 1.5) {
      e_late += std::abs(r.theta - r.theta_r);
      w_late += std::abs(r.w_tip);
      z_late = std::max(z_late, std::abs(r.w_tip - r.w_tip_hat));
      tau_late = std::max(tau_late, std::abs(r.tau));
      F_late = std::max(F_late, std::abs(r.F_b));
      ++n_late;
    }
  });
  e_late /= n_late;
  w_late /= n_late;
  w_early /= n_early;
  EXPECT_LT(e_late, 5e-3) << "mean |theta - theta_r| on [1.5, 2] s";
  EXPECT_LT(w_late, 0.1 * w_early) << "mean |w(l)| early " << w_early << ", late " << w_late;
  EXPECT_LT(z_late, 1e-3) << "observer error at the tip on [1.5, 2] s";
  // bounded (the undamped clamped-pinned beam modes keep the inputs busy: docs/mpoc.md)
  EXPECT_LT(tau_late, 5000);
  EXPECT_LT(F_late, 2e4);
  std::printf("nominal MPOC (continuous, N = 20): mean|e| %.3g rad, mean|w(l)| %.3g -> %.3g m, max|z(l)| %.3g m, "
              "max|tau| %.4g N m, max|F_b| %.4g N on [1.5, 2] s\n",
              e_late, w_early, w_late, z_late, tau_late, F_late);
}

// Figure 9: MPOC (continuous, with the observer) against the paper's PDS (continuous, paper
// gains), both from theta(0) = 0 at rest, on the paper's Table 4 interval [3, 5] s. Measured
// (docs/mpoc.md): MPOC mean |theta - theta_r| 1.9e-8 rad, mean |w(l)| 3.2e-9 m; PDS 2.8e-4 rad,
// 2.7e-4 m; but MPOC's peak inputs are ~70x (tau) and ~200x (F_b) larger. Long test (~90 s).
TEST(LongMpocVsPds, SteadyStateErrorsAndInputs) {
  struct Stats {
    double e = 0, w = 0, tau = 0, F = 0;
    int n = 0;
  };
  auto run = [](SimulationConfig cfg) {
    Stats s;
    cfg.t_end = 5.0;
    run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
      if (r.t < 3.0 - 1e-9) return;
      s.e += std::abs(r.theta - r.theta_r);
      s.w += std::abs(r.w_tip);
      s.tau = std::max(s.tau, std::abs(r.tau));
      s.F = std::max(s.F, std::abs(r.F_b));
      ++s.n;
    });
    s.e /= s.n;
    s.w /= s.n;
    return s;
  };
  SimulationConfig mp;
  mp.controller = ControllerKind::Mpoc;
  mp.loop_mode = LoopMode::Continuous;
  SimulationConfig pd;  // defaults: the paper's PDS, continuous
  const Stats a = run(mp), b = run(pd);
  std::printf("[3,5] s  MPOC: mean|e| %.3g rad, mean|w(l)| %.3g m, max|tau| %.4g N m, max|F_b| %.4g N\n", a.e, a.w, a.tau, a.F);
  std::printf("[3,5] s  PDS : mean|e| %.3g rad, mean|w(l)| %.3g m, max|tau| %.4g N m, max|F_b| %.4g N\n", b.e, b.w, b.tau, b.F);
  EXPECT_LT(a.e, 0.01 * b.e);  // MPOC tracks far better (the paper's claim holds for the errors) ...
  EXPECT_LT(a.w, 0.01 * b.w);
  EXPECT_GT(a.tau, 10 * b.tau);  // ... at the price of much larger inputs (not in the paper)
}

// Actuators: saturation is respected exactly and logged; the input disturbance d = ratio u + add
// reaches the plant while the record (and the observer) see the command.
TEST(MpocLoop, SaturationAndInputDisturbance) {
  for (const char* mode : {"sampled", "continuous"}) {
    SimulationConfig cfg;
    cfg.controller = ControllerKind::Mpoc;
    set_config_value(cfg, "loop.mode", mode);
    cfg.observer.type = ObserverKind::None;
    cfg.discretization.nodes = 10;
    cfg.t_end = 0.02;
    cfg.sampling_period = std::string(mode) == "sampled" ? 1e-5 : 1e-4;
    cfg.mpoc.discretization = MpocDiscretizationChoice::Explicit;  // Table 2's literal law (whose commands reach the limits)
    cfg.actuators.tau_max = 150;
    cfg.actuators.F_max = 800;
    cfg.disturbance.input_ratio = 0.02;
    cfg.disturbance.tau = 0.5;
    double max_tau = 0, max_F = 0, worst = 0;
    int saturated = 0;
    run_closed_loop(cfg, std::function<void(const SampleRecord&, const LoopView&)>([&](const SampleRecord& r, const LoopView& v) {
      max_tau = std::max(max_tau, std::abs(r.tau));
      max_F = std::max(max_F, std::abs(r.F_b));
      saturated += r.saturated != 0;
      const ArmInputs<double> a = v.plant.current_inputs();
      worst = std::max({worst, std::abs(a.tau - (1.02 * r.tau + 0.5)), std::abs(a.F_b - 1.02 * r.F_b)});
    }));
    EXPECT_LE(max_tau, 150.0) << mode;
    EXPECT_LE(max_F, 800.0) << mode;
    EXPECT_GT(saturated, 0) << mode << ": the limits never acted";
    EXPECT_LT(worst, 1e-9) << mode << ": plant inputs != (1 + ratio) command + additive";
  }
}

// Figure 7 in the continuous mode: the law sees the exact outputs times the noise factors held
// over the sample (ContinuousMpoc::hold_noise), i.e. exactly the law evaluated on the scaled
// measurement q_hat = f q.
TEST(MpocNoise, HeldFactorsScaleTheLawsMeasurement) {
  const Model model;
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 12);
  Plant plant(model, op);
  MpocController<double> ctl(model, op), ref_ctl(model, op);
  ctl.configure(MpocSettings{}, 1e-3);
  ref_ctl.configure(MpocSettings{}, 1e-3);
  const Reference ref = Reference::cosine(0.22, 1.9 * M_PI);
  ContinuousMpoc law(ctl, nullptr, ref, plant, ActuatorPath{});
  plant.set_feedback(&law);
  const State x = some_state(op);
  plant.set_state(0.0, x.theta, x.thd, x.w, x.v);
  const double t = 0.013;
  const MpocOutput exact = law.evaluate(t, plant.state());
  EXPECT_FALSE(law.jumps_at_samples());
  const NoiseFactors f{1.07, 0.91, 1.13, 0.88, 1.21};
  law.hold_noise(f);
  EXPECT_TRUE(law.jumps_at_samples());
  const MpocOutput noisy = law.evaluate(t, plant.state());
  // independent: the controller on the scaled measurement (w_hat, v_hat: the exact beam state)
  const Measurement m0 = measurement_from_state(op, plant.state());
  const MpocOutput expect = ref_ctl.evaluate(f.theta * m0.theta, f.theta_d * m0.theta_d, plant.w(), plant.w_t(), 0.0,
                                             ref.evaluate(t), ref_ctl.nominal());
  EXPECT_EQ(noisy.tau, expect.tau);
  EXPECT_EQ(noisy.F_b, expect.F_b);
  EXPECT_EQ(noisy.e1, expect.e1);
  EXPECT_NE(noisy.tau, exact.tau);
}

// Closed loop, continuous, sample-and-hold noise: bias 1 and sigma 0 give the noise-free run
// (to the integrator's tolerance: the noisy path stops and restarts every sample); the same seed
// gives the same run bit for bit, another seed another run; with the paper's noise and the 0.02 u
// disturbance, started on the reference, the inputs stay finite and the tracking error bounded.
TEST(MpocNoise, ContinuousLoopWithHeldNoise) {
  auto run = [](const std::string& type, double bias, double sigma, std::uint64_t seed) {
    SimulationConfig cfg;
    cfg.controller = ControllerKind::Mpoc;
    cfg.loop_mode = LoopMode::Continuous;
    cfg.observer.type = ObserverKind::Pde;
    cfg.discretization.nodes = 10;
    cfg.t_end = 0.05;
    set_config_value(cfg, "sensors.type", type);
    cfg.sensors.bias = bias;
    cfg.sensors.sigma = sigma;
    cfg.sensors.seed = seed;
    cfg.disturbance.input_ratio = sigma > 0 ? 0.02 : 0.0;
    if (sigma > 0) cfg.theta0 = 0.62;  // on the reference: what remains is the noise's effect
    std::vector<SampleRecord> out;
    run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) { out.push_back(r); });
    return out;
  };
  const auto exact = run("exact", 1, 0, 1), unit = run("noisy", 1, 0, 1);
  ASSERT_EQ(exact.size(), unit.size());
  double worst = 0;
  for (std::size_t k = 0; k < exact.size(); ++k) worst = std::max(worst, std::abs(exact[k].theta - unit[k].theta));
  EXPECT_LT(worst, 1e-6) << "bias 1, sigma 0 vs exact: max |theta difference|";
  const auto a = run("noisy", 0.95, 0.1, 5), b = run("noisy", 0.95, 0.1, 5), c = run("noisy", 0.95, 0.1, 6);
  ASSERT_EQ(a.size(), b.size());
  bool same = true, differs = false;
  double max_e = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    same = same && a[k].theta == b[k].theta && a[k].tau == b[k].tau && a[k].F_b == b[k].F_b;
    differs = differs || a[k].tau != c[k].tau;
    ASSERT_TRUE(std::isfinite(a[k].tau) && std::isfinite(a[k].F_b)) << "t = " << a[k].t;
    max_e = std::max(max_e, std::abs(a[k].theta - a[k].theta_r));
  }
  EXPECT_TRUE(same) << "same seed, different run";
  EXPECT_TRUE(differs) << "another seed, same run";
  // started on the reference: the error stays of the order of the noise (the 0.95 bias alone
  // makes the law track 0.95 theta = theta_r, i.e. ~0.05 theta_r = 0.03 rad)
  EXPECT_LT(max_e, 0.1) << "max |theta - theta_r| over the run";
  std::printf("held noise: bias 1/sigma 0 vs exact max|dtheta| %.2e rad; noisy max|e| %.3g rad\n", worst, max_e);
}
