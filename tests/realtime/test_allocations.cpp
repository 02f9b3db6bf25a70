// Heap-allocation accounting for the real-time path: global operator new/delete are replaced
// in this executable only, and every allocation between arm() and disarm() is counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/operators/finite_difference_operator.hpp"

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_allocs{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept {
  if (p && g_armed.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  std::free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }

using namespace flexarm;

namespace {
struct Armed {
  Armed() {
    g_allocs = 0;
    g_armed = true;
  }
  ~Armed() { g_armed = false; }
  long count() const { return g_allocs.load(); }
};

template <typename Obs, typename Op>
long steps_allocations(Obs& obs, const Op& op) {
  typename Obs::DofVector w0 = op.xi.cwiseAbs2() * 0.01, v0 = op.xi * 0.0;
  obs.reset(w0, v0);
  Measurement m;
  m.theta = 0.3;
  m.theta_d = 0.8;
  m.w_tip = 0.001;
  m.w_tip_d = -0.01;
  m.theta_dd = 1.0;
  long n = 0;
  {
    Armed a;
    for (int k = 0; k < 1000; ++k) {
      m.theta += 1e-3 * m.theta_d;
      if (obs.step(m, 2.0, -1.0) != ObserverStatus::Ok) return -1;
    }
    m.w_tip = std::nan("");
    (void)obs.step(m, 2.0, -1.0);  // the rejection path too
    n = a.count();
  }
  return n;
}
}  // namespace

TEST(RealTime, CounterSeesAllocations) {
  Armed a;
  auto* p = new int(3);
  delete p;
  EXPECT_EQ(a.count(), 2);  // the counter itself works
}

TEST(RealTime, ObserverStepDoesNotAllocateDynamicSize) {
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
  const Model model;
  const ChebyshevOperator<double, 20> op(1.0);
  PdeObserver<double, 20> obs(model, op);
  obs.configure(ObserverSettings{}, 1e-3);
  EXPECT_EQ(steps_allocations(obs, op), 0);
  static_assert(noexcept(obs.step(Measurement{}, 0.0, 0.0)), "step() must be noexcept");
}
