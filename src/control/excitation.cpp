#include "flexarm/control/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace flexarm {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}
bool finite_all(std::initializer_list<double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}
}  // namespace

std::vector<double> multisine_frequencies(const MultisineConfig& c) {
  if (!c.frequencies.empty()) return c.frequencies;
  std::vector<double> f;
  if (c.count < 1) return f;
  if (c.count == 1) return {c.f_min};
  for (int k = 0; k < c.count; ++k) f.push_back(c.f_min + (c.f_max - c.f_min) * k / (c.count - 1));
  return f;
}

Excitation Excitation::chirp(const ChirpConfig& c, double tau0, double F0) {
  require(finite_all({c.amplitude_tau, c.amplitude_F_b, c.f0, c.f1, c.duration, tau0, F0}),
          "inputs.chirp: all values must be finite");
  visit_ranges(c, CheckRange{});
  Excitation e;
  e.type_ = Type::Chirp;
  e.tau0_ = tau0;
  e.F0_ = F0;
  e.a_tau_ = c.amplitude_tau;
  e.a_F_ = c.amplitude_F_b;
  e.f0_ = c.f0;
  e.f1_ = c.f1;
  e.duration_ = c.duration;
  return e;
}

Excitation Excitation::multisine(const MultisineConfig& c, double tau0, double F0) {
  require(finite_all({c.amplitude_tau, c.amplitude_F_b, c.f_min, c.f_max, tau0, F0}),
          "inputs.multisine: all values must be finite");
  if (c.frequencies.empty()) {
    visit_ranges(c, CheckRange{});
    require(c.f_max >= c.f_min, "inputs.multisine.f_max must be >= inputs.multisine.f_min");
  }
  for (double f : c.frequencies)
    require(std::isfinite(f) && f > 0, "inputs.multisine.frequencies must all be finite and > 0");
  Excitation e;
  e.type_ = Type::Multisine;
  e.tau0_ = tau0;
  e.F0_ = F0;
  e.a_tau_ = c.amplitude_tau;
  e.a_F_ = c.amplitude_F_b;
  e.f_ = multisine_frequencies(c);
  std::mt19937_64 gen(c.seed);
  // uniform in [0, 1) from the top 53 bits: the same phases with every standard library
  auto uniform = [&gen]() { return static_cast<double>(gen() >> 11) * 0x1.0p-53; };
  for (std::size_t k = 0; k < e.f_.size(); ++k) e.ph_tau_.push_back(kTwoPi * uniform());
  for (std::size_t k = 0; k < e.f_.size(); ++k) e.ph_F_.push_back(kTwoPi * uniform());
  return e;
}

void Excitation::at(double t, double& tau, double& F_b) const noexcept {
  tau = tau0_;
  F_b = F0_;
  if (type_ == Type::Chirp) {
    if (t < 0 || t > duration_) return;
    const double s = std::sin(kTwoPi * (f0_ * t + 0.5 * (f1_ - f0_) * t * t / duration_));
    tau += a_tau_ * s;
    F_b += a_F_ * s;
    return;
  }
  for (std::size_t k = 0; k < f_.size(); ++k) {
    const double wt = kTwoPi * f_[k] * t;
    tau += a_tau_ * std::sin(wt + ph_tau_[k]);
    F_b += a_F_ * std::sin(wt + ph_F_[k]);
  }
}

double Excitation::instantaneous_frequency(double t) const noexcept {
  if (type_ != Type::Chirp || t < 0 || t > duration_) return 0.0;
  return f0_ + (f1_ - f0_) * t / duration_;
}

double Excitation::max_frequency() const noexcept {
  if (type_ == Type::Chirp) return std::max(f0_, f1_);
  return f_.empty() ? 0.0 : *std::max_element(f_.begin(), f_.end());
}

}  // namespace flexarm
