#pragma once
/// @file ranges.hpp
/// The declared range of one numeric setting, written once: next to the settings struct of the
/// block that owns it (e.g. control/mpoc.hpp, observer/pde_observer.hpp). The block checks the
/// declaration at configure() (a library user without the YAML loader gets the same named
/// error), the configuration validator checks the same declaration with the file's value, and a
/// test compares every declaration with the "valid" column of docs/config.md (docs/config.md,
/// "Checking"). A Range holds its key as pointers to text that outlives the visit (literals, or
/// the caller's prefix), so declaring and testing ranges never allocates; the messages do.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace flexarm {

/// prefix + key (the config key) in lo..hi; an open side excludes its bound, an infinite bound is
/// always open, so a declared range also requires a finite value. note: what a special value
/// means ("0: unchecked"), part of the message. prefix: "" or e.g. "sensors.filter.w_tip" for a
/// block whose keys repeat per channel.
struct Range {
  const char* key = "";
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;
  const char* note = nullptr;
  const char* prefix = "";

  /// the full config key (allocates)
  std::string name() const { return std::string(prefix) + key; }
  bool above_lo(double v) const noexcept { return lo_open ? v > lo : v >= lo; }
  bool below_hi(double v) const noexcept { return hi_open ? v < hi : v <= hi; }
  /// false for NaN and, with an infinite bound, for that infinity
  bool contains(double v) const noexcept { return above_lo(v) && below_hi(v); }
  bool has_lo() const noexcept { return lo > -std::numeric_limits<double>::infinity(); }
  bool has_hi() const noexcept { return hi < std::numeric_limits<double>::infinity(); }
};

/// key >= lo
inline Range at_least(const char* key, double lo, const char* note = nullptr) {
  return {key, lo, std::numeric_limits<double>::infinity(), false, true, note};
}
/// key > lo
inline Range above(const char* key, double lo, const char* note = nullptr) {
  return {key, lo, std::numeric_limits<double>::infinity(), true, true, note};
}
/// key in [lo, hi]
inline Range closed(const char* key, double lo, double hi, const char* note = nullptr) {
  return {key, lo, hi, false, false, note};
}
/// any finite value
inline Range finite(const char* key) { return {key}; }
/// r with its key read as prefix + key
inline Range prefixed(Range r, const char* prefix) {
  r.prefix = prefix;
  return r;
}

/// The shortest text that reads back as v (integral values as integers: 4500, not 4.5e+03).
std::string shortest_number(double v);

/// "> 0", ">= 1", "< 1", "in (0, 1]", "finite": the range as docs/config.md writes it.
std::string range_text(const Range& r);

/// "must be in [1, 5] (got 6, not <= 5)", "must be finite and >= 0 (0: unchecked) (got -1)": the
/// message for a value outside r, without the key (the caller names it).
std::string range_message(const Range& r, double v);

/// Throws std::invalid_argument "KEY must be ..." for a value outside r.
void check_range(const Range& r, double v);

/// The callback of a block's visit_ranges(settings, f) that throws for the first value outside.
struct CheckRange {
  void operator()(const Range& r, double v) const { check_range(r, v); }
};

}  // namespace flexarm
