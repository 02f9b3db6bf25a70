// Heap-allocation accounting for ModalObserver::step() and reset().
//
// Counting is at the C level (malloc_counter.cpp; Eigen's storage is allocated with malloc,
// and operator new ends there too): on glibc the counter interposes
// malloc, calloc, realloc and the aligned variants for the whole executable and forwards them
// to glibc's own allocator (__libc_malloc, ...). Everything, operator new included (it calls
// malloc), is counted while the counter is armed (free is counted too). Memory still comes from
// and returns to glibc's allocator. Other platforms: the tests skip.
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <memory>

#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/observer/modal_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

#include "malloc_counter.hpp"
using flexarm_test::MallocArmed;

using namespace flexarm;

namespace {


// 1000 steps with a moving measurement, a reset, and the rejection path, counted.
template <typename Obs, typename Op>
long modal_step_mallocs(Obs& obs, const Op& op) {
#if FLEXARM_MALLOC_COUNTING
  return flexarm_test::observer_step_mallocs(obs, op, /*count_reset=*/true);
#else
  (void)obs;
  (void)op;
  return 0;
#endif
}

}  // namespace

TEST(RealTimeModal, MallocCounterSeesEigenAllocations) {
#if FLEXARM_MALLOC_COUNTING
  long n_eigen = 0, n_new = 0;
  {
    MallocArmed a;
    Eigen::VectorXd x(100);  // Eigen heap storage: std::malloc, not operator new
    x.setOnes();
    n_eigen = a.count();
    void* (*volatile alloc)(std::size_t) = &::operator new;  // through a volatile pointer: not elided
    void* p = alloc(16);
    ::operator delete(p);
    n_new = a.count() - n_eigen;
    EXPECT_EQ(x.sum(), 100.0);
  }
  EXPECT_EQ(n_eigen, 1);  // the counter sees Eigen's allocations...
  EXPECT_EQ(n_new, 1);    // ...and operator new, which ends in malloc
#else
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
}

TEST(RealTimeModal, ModalObserverStepDoesNotAllocateDynamicSize) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#endif
  const Model model;
  for (int method = 0; method < 2; ++method) {
    const SpatialOperator<double> op = method == 0 ? SpatialOperator<double>(ChebyshevOperator<double>(1.0, 20))
                                                   : SpatialOperator<double>(FiniteDifferenceOperator<double>(1.0, 32));
    for (int modes : {1, 4, op.dofs()}) {
      for (bool model_thdd : {true, false}) {
        ModalObserver<double> obs(model, op);
        ObserverSettings s;
        s.thdd_from_model = model_thdd;
        s.substeps = 2;
        obs.configure(s, modes, 1e-3);
        EXPECT_EQ(modal_step_mallocs(obs, op), 0) << method_name(op.method) << " modes=" << modes << " model_thdd=" << model_thdd;
      }
    }
  }
}

TEST(RealTimeModal, ModalObserverFixedSizeNeverAllocates) {
#if !FLEXARM_MALLOC_COUNTING
  GTEST_SKIP() << "malloc counting needs glibc";
#else
  const Model model;
  const ChebyshevOperator<double, 20> op(1.0);
  auto obs = std::make_unique<ModalObserver<double, 20>>(model, op);  // construction may allocate (mode computation)
  long n = 0;
  {
    MallocArmed a;
    obs->configure(ObserverSettings{}, 6, 1e-3);  // fixed N: modal arrays have a fixed maximum size
    n = a.count();
  }
  EXPECT_EQ(n, 0) << "configure() of the fixed-size observer";
  EXPECT_EQ(modal_step_mallocs(*obs, op), 0);
  static_assert(noexcept(obs->step(Measurement{}, 0.0, 0.0)), "step() must be noexcept");
#endif
}
