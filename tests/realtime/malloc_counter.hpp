#pragma once
// Counting of every heap allocation of this executable (malloc level: Eigen's storage and
// operator new both end there). Implemented in malloc_counter.cpp by interposing glibc's
// malloc family; elsewhere FLEXARM_MALLOC_COUNTING is 0 and tests skip.
#include <atomic>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define FLEXARM_MALLOC_COUNTING 1
#else
#define FLEXARM_MALLOC_COUNTING 0
#endif

namespace flexarm_test {
extern std::atomic<bool> g_malloc_armed;
extern std::atomic<long> g_mallocs;

/// Counts the allocations made while it is alive.
struct MallocArmed {
  MallocArmed() {
    g_mallocs = 0;
    g_malloc_armed = true;
  }
  ~MallocArmed() { g_malloc_armed = false; }
  long count() const { return g_mallocs.load(); }
};
}  // namespace flexarm_test
