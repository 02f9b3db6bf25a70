// The whole real-time path of one sample (RealTimePath: sensor processing -> MPOC step -> PDE
// observer step), checked three ways:
//  - no heap event at all inside the loop: malloc family, free, replaced operator new/delete
//    (malloc_counter.cpp) and Eigen's own guard (EIGEN_RUNTIME_NO_MALLOC with
//    set_is_malloc_allowed(false); eigen_guard.hpp keeps the check on in Release builds);
//  - every call of the path is noexcept (static_assert);
//  - the fixed-size (N = 20) and the dynamic-size instantiations give the same commands and
//    estimates over 2000 samples, to round-off (tolerance stated at the check).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "eigen_guard.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/continuous_mpoc.hpp"
#include "flexarm/loop/realtime_path_impl.hpp"  // the blocks compiled here, under the malloc guard
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "malloc_counter.hpp"

using namespace flexarm;

namespace {

constexpr double kT = 1e-3;

/// A synthetic "true" arm: hub on the paper's cosine, beam in its static tip-load shape with an
/// oscillating amplitude (the path does not care that this is not a solution of the PDE).
struct Truth {
  Eigen::VectorXd shape, w, v;
  double theta = 0, theta_d = 0;
  explicit Truth(const SpatialOperator<double>& op) : shape(tip_load_shape(op, 1.0)), w(op.dofs()), v(op.dofs()) {}
  void at(double t) noexcept {  // RT-safe: no temporaries (noalias, in place)
    const double a = 0.01 * std::sin(12.0 * t), ad = 0.12 * std::cos(12.0 * t);
    theta = 0.62 * std::cos(2.827 * t) - 0.62;
    theta_d = -0.62 * 2.827 * std::sin(2.827 * t);
    w.noalias() = a * shape;
    v.noalias() = ad * shape;
  }
};

SensorSettings sensors(const std::string& w3, bool noisy) {
  SimulationConfig c;  // the words of sensors.w3 through the loader, as a file gives them
  set_config_value(c, "sensors.w3", w3);
  SensorSettings s;
  s.type = noisy ? SensorType::Noisy : SensorType::Exact;
  s.w3 = c.sensors.w3;
  s.seed = 7;
  s.bias = 1.0;
  s.sigma = 0.01;
  return s;
}

/// The paper's arm with a 1 kg m^2 hub (flexarm-rt's scenario): with Table 3's light hub the
/// sampled law at T = 1 ms is not stable (docs/mpoc.md), and a run that saturates and diverges
/// says nothing about round-off agreement.
Model heavy_hub_model() {
  Parameters p;
  p.hub_inertia = 1.0;
  return Model(p);
}

MpocSettings mpoc() {
  MpocSettings s;
  s.adaptation.enabled = true;  // the adaptation's finite differences are part of the path
  return s;
}

struct RunResult {
  std::vector<double> tau, F, w_tip_hat;
  long heap_events = 0, eigen_asserts = 0, nonfinite_commands = 0, faults_seen = 0, rejected_seen = 0;
};

/// 2000 samples of the path on the synthetic truth, a non-finite measurement at samples 500
/// and 1500 (sensor input NaN: fault path), all inside the armed counters and Eigen's guard.
/// feed_back = false: the observer is advanced with a prescribed smooth command instead of the
/// controller's (the controller still runs on the observer's estimate every sample).
template <typename Path>
RunResult run(Path& path, const SpatialOperator<double>& op, bool feed_back = true) {
  RunResult r;
  const int steps = 2000;
  r.tau.reserve(steps);
  r.F.reserve(steps);
  r.w_tip_hat.reserve(steps);
  Truth truth(op);
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  const ActuatorPath act{};  // no saturation: recorded commands are the law's
  const typename Path::DofVector w0 = tip_load_shape(path.op(), 0.02), v0 = w0 * 0.0;
  flexarm_test::reset_eigen_assert_failures();
  {
    flexarm_test::MallocArmed armed;
    Eigen::internal::set_is_malloc_allowed(false);
    path.reset(w0, v0);
    for (int k = 0; k < steps; ++k) {
      const double t = k * kT;
      truth.at(t);
      const double th = (k == 500 || k == 1500) ? std::nan("") : truth.theta;
      typename Path::Output o;
      if (feed_back) {
        o = path.step(th, truth.theta_d, truth.w, truth.v, ref.evaluate(t));
      } else {
        o.m = path.measure(th, truth.theta_d, truth.w, truth.v);
        o.u = path.command(o.m, ref.evaluate(t));
        MpocOutput prescribed;
        prescribed.tau = 2.0 * std::sin(3.0 * t);
        prescribed.F_b = std::sin(5.0 * t);
        o.observer = path.advance_observer(o.m, prescribed);
      }
      double tp = 0, fp = 0;
      (void)act.apply(o.u.tau, o.u.F_b, tp, fp);
      if (!std::isfinite(o.u.tau) || !std::isfinite(o.u.F_b)) ++r.nonfinite_commands;
      if (o.u.fault != ControllerFault::Ok) ++r.faults_seen;
      if (o.observer != ObserverStatus::Ok) ++r.rejected_seen;
      r.tau.push_back(o.u.tau);  // reserved: no allocation
      r.F.push_back(o.u.F_b);
      r.w_tip_hat.push_back(path.w_tip_hat());
    }
    Eigen::internal::set_is_malloc_allowed(true);
    r.heap_events = armed.total();
  }
  r.eigen_asserts = flexarm_test::eigen_assert_failures();
  return r;
}

}  // namespace

