// Fuzz target: the identification data reader (read_run_data, the CSV of a recorded run).
// The first byte selects with_w3 (bit 0); the rest is the file.
// Properties: any file either reads or throws DataError; an accepted file has >= 2 rows, equal
// column lengths, finite values, strictly increasing t.
#include <cmath>
#include <cstdint>

#include "flexarm/identify/identification.hpp"
#include "flexarm/io/input_table.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool with_w3 = (data[0] & 1) != 0;
  const std::string& path = flexarm_fuzz::write_scratch(data + 1, size - 1);
  flexarm::RunData d;
  try {
    d = flexarm::read_run_data(path, with_w3);
  } catch (const flexarm::DataError&) {
    return 0;
  }
  const std::size_t n = d.t.size();
  if (n < 2) flexarm_fuzz::property_failed("fewer than 2 rows accepted");
  const std::vector<double>* cols[] = {&d.t, &d.tau, &d.F_b, &d.theta, &d.w_tip};
  for (const auto* c : cols) {
    if (c->size() != n) flexarm_fuzz::property_failed("columns of different lengths");
    for (double v : *c)
      if (!std::isfinite(v)) flexarm_fuzz::property_failed("non-finite value accepted");
  }
  if (with_w3 != (d.w3_tip.size() == n)) flexarm_fuzz::property_failed("w3_tip column read iff with_w3");
  for (std::size_t i = 1; i < n; ++i)
    if (!(d.t[i] > d.t[i - 1])) flexarm_fuzz::property_failed("t not strictly increasing");
  return 0;
}
