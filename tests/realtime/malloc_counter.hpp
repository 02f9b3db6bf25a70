#pragma once
// Counting of every heap allocation and deallocation of this executable (malloc level: Eigen's
// storage and operator new both end there; free; and the replaced global operator new/delete,
// counted separately). Implemented in malloc_counter.cpp by interposing glibc's malloc family;
// elsewhere FLEXARM_MALLOC_COUNTING is 0 and tests skip.
#include <atomic>
#include <cmath>

#include "flexarm/sensors/measurement.hpp"
#include "flexarm/observer/pde_observer.hpp"

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define FLEXARM_MALLOC_COUNTING 1
#else
#define FLEXARM_MALLOC_COUNTING 0
#endif

namespace flexarm_test {
extern std::atomic<bool> g_malloc_armed;
extern std::atomic<long> g_mallocs;   ///< malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign
extern std::atomic<long> g_frees;     ///< free of a non-null pointer
extern std::atomic<long> g_news;      ///< replaced global operator new (all forms)
extern std::atomic<long> g_deletes;   ///< replaced global operator delete of a non-null pointer

/// Counts the allocations (and deallocations) made while it is alive.
struct MallocArmed {
  MallocArmed() {
    g_mallocs = 0;
    g_frees = 0;
    g_news = 0;
    g_deletes = 0;
    g_malloc_armed = true;
  }
  ~MallocArmed() { g_malloc_armed = false; }
  /// malloc-level allocations (operator new ends here too)
  long count() const { return g_mallocs.load(); }
  long frees() const { return g_frees.load(); }
  long news() const { return g_news.load(); }
  long deletes() const { return g_deletes.load(); }
  /// every heap event: allocations, deallocations, operator new and delete
  long total() const { return count() + frees() + news() + deletes(); }
};

/// Allocations made by an observer over 1000 steps with a moving measurement plus one rejected
/// (non-finite) measurement; `count_reset` includes the reset() to a deflected profile.
template <typename Obs, typename Op>
long observer_step_mallocs(Obs& obs, const Op& op, bool count_reset) {
  typename Obs::DofVector w0 = op.xi.cwiseAbs2() * 0.01, v0 = op.xi * 0.0;
  flexarm::Measurement m;
  m.theta = 0.3;
  m.theta_d = 0.8;
  m.w_tip = 0.001;
  m.w_tip_d = -0.01;
  m.theta_dd = 1.0;
  if (!count_reset) obs.reset(w0, v0);
  MallocArmed a;
  if (count_reset) obs.reset(w0, v0);
  for (int k = 0; k < 1000; ++k) {
    m.theta += 1e-3 * m.theta_d;
    if (obs.step(m, 2.0, -1.0) != flexarm::ObserverStatus::Ok) return -1;
  }
  m.w_tip = std::nan("");
  (void)obs.step(m, 2.0, -1.0);  // the rejection path too
  (void)obs.w_hat();
  (void)obs.w_tip_hat();
  return a.total();  // allocations, frees, operator new and delete
}
}  // namespace flexarm_test
