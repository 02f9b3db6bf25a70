// glibc malloc interposition for the real-time test executable (see malloc_counter.hpp).
#include "malloc_counter.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

// the counters exist in every build; they stay 0 where nothing is interposed (below)
namespace flexarm_test {
std::atomic<bool> g_malloc_armed{false};
std::atomic<long> g_mallocs{0};
std::atomic<long> g_frees{0};
std::atomic<long> g_news{0};
std::atomic<long> g_deletes{0};
}  // namespace flexarm_test

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define FLEXARM_MALLOC_COUNTING 1
namespace {
using flexarm_test::g_malloc_armed;
using flexarm_test::g_mallocs;
inline void count_malloc() {
  if (g_malloc_armed.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
}
inline void count(std::atomic<long>& c) {
  if (g_malloc_armed.load(std::memory_order_relaxed)) c.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  count_malloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  count_malloc();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  count_malloc();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t a, std::size_t n) {
  count_malloc();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count_malloc();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count_malloc();
  if (a % sizeof(void*) != 0 || (a & (a - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(a, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
// deallocations too: a real-time step must not free either (free(nullptr) is not counted)
void free(void* p) {
  if (p) count(flexarm_test::g_frees);
  __libc_free(p);
}
}  // extern "C"

// Replaced global operator new / delete (all forms): counted separately from malloc, so that a
// C++ allocation is seen even if a standard library did not route operator new through malloc.
// They forward to the (counted) malloc / free above.
namespace {
void* counted_new(std::size_t n) {
  count(flexarm_test::g_news);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* counted_new_aligned(std::size_t n, std::size_t a) {
  count(flexarm_test::g_news);
  void* p = nullptr;
  if (posix_memalign(&p, a < sizeof(void*) ? sizeof(void*) : a, n ? n : 1) == 0) return p;
  throw std::bad_alloc();
}
void counted_delete(void* p) noexcept {
  if (p) count(flexarm_test::g_deletes);
  std::free(p);
}
}  // namespace
void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_new(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_new(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return counted_new_aligned(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_new_aligned(n, static_cast<std::size_t>(a)); }
void operator delete(void* p) noexcept { counted_delete(p); }
void operator delete[](void* p) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
#else
// no interposition (sanitizer builds: ASan owns malloc); the counters stay 0, and the
// counting tests skip themselves (FLEXARM_MALLOC_COUNTING is 0 in malloc_counter.hpp)
#endif

// eigen_guard.hpp: counted Eigen assertion failures (the EIGEN_RUNTIME_NO_MALLOC guard among them)
#include <cstdio>
namespace flexarm_test {
namespace {
std::atomic<long> g_eigen_assert_failures{0};
}
void eigen_assert_failed(const char* expr, const char* file, int line) noexcept {
  if (g_eigen_assert_failures.fetch_add(1) < 5) std::fprintf(stderr, "eigen_assert failed: %s (%s:%d)\n", expr, file, line);
}
long eigen_assert_failures() noexcept { return g_eigen_assert_failures.load(); }
void reset_eigen_assert_failures() noexcept { g_eigen_assert_failures = 0; }
}  // namespace flexarm_test
