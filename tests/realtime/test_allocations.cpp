// Heap-allocation accounting for the real-time path: every malloc of this executable (Eigen's
// storage and operator new both end there) is counted while a MallocArmed is alive
// (malloc_counter.cpp interposes glibc's allocator).
#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/control/lqg.hpp"
#include "flexarm/control/mpoc.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"
#include "malloc_counter.hpp"

using namespace flexarm;

namespace {
using Armed = flexarm_test::MallocArmed;

template <typename Obs, typename Op>
long steps_allocations(Obs& obs, const Op& op) {
  return flexarm_test::observer_step_mallocs(obs, op, /*count_reset=*/false);
}
}  // namespace

TEST(RealTime, CounterSeesAllocations) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  long n = 0;
  {
    Armed a;
    Eigen::VectorXd x(64);  // Eigen heap storage
    x.setZero();
    n = a.count();
  }
  EXPECT_EQ(n, 1);  // the counter itself works
}

TEST(RealTime, ObserverStepDoesNotAllocateDynamicSize) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  const Model model;
  for (int method = 0; method < 2; ++method) {
    const SpatialOperator<double> op = method == 0 ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20))
                                                   : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 32));
    for (bool model_thdd : {true, false}) {
      PdeObserver<double> obs(model, op);
      ObserverSettings s;
      s.thdd_from_model = model_thdd;
      s.substeps = 2;
      obs.configure(s, 1e-3);
      EXPECT_EQ(steps_allocations(obs, op), 0) << method_name(op.method) << " model_thdd=" << model_thdd;
    }
  }
}

TEST(RealTime, ObserverStepDoesNotAllocateFixedSize) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  const Model model;
  const ChebyshevOperator<double, 20> op(1.0);
  PdeObserver<double, 20> obs(model, op);
  obs.configure(ObserverSettings{}, 1e-3);
  EXPECT_EQ(steps_allocations(obs, op), 0);
  static_assert(noexcept(obs.step(Measurement{}, 0.0, 0.0)), "step() must be noexcept");
}

// MPOC: step() (law + adaptation + fault paths) never allocates and is noexcept; the fixed-size
// and the dynamic-size instantiations give identical commands. One body for both discretisations.
namespace {
struct MpocStepRun {
  long allocs = 0;
  double max_diff = 0, max_u = 0;
};
MpocStepRun run_mpoc_steps(const MpocSettings& s) {
  const Model model;
  const ChebyshevOperator<double, 20> op_fixed(1.0);
  const SpatialOperator<double> op_dyn = ChebyshevOperator<double>(1.0, 20);
  MpocController<double, 20> fixed(model, op_fixed);
  MpocController<double> dyn(model, op_dyn);
  fixed.configure(s, 1e-3);
  dyn.configure(s, 1e-3);
  Eigen::Matrix<double, 20, 1> wf = op_fixed.xi.cwiseAbs2() * 0.01, vf = op_fixed.xi * 0.02;
  Eigen::VectorXd wd = wf, vd = vf;
  const Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
  Measurement m;
  m.theta = 0.1;
  m.theta_d = 0.4;
  MpocStepRun out;
  {
    flexarm_test::MallocArmed a;
    for (int k = 0; k < 1000; ++k) {
      const ReferenceSample r = ref.evaluate(1e-3 * k);
      m.theta += 1e-3 * m.theta_d;
      const MpocOutput of = fixed.step(m, r, wf, vf, 0.01);
      const MpocOutput od = dyn.step(m, r, wd, vd, 0.01);
      out.max_diff = std::max({out.max_diff, std::abs(of.tau - od.tau), std::abs(of.F_b - od.F_b)});
      out.max_u = std::max({out.max_u, std::abs(of.tau), std::abs(of.F_b)});
      wf *= 0.999;
      wd *= 0.999;
    }
    Measurement bad = m;
    bad.theta = std::nan("");
    (void)fixed.step(bad, ref.evaluate(1.0), wf, vf, 0.0);
    (void)dyn.step(bad, ref.evaluate(1.0), wd, vd, 0.0);
    out.allocs = a.count();
  }
  static_assert(noexcept(fixed.step(m, ReferenceSample{}, wf, vf, 0.0)), "step() must be noexcept");
  static_assert(noexcept(dyn.step(m, ReferenceSample{}, wd, vd, 0.0)), "step() must be noexcept");
  return out;
}
}  // namespace