// The guards themselves can fail: an Eigen allocation under set_is_malloc_allowed(false) is
// reported by the Eigen guard, and a std::vector growth by the counters (new + malloc + delete + free).
TEST(RealTimePath, GuardsSeeAllocations) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  flexarm_test::reset_eigen_assert_failures();
  Eigen::internal::set_is_malloc_allowed(false);
  {
    Eigen::VectorXd x(32);
    x.setOnes();
    EXPECT_EQ(x.sum(), 32.0);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GE(flexarm_test::eigen_assert_failures(), 1);
  flexarm_test::reset_eigen_assert_failures();
  long news = 0, deletes = 0, mallocs = 0, frees = 0;
  {
    flexarm_test::MallocArmed a;
    {
      std::vector<int> v;
      v.push_back(1);
    }
    news = a.news();
    deletes = a.deletes();
    mallocs = a.count();
    frees = a.frees();
  }
  EXPECT_EQ(news, 1);
  EXPECT_EQ(deletes, 1);
  EXPECT_GE(mallocs, 1);
  EXPECT_GE(frees, 1);
}

TEST(RealTimePath, EveryCallIsNoexcept) {
  using P20 = RealTimePath<20>;
  using PD = RealTimePath<>;
  const Eigen::VectorXd w = Eigen::VectorXd::Zero(20);
  const Measurement m{};
  const ReferenceSample r{};
  const Eigen::Matrix<double, 20, 1> wf = Eigen::Matrix<double, 20, 1>::Zero();
  static_assert(noexcept(std::declval<P20&>().step(0.0, 0.0, w, w, r)), "RealTimePath<20>::step");
  static_assert(noexcept(std::declval<PD&>().step(0.0, 0.0, w, w, r)), "RealTimePath<>::step");
  static_assert(noexcept(std::declval<P20&>().command(m, r)), "command");
  static_assert(noexcept(std::declval<P20&>().advance_observer(m, MpocOutput{})), "advance_observer");
  static_assert(noexcept(std::declval<P20&>().measure(0.0, 0.0, w, w)), "measure");
  static_assert(noexcept(std::declval<P20&>().reset(wf, wf)), "reset");
  static_assert(noexcept(std::declval<SensorModel&>().measure(0.0, 0.0, w, w)), "SensorModel::measure");
  static_assert(noexcept(std::declval<PdeObserver<double, 20>&>().step(m, 0.0, 0.0)), "PdeObserver::step");
  static_assert(noexcept(std::declval<PdeObserver<double>&>().step(m, 0.0, 0.0)), "PdeObserver::step");
  static_assert(noexcept(std::declval<const PdeObserver<double, 20>&>().injection(m)), "PdeObserver::injection");
  static_assert(noexcept(std::declval<MpocController<double, 20>&>().step(m, r, wf, wf, 0.0)), "MpocController::step");
  static_assert(noexcept(std::declval<MpocController<double>&>().step(m, r, w, w, 0.0)), "MpocController::step");
  static_assert(noexcept(std::declval<const Reference&>().evaluate(0.0)), "Reference::evaluate");
  double a = 0, b = 0, c = 0, d = 0;
  static_assert(noexcept(std::declval<const ActuatorPath&>().apply(a, b, c, d)), "ActuatorPath::apply");
  SUCCEED();
}

