#pragma once
// Force-included (-include) into every translation unit of flexarm_realtime_tests, before any
// Eigen header. EIGEN_RUNTIME_NO_MALLOC (set on that target only) makes Eigen check
// Eigen::internal::is_malloc_allowed() on each of its heap allocations; the check is an
// eigen_assert, which a Release build (NDEBUG) compiles out, so eigen_assert is redefined here to
// a check that stays on and counts failures (flexarm_test::eigen_assert_failures()) instead of
// aborting. All other Eigen assertions (index bounds, size agreement) are counted too.
namespace flexarm_test {
void eigen_assert_failed(const char* expr, const char* file, int line) noexcept;
long eigen_assert_failures() noexcept;
void reset_eigen_assert_failures() noexcept;
}  // namespace flexarm_test
#ifndef eigen_assert
#define eigen_assert(x) ((x) ? static_cast<void>(0) : ::flexarm_test::eigen_assert_failed(#x, __FILE__, __LINE__))
#endif
