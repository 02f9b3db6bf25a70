#pragma once
/// @file input_table.hpp
/// Open-loop input table (inputs.file): CSV with header `t,tau,F_b`, strictly increasing t.
/// Values are interpolated linearly and held constant outside the table's time range.
#include <string>
#include <vector>

namespace flexarm {

class InputTable {
 public:
  /// Reads and validates the file; throws std::runtime_error naming the file, line and problem.
  static InputTable read(const std::string& path);
  /// (tau, F_b) at time t. Not allocation-free-critical; O(log n).
  void at(double t, double& tau, double& F_b) const;
  bool empty() const noexcept { return t_.empty(); }
  std::vector<double> t_, tau_, F_b_;
};

}  // namespace flexarm
