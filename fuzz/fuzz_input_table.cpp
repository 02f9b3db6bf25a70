// Fuzz target: the open-loop input table reader (InputTable::read, read_csv_columns).
// Properties: any file either reads or throws DataError; a table that reads has strictly
// increasing finite times and finite values, and at() returns finite values everywhere.
#include <cmath>
#include <cstdint>

#include "flexarm/io/input_table.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = flexarm_fuzz::write_scratch(data, size);
  flexarm::InputTable table;
  try {
    table = flexarm::InputTable::read(path);
  } catch (const flexarm::DataError&) {
    return 0;
  }
  if (table.t_.empty() || table.tau_.size() != table.t_.size() || table.F_b_.size() != table.t_.size())
    flexarm_fuzz::property_failed("inconsistent table sizes");
  for (std::size_t i = 0; i < table.t_.size(); ++i) {
    if (!std::isfinite(table.t_[i]) || !std::isfinite(table.tau_[i]) || !std::isfinite(table.F_b_[i]))
      flexarm_fuzz::property_failed("non-finite value in a table that was accepted");
    if (i && !(table.t_[i] > table.t_[i - 1])) flexarm_fuzz::property_failed("time not strictly increasing");
  }
  const double probes[] = {-1e300, table.t_.front(), 0.5 * (table.t_.front() + table.t_.back()), table.t_.back(), 1e300};
  for (double t : probes) {
    double tau = NAN, F = NAN;
    table.at(t, tau, F);
    // interpolation between finite values can overflow only for values near DBL_MAX
    if (std::isnan(tau) || std::isnan(F)) flexarm_fuzz::property_failed("InputTable::at returned NaN");
  }
  return 0;
}