TEST(RealTime, MpocStepDoesNotAllocateAndSizesAgree) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  MpocSettings s;
  s.adaptation.enabled = true;
  const MpocStepRun r = run_mpoc_steps(s);
  EXPECT_EQ(r.allocs, 0);
  EXPECT_LE(r.max_diff, 1e-9 * 1000);  // same arithmetic up to vectorisation order (N m, N)
}

// The implicit MPOC (docs/mpoc-implicit.md: implicit layer, gain floors, low-passed elastic terms,
// drift correction, root damping on): the same.
TEST(RealTime, ImplicitMpocStepDoesNotAllocateAndSizesAgree) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  MpocSettings s;
  s.discretization = MpocDiscretization::Implicit;
  s.root_damping = 1e-3;
  s.adaptation.enabled = true;
  const MpocStepRun r = run_mpoc_steps(s);
  EXPECT_EQ(r.allocs, 0);
  EXPECT_GT(r.max_u, 0.0);
  EXPECT_LE(r.max_diff, 1e-9 * std::max(1.0, r.max_u));
}

// The model extensions of docs/model.md (every switch on) in the observer's and MPOC's internal
// model, and the sensor's delay line and quantisation: still no allocation in step()/measure().
TEST(RealTime, ModelExtensionsAndSensorDelayDoNotAllocate) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  Parameters p;
  p.distributed_gravity = true;
  p.kelvin_voigt = 1e-3;
  p.air_damping = 2.0;
  p.geometric_stiffening = true;
  const Model model(p);
  for (int method = 0; method < 2; ++method) {
    const SpatialOperator<double> op = method == 0 ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20))
                                                   : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 32));
    PdeObserver<double> obs(model, op);
    obs.configure(ObserverSettings{}, 1e-3);
    EXPECT_EQ(steps_allocations(obs, op), 0) << method_name(op.method);
  }
  const ChebyshevOperator<double, 20> op_fixed(1.0);
  PdeObserver<double, 20> obs_fixed(model, op_fixed);
  obs_fixed.configure(ObserverSettings{}, 1e-3);
  EXPECT_EQ(steps_allocations(obs_fixed, op_fixed), 0);
  MpocController<double, 20> ctl(model, op_fixed);
  ctl.configure(MpocSettings{}, 1e-3);
  SensorSettings ss;
  ss.type = SensorType::Noisy;
  ss.delay = 3;
  ss.lsb_theta = 1e-4;
  ss.lsb_w3 = 0.01;
  SensorModel sensor(SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20)), ss);
  Eigen::Matrix<double, 20, 1> w = op_fixed.xi.cwiseAbs2() * 0.01, v = op_fixed.xi * 0.02;
  long allocs = 0;
  double sum = 0;
  {
    flexarm_test::MallocArmed a;
    for (int k = 0; k < 100; ++k) {
      const Measurement m = sensor.measure(0.1 + 1e-3 * k, 0.4, w, v);
      const MpocOutput o = ctl.step(m, ReferenceSample{0.2, 0.1, 0.0}, w, v, 0.01);
      sum += o.tau + m.theta;
    }
    allocs = a.count();
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

// The anti-alias filters (sensors.filter.*): feed_filters() at the sub-steps and measure() with a
// filter on every channel, the additive noise drawn per sub-step, noisy, delayed, quantised.
TEST(RealTime, SensorWithAntiAliasFiltersDoesNotAllocate) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  SensorSettings ss;
  ss.type = SensorType::Noisy;
  ss.additive = true;
  ss.delay = 2;
  ss.lsb_w_tip = 1e-6;
  ss.w3 = W3Source::StrainGauge;
  for (int c = 0; c < kSensorChannels; ++c) {
    ss.filter[c].type = c % 2 ? AnalogFilterType::Bessel : AnalogFilterType::Butterworth;
    ss.filter[c].order = 1 + c % 4;
  }
  const ChebyshevOperator<double, 20> op_fixed(1.0);
  SensorModel sensor(SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20)), ss, 1e-3);
  ASSERT_TRUE(sensor.filtered());
  Eigen::Matrix<double, 20, 1> w = op_fixed.xi.cwiseAbs2() * 0.01, v = op_fixed.xi * 0.02;
  const Eigen::VectorXd wd = w, vd = v;
  long allocs = 0;
  double sum = 0;
  {
    flexarm_test::MallocArmed a;
    for (int k = 0; k < 100; ++k) {
      for (int j = 0; j < sensor.filter_substeps(); ++j) {
        if (j % 2) sensor.feed_filters(0.1 + 1e-4 * k, 0.4, w, v);
        else sensor.feed_filters(0.1 + 1e-4 * k, 0.4, wd, vd);
      }
      const Measurement m = sensor.measure(0.1 + 1e-4 * k, 0.4, w, v);
      sum += m.theta + m.w_tip + m.w3_tip;
    }
    sensor.reset_filters();
    sum += sensor.measure(0.1, 0.4, wd, vd, 0.0).theta;
    allocs = a.count();
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_TRUE(std::isfinite(sum));
}