// No heap event in 2000 samples of the whole path, every sensor variant, both operators, fixed
// and dynamic size; fault samples give a finite safe command with the fault flags set.
TEST(RealTimePath, WholePathDoesNotAllocateAndNeverCommandsNaN) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  const Model model;
  for (const std::string w3 : {"exact", "strain_gauge", "backward_difference"}) {
    for (bool noisy : {false, true}) {
      const std::string what = w3 + (noisy ? " noisy" : " exact");
      {
        const ChebyshevOperator<double, 20> op(1.0);
        RealTimePath<20> path(model, op);
        path.configure(ObserverSettings{}, mpoc(), sensors(w3, noisy), kT);
        const RunResult r = run(path, ChebyshevOperator<double>(1.0, 20));
        EXPECT_EQ(r.heap_events, 0) << "chebyshev fixed 20, " << what;
        EXPECT_EQ(r.eigen_asserts, 0) << "chebyshev fixed 20, " << what;
        EXPECT_EQ(r.nonfinite_commands, 0) << what;
        EXPECT_GE(r.faults_seen, 2) << what;
        EXPECT_GE(r.rejected_seen, 2) << what;
      }
      for (int method = 0; method < 2; ++method) {
        const SpatialOperator<double> op = method == 0 ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20))
                                                       : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 32));
        RealTimePath<> path(model, op);
        path.configure(ObserverSettings{}, mpoc(), sensors(w3, noisy), kT);
        const RunResult r = run(path, op);
        EXPECT_EQ(r.heap_events, 0) << method_name(op.method) << " dynamic, " << what;
        EXPECT_EQ(r.eigen_asserts, 0) << method_name(op.method) << " dynamic, " << what;
        EXPECT_EQ(r.nonfinite_commands, 0) << what;
        EXPECT_GE(r.faults_seen, 2) << what;
        EXPECT_GE(r.rejected_seen, 2) << what;
      }
    }
  }
}

// The path with the other sampled controllers of controller.type (PDS, open loop; the LQG's
// own test is in test_allocations.cpp): 2000 samples with two NaN measurements, no allocation,
// never a non-finite command, both faults seen.
TEST(RealTimePath, PdsAndOpenLoopPathsDoNotAllocate) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  const Model model = heavy_hub_model();
  for (const ControllerKind kind : {ControllerKind::Pds, ControllerKind::None}) {
    const char* what = kind == ControllerKind::Pds ? "pds" : "none";
    RealTimePathSettings s;
    s.controller = kind;
    s.sensors = sensors("strain_gauge", true);
    const ChebyshevOperator<double, 20> op(1.0);
    RealTimePath<20> path(model, op);
    path.configure(s, kT);
    const RunResult r = run(path, ChebyshevOperator<double>(1.0, 20));
    EXPECT_EQ(r.heap_events, 0) << what;
    EXPECT_EQ(r.eigen_asserts, 0) << what;
    EXPECT_EQ(r.nonfinite_commands, 0) << what;
    EXPECT_GE(r.rejected_seen, 2) << what;
    if (kind == ControllerKind::Pds) {
      EXPECT_GE(r.faults_seen, 2) << what;
      EXPECT_NE(path.controller_if<PdsController>(), nullptr);
    }
  }
}

