#pragma once
/// @file input_table.hpp
/// CSV tables with a header line: the open-loop input table (inputs.file: columns t,tau,F_b)
/// and, through the same reader, recorded runs for `flexarm-sim identify`.
/// The input table is interpolated linearly and held constant outside its time range.
#include <stdexcept>
#include <string>
#include <vector>

namespace flexarm {

/// A data-file problem (missing column, bad cell, non-monotonic time). what() reads
/// `FILE:LINE: column NAME: problem`; file(), line() (1-based, 0 if none) and column() ("" if
/// none) give the parts.
class DataError : public std::runtime_error {
 public:
  DataError(const std::string& message, std::string file, long line = 0, std::string column = {})
      : std::runtime_error(message), file_(std::move(file)), line_(line), column_(std::move(column)) {}
  const std::string& file() const noexcept { return file_; }
  long line() const noexcept { return line_; }
  const std::string& column() const noexcept { return column_; }

 private:
  std::string file_;
  long line_ = 0;
  std::string column_;
};

/// Named numeric columns of a CSV file.
struct CsvColumns {
  std::string path;
  std::vector<std::string> names;             ///< the requested columns, in request order
  std::vector<std::vector<double>> columns;   ///< one vector per requested column
  std::vector<long> lines;                    ///< file line of every data row
  /// the column called name (std::out_of_range if it was not requested)
  const std::vector<double>& operator[](const std::string& name) const;
  std::size_t rows() const noexcept { return lines.size(); }
};

/// Reads the columns `required` (must all be in the header; other columns are ignored and
/// need not be numeric) and, if present, `optional`, from a CSV file with a header line.
/// Every row must have as many cells as the header; every requested cell must be a finite
/// number; `time_column` (if not empty, it must be among the requested columns) must be
/// strictly increasing. Blank lines are skipped. Throws DataError naming the file, the line
/// and the column; at least one data row is required.
CsvColumns read_csv_columns(const std::string& path, const std::vector<std::string>& required,
                            const std::vector<std::string>& optional = {}, const std::string& time_column = "t");

class InputTable {
 public:
  /// Reads and validates the file; throws DataError (a std::runtime_error) naming the file,
  /// line and problem.
  static InputTable read(const std::string& path);
  /// (tau, F_b) at time t (linear interpolation, held outside the table; zero for an empty
  /// table). O(log n), no allocation: RT-safe.
  void at(double t, double& tau, double& F_b) const noexcept;
  bool empty() const noexcept { return t_.empty(); }
  std::vector<double> t_, tau_, F_b_;
};

}  // namespace flexarm
