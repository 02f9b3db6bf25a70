#include "flexarm/io/input_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace flexarm {

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}
std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}
}  // namespace

const std::vector<double>& CsvColumns::operator[](const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return columns[i];
  throw std::out_of_range(path + ": column '" + name + "' was not read");
}

CsvColumns read_csv_columns(const std::string& path, const std::vector<std::string>& required,
                            const std::vector<std::string>& optional, const std::string& time_column) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open file", path);
  std::string line;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!trim(line).empty()) break;
  }
  if (trim(line).empty()) throw DataError(path + ": empty file (expected a header with " + join(required) + ")", path);
  CsvColumns out;
  out.path = path;
  std::vector<int> index;
  std::size_t ncols = 0;
  {
    const auto h = split(line);
    ncols = h.size();
    auto find = [&](const std::string& name) {
      for (std::size_t i = 0; i < h.size(); ++i)
        if (h[i] == name) return static_cast<int>(i);
      return -1;
    };
    std::string missing, first_missing;
    for (const auto& name : required) {
      const int i = find(name);
      if (i < 0) {
        missing += " " + name;
        if (first_missing.empty()) first_missing = name;
      }
      out.names.push_back(name);
      index.push_back(i);
    }
    if (!missing.empty())
      throw DataError(path + ":" + std::to_string(lineno) + ": missing column(s):" + missing + " (header must contain " +
                          join(required) + ")",
                      path, lineno, first_missing);
    for (const auto& name : optional) {
      const int i = find(name);
      if (i < 0) continue;
      out.names.push_back(name);
      index.push_back(i);
    }
  }
  out.columns.resize(out.names.size());
  int tcol = -1;
  for (std::size_t k = 0; k < out.names.size(); ++k)
    if (out.names[k] == time_column) tcol = static_cast<int>(k);
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const auto c = split(line);
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    if (c.size() != ncols)
      throw DataError(where + "expected " + std::to_string(ncols) + " cells, got " + std::to_string(c.size()), path, lineno);
    for (std::size_t k = 0; k < out.names.size(); ++k) {
      const std::string& s = c[index[k]];
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
        throw DataError(where + "column " + out.names[k] + ": not a finite number: '" + s + "'", path, lineno, out.names[k]);
      if (static_cast<int>(k) == tcol && !out.columns[k].empty() && !(v > out.columns[k].back()))
        throw DataError(where + "column " + time_column + ": time must be strictly increasing (" + g17(v) + " after " +
                            g17(out.columns[k].back()) + ")",
                        path, lineno, time_column);
      out.columns[k].push_back(v);
    }
    out.lines.push_back(lineno);
  }
  if (out.lines.empty()) throw DataError(path + ": no data rows", path);
  return out;
}

InputTable InputTable::read(const std::string& path) {
  const CsvColumns c = read_csv_columns(path, {"t", "tau", "F_b"});
  InputTable tab;
  tab.t_ = c["t"];
  tab.tau_ = c["tau"];
  tab.F_b_ = c["F_b"];
  return tab;
}

void InputTable::at(double t, double& tau, double& F_b) const noexcept {
  if (t_.empty()) {
    tau = F_b = 0;
    return;
  }
  if (t <= t_.front()) {
    tau = tau_.front();
    F_b = F_b_.front();
    return;
  }
  if (t >= t_.back()) {
    tau = tau_.back();
    F_b = F_b_.back();
    return;
  }
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - t_.begin());
  const double a = (t - t_[i - 1]) / (t_[i] - t_[i - 1]);
  tau = tau_[i - 1] + a * (tau_[i] - tau_[i - 1]);
  F_b = F_b_[i - 1] + a * (F_b_[i] - F_b_[i - 1]);
}

}  // namespace flexarm