// The LQG block (control/lqg.hpp): step() allocation-free and noexcept, fixed and dynamic size
// giving the same command; a non-finite measurement returns the held command without allocating.
TEST(RealTime, LqgStepDoesNotAllocate) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  const Model model;
  const ChebyshevOperator<double, 20> op_fixed(1.0);
  const SpatialOperator<double> op_dyn = ChebyshevOperator<double>(1.0, 20);
  LqgController<double, 20> fixed(model, op_fixed);
  LqgController<double> dyn(model, op_dyn);
  fixed.configure(LqgSettings{}, 1e-3);
  dyn.configure(LqgSettings{}, 1e-3);
  const Eigen::Matrix<double, 20, 1> wf = Eigen::Matrix<double, 20, 1>::Zero();
  const Eigen::VectorXd wd = Eigen::VectorXd::Zero(20);
  const Reference ref = Reference::cosine(-0.62, 0.9 * M_PI, 0.62);
  Measurement m;
  double max_diff = 0;
  long allocs = 0;
  {
    flexarm_test::MallocArmed a;
    for (int k = 0; k < 1000; ++k) {
      const double t = 1e-3 * k;
      const ReferenceSample r = ref.evaluate(t);
      m.theta = r.r + 1e-4 * std::sin(30 * t);
      m.theta_d = r.rd;
      m.w_tip = 1e-4 * std::sin(450 * t);
      m.w_tip_d = 0.045 * std::cos(450 * t);
      const LqgCommand cf = fixed.step(ControllerInput<double, 20>{t, m, r, wf, wf, 0.0});
      const LqgCommand cd = dyn.step(ControllerInput<double>{t, m, r, wd, wd, 0.0});
      max_diff = std::max({max_diff, std::abs(cf.tau - cd.tau), std::abs(cf.F_b - cd.F_b)});
    }
    Measurement bad = m;
    bad.theta_d = std::nan("");
    const LqgCommand cb = dyn.step(ControllerInput<double>{1.0, bad, ref.evaluate(1.0), wd, wd, 0.0});
    EXPECT_EQ(cb.fault, ControllerFault::NonFiniteInput);
    allocs = a.count();
  }
  EXPECT_EQ(allocs, 0);
  EXPECT_EQ(max_diff, 0.0);  // the same design and arithmetic (the design runs on a dynamic copy)
  static_assert(noexcept(dyn.step(std::declval<const ControllerInput<double>&>())), "step() must be noexcept");
}
