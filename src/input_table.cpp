#include "flexarm/io/input_table.hpp"

#include <algorithm>
#include <cmath>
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
}  // namespace

InputTable InputTable::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("inputs.file: cannot open '" + path + "'");
  std::string line;
  long lineno = 0;
  int ct = -1, ctau = -1, cf = -1;
  std::size_t ncols = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!trim(line).empty()) break;
  }
  if (trim(line).empty()) throw std::runtime_error(path + ": empty file (expected header t,tau,F_b)");
  {
    const auto h = split(line);
    ncols = h.size();
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (h[i] == "t") ct = (int)i;
      if (h[i] == "tau") ctau = (int)i;
      if (h[i] == "F_b") cf = (int)i;
    }
    std::string missing;
    if (ct < 0) missing += " t";
    if (ctau < 0) missing += " tau";
    if (cf < 0) missing += " F_b";
    if (!missing.empty())
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": missing column(s):" + missing + " (header must contain t,tau,F_b)");
  }
  InputTable tab;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const auto c = split(line);
    if (c.size() != ncols)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(ncols) + " cells, got " +
                               std::to_string(c.size()));
    auto num = [&](int col, const char* name) {
      const std::string& s = c[col];
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": column " + name + ": not a finite number: '" + s + "'");
      return v;
    };
    const double t = num(ct, "t");
    if (!tab.t_.empty() && !(t > tab.t_.back()))
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": time column must be strictly increasing (" +
                               std::to_string(t) + " after " + std::to_string(tab.t_.back()) + ")");
    tab.t_.push_back(t);
    tab.tau_.push_back(num(ctau, "tau"));
    tab.F_b_.push_back(num(cf, "F_b"));
  }
  if (tab.t_.empty()) throw std::runtime_error(path + ": no data rows");
  return tab;
}

void InputTable::at(double t, double& tau, double& F_b) const {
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
