// The range messages (numerics/ranges.hpp), compiled once: every block's configure() and the
// configuration validator use them.
#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

std::string shortest_number(double v) {
  char buf[64];
  if (v == std::floor(v) && std::fabs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string range_text(const Range& r) {
  const std::string lo = shortest_number(r.lo), hi = shortest_number(r.hi);
  if (r.has_lo() && r.has_hi()) return std::string("in ") + (r.lo_open ? "(" : "[") + lo + ", " + hi + (r.hi_open ? ")" : "]");
  if (r.has_lo()) return (r.lo_open ? "> " : ">= ") + lo;
  if (r.has_hi()) return (r.hi_open ? "< " : "<= ") + hi;
  return "finite";
}

std::string range_message(const Range& r, double v) {
  std::string m = std::string("must be ") + (r.has_lo() != r.has_hi() ? "finite and " : "") + range_text(r);
  if (r.note) m += std::string(" (") + r.note + ")";
  m += " (got " + shortest_number(v);
  if (r.has_lo() && r.has_hi() && !std::isnan(v)) {
    if (!r.above_lo(v))
      m += std::string(", not ") + (r.lo_open ? "> " : ">= ") + shortest_number(r.lo);
    else if (!r.below_hi(v))
      m += std::string(", not ") + (r.hi_open ? "< " : "<= ") + shortest_number(r.hi);
  }
  return m + ")";
}

void check_range(const Range& r, double v) {
  if (!r.contains(v)) throw std::invalid_argument(r.name() + " " + range_message(r, v));
}

}  // namespace flexarm
