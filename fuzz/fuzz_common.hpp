#pragma once
// Helpers shared by the fuzz targets (fuzz/README in docs/hardening.md).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace flexarm_fuzz {

/// The file readers take a path: the input is written to one private temporary file per process
/// (under $TMPDIR or /tmp), rewritten on every call and removed at exit.
inline const std::string& scratch_path() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    std::string tmpl = std::string(dir && *dir ? dir : "/tmp") + "/flexarm_fuzz_XXXXXX";
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) std::abort();
    ::close(fd);
    static std::string keep = tmpl;
    std::atexit([] { std::remove(keep.c_str()); });
    return tmpl;
  }();
  return path;
}

inline const std::string& write_scratch(const std::uint8_t* data, std::size_t size) {
  const std::string& p = scratch_path();
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return p;
}

/// A property the target checks failed: report and abort (libFuzzer records a crash).
[[noreturn]] inline void property_failed(const char* what) {
  std::fprintf(stderr, "fuzz property violated: %s\n", what);
  std::abort();
}

}  // namespace flexarm_fuzz