// Fixed (N = 20) against dynamic (n = 20) instantiation, 2000 samples of sensor processing
// (noise, strain-gauge w''') -> MPOC (adaptation on) -> observer, for both operators. The same
// operations in a possibly different summation order (Eigen vectorises fixed and dynamic
// products differently), so the results agree to round-off: max |difference| over the run
// <= 1e-10 x (1 + max |value|) for the estimated tip deflection and 1e-8 x (1 + max |value|)
// for tau and F_b. The command's looser bound: w'''(l) is a dot product with the stiffness tip
// row, whose entries are large (they grow like N^4) and of both signs, so its absolute
// round-off is ~|S| eps |w|, and the law amplifies e2-terms by the boundary layer's 1/zeta^2 = 400.
// Measured with this build: chebyshev tau 1.2e-9, F_b 7.6e-10, w_tip_hat 3e-11 relative;
// fd 1e-11, 2e-12, 2e-13.
// The observer is advanced with a prescribed smooth command here, not the controller's: with the
// synthetic (non-responding) truth, feeding the commands back closes an artificial high-gain loop
// (boundary-layer inverse ~ 1/zeta^2, the commands reach 1.8 kN) that amplifies round-off to
// ~1e-5 relative within 2000 samples (measured), so it would test the loop's sensitivity, not the
// instantiations. Every stage still runs on the other stage's output of the same sample.
template <typename OpFixed, typename OpDyn>
void expect_sizes_agree(const OpFixed& op_fixed, const OpDyn& op_dyn, const char* name) {
  const Model model = heavy_hub_model();
  const SensorSettings ss = sensors("strain_gauge", true);
  RealTimePath<20> fixed(model, op_fixed);
  RealTimePath<> dyn(model, op_dyn);
  fixed.configure(ObserverSettings{}, mpoc(), ss, kT);
  dyn.configure(ObserverSettings{}, mpoc(), ss, kT);
  const RunResult a = run(fixed, op_dyn, false), b = run(dyn, op_dyn, false);
  ASSERT_EQ(a.tau.size(), 2000u);
  ASSERT_EQ(b.tau.size(), 2000u);
  auto check = [&](const std::vector<double>& x, const std::vector<double>& y, const char* what, double rel) {
    double scale = 0, diff = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      ASSERT_TRUE(std::isfinite(x[k]) && std::isfinite(y[k])) << name << " " << what << " sample " << k;
      scale = std::max(scale, std::abs(x[k]));
      diff = std::max(diff, std::abs(x[k] - y[k]));
    }
    EXPECT_LE(diff, rel * (1 + scale)) << name << " " << what << ": max |fixed - dynamic| = " << diff << ", max |value| = " << scale;
    EXPECT_GT(scale, 0) << name << " " << what << " is identically zero: the comparison would be empty";
    std::printf("%s %s: max abs(fixed - dynamic) = %.3g, max abs(value) = %.3g\n", name, what, diff, scale);
  };
  check(a.tau, b.tau, "tau", 1e-8);
  check(a.F, b.F, "F_b", 1e-8);
  check(a.w_tip_hat, b.w_tip_hat, "w_tip_hat", 1e-10);
}

TEST(RealTimePath, FixedAndDynamicSizesAgreeChebyshev) {
  expect_sizes_agree(ChebyshevOperator<double, 20>(1.0), SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20)), "chebyshev");
}

TEST(RealTimePath, FixedAndDynamicSizesAgreeFiniteDifference) {
  expect_sizes_agree(FiniteDifferenceOperator<double, 20>(1.0), SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 20)),
                     "fd");
}
