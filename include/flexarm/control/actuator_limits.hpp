#pragma once
/// @file actuator_limits.hpp
/// What the actuators can do (actuators.*; 0 = unlimited): saturation |u| <= u_max, then a
/// per-sample slew limit |u_k - u_{k-1}| <= rate T on the saturated command, the actuators
/// starting from u = 0. Part of the real-time path: every sampled loop applies it to the
/// controller's command before the command is held and before the observer sees it.
///
/// Block: input = the controller's command, output = the command the actuators deliver and a bit
/// mask of the limits that acted (CSV column `saturated`: 1 tau_max, 2 F_max, 4 tau_rate_max,
/// 8 F_rate_max); state = the last delivered command (for the rate limit).
#include <cmath>

namespace flexarm {

struct ActuatorLimitSettings {
  double tau_max = 0.0;       ///< actuators.tau_max [N m]
  double F_max = 0.0;         ///< actuators.F_max [N]
  double tau_rate_max = 0.0;  ///< actuators.tau_rate_max [N m/s]
  double F_rate_max = 0.0;    ///< actuators.F_rate_max [N/s]
};

class ActuatorLimits {
 public:
  ActuatorLimits() = default;
  /// Not RT-relevant (no allocation, no throw): the limits and the sample period T of the rate limit.
  ActuatorLimits(const ActuatorLimitSettings& s, double T) noexcept : s_(s), T_(T) {}

  /// Saturation only (no state); returns bits 1 (tau), 2 (F_b). RT-safe.
  int saturate(double& tau, double& F_b) const noexcept {
    int sat = 0;
    if (s_.tau_max > 0 && std::abs(tau) > s_.tau_max) {
      tau = std::copysign(s_.tau_max, tau);
      sat |= 1;
    }
    if (s_.F_max > 0 && std::abs(F_b) > s_.F_max) {
      F_b = std::copysign(s_.F_max, F_b);
      sat |= 2;
    }
    return sat;
  }
  /// Saturation, then the slew limit; returns the bit mask. RT-safe.
  int apply(double& tau, double& F_b) noexcept {
    int sat = saturate(tau, F_b);
    if (rate_limited()) sat |= slew(tau, last_tau_, s_.tau_rate_max, 4) | slew(F_b, last_F_, s_.F_rate_max, 8);
    return sat;
  }
  /// Back to the actuators at rest (u = 0). RT-safe.
  void reset() noexcept { last_tau_ = last_F_ = 0; }
  bool rate_limited() const noexcept { return s_.tau_rate_max > 0 || s_.F_rate_max > 0; }
  const ActuatorLimitSettings& settings() const noexcept { return s_; }

 private:
  int slew(double& u, double& last, double rate, int bit) const noexcept {
    int b = 0;
    if (rate > 0) {
      const double d = rate * T_;
      if (u > last + d) {
        u = last + d;
        b = bit;
      } else if (u < last - d) {
        u = last - d;
        b = bit;
      }
    }
    last = u;
    return b;
  }

  ActuatorLimitSettings s_;
  double T_ = 0, last_tau_ = 0, last_F_ = 0;
};

}  // namespace flexarm
