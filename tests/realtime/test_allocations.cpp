// Heap-allocation accounting for the real-time path: every malloc of this executable (Eigen's
// storage and operator new both end there) is counted while a MallocArmed is alive
// (malloc_counter.cpp interposes glibc's allocator).
#include <gtest/gtest.h>

#include <cmath>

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
      EXPECT_EQ(steps_allocations(obs, op), 0) << op.method << " model_thdd=" << model_thdd;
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
