#pragma once
/// @file excitation.hpp
/// Open-loop excitation signals for identification experiments (inputs.type chirp | multisine,
/// controller.type none). Both inputs are offset by the constants inputs.tau and inputs.F_b.
///
///  chirp    : linear sweep from f0 to f1 [Hz] over [0, duration], zero (offset only) afterwards,
///             u(t) = u0 + A sin(phi(t)),  phi(t) = 2 pi (f0 t + (f1 - f0) t^2 / (2 duration)),
///             instantaneous frequency phi'(t) / (2 pi) = f0 + (f1 - f0) t / duration;
///             tau and F_b follow the same sweep with amplitudes amplitude_tau, amplitude_F_b.
///  multisine: u(t) = u0 + A sum_k sin(2 pi f_k t + phi_k), A the amplitude of *each* component;
///             the frequencies are the list `frequencies` or, if that is empty, `count` values
///             spaced linearly from f_min to f_max; the phases are uniform in [0, 2 pi) from
///             std::mt19937_64(seed) (first the tau phases, then the F_b phases).
/// The closed loop samples the signal at t = nT and holds it over the period (zero-order hold).
/// at() is RT-safe (no allocation).
#include <cstdint>
#include <string>
#include <vector>

#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

struct ChirpConfig {
  double amplitude_tau = 1.0;  ///< inputs.chirp.amplitude_tau [N m]
  double amplitude_F_b = 0.0;  ///< inputs.chirp.amplitude_F_b [N]
  double f0 = 0.5;             ///< inputs.chirp.f0 start frequency [Hz]
  double f1 = 20.0;            ///< inputs.chirp.f1 end frequency [Hz]
  double duration = 1.0;       ///< inputs.chirp.duration [s]
};

struct MultisineConfig {
  double amplitude_tau = 1.0;        ///< inputs.multisine.amplitude_tau [N m] per component
  double amplitude_F_b = 0.0;        ///< inputs.multisine.amplitude_F_b [N] per component
  std::vector<double> frequencies;   ///< inputs.multisine.frequencies [Hz] (empty: f_min/f_max/count)
  double f_min = 1.0;                ///< inputs.multisine.f_min [Hz]
  double f_max = 20.0;               ///< inputs.multisine.f_max [Hz]
  int count = 8;                     ///< inputs.multisine.count
  std::uint64_t seed = 1;            ///< inputs.multisine.seed (random phases)
};

/// The declared range of the chirp's frequencies and duration (inputs.chirp.*; the Nyquist bound
/// depends on sampling.period: the configuration validator checks it): f(range, value) for each.
template <class F>
void visit_ranges(const ChirpConfig& c, F&& f) {
  f(at_least("inputs.chirp.f0", 0), c.f0);
  f(at_least("inputs.chirp.f1", 0), c.f1);
  f(above("inputs.chirp.duration", 0), c.duration);
}

/// The declared range of the generated frequency set's keys (inputs.multisine.f_min, count; used
/// when inputs.multisine.frequencies is empty).
template <class F>
void visit_ranges(const MultisineConfig& c, F&& f) {
  f(at_least("inputs.multisine.count", 1), c.count);
  f(above("inputs.multisine.f_min", 0), c.f_min);
}

class Excitation {
 public:
  enum class Type { Chirp, Multisine };
  /// Throws std::invalid_argument naming the key on bad settings.
  static Excitation chirp(const ChirpConfig& c, double tau0 = 0.0, double F0 = 0.0);
  static Excitation multisine(const MultisineConfig& c, double tau0 = 0.0, double F0 = 0.0);

  /// (tau, F_b) at time t
  void at(double t, double& tau, double& F_b) const noexcept;
  /// chirp: instantaneous frequency [Hz] at t (0 after the sweep); multisine: 0
  double instantaneous_frequency(double t) const noexcept;
  /// highest frequency in the signal [Hz]
  double max_frequency() const noexcept;

  Type type() const noexcept { return type_; }
  const std::vector<double>& frequencies() const noexcept { return f_; }
  const std::vector<double>& phases_tau() const noexcept { return ph_tau_; }
  const std::vector<double>& phases_F_b() const noexcept { return ph_F_; }

 private:
  Excitation() = default;
  Type type_ = Type::Chirp;
  double tau0_ = 0, F0_ = 0, a_tau_ = 0, a_F_ = 0;
  double f0_ = 0, f1_ = 0, duration_ = 1;  // chirp
  std::vector<double> f_, ph_tau_, ph_F_;   // multisine
};

/// The multisine frequencies of a config (the list, or count values from f_min to f_max).
std::vector<double> multisine_frequencies(const MultisineConfig& c);

}  // namespace flexarm
