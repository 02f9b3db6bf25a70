#pragma once
/// @file actuator_path.hpp
/// Simulation side: from the controller's command to what the plant receives. Saturation
/// (control/actuator_limits.hpp) then the input disturbance of (71), B (u + d) with
/// d = ratio u + additive (disturbance.input_ratio, disturbance.tau, disturbance.F_b; Section 5:
/// 0.02 u). Used by every loop mode; the continuous laws apply it inside the plant residual
/// (no rate limit there: it acts per sample).
#include "flexarm/control/actuator_limits.hpp"

namespace flexarm {

/// d = ratio u + additive: what the plant receives for the delivered command u.
struct InputDisturbance {
  double ratio = 0, tau_add = 0, F_add = 0;
  void apply(double tau, double F_b, double& tau_plant, double& F_plant) const noexcept {
    tau_plant = (1 + ratio) * tau + tau_add;
    F_plant = (1 + ratio) * F_b + F_add;
  }
};

/// Saturation then disturbance (no rate limit). Returns the saturation bits 1 (tau), 2 (F_b);
/// tau and F_b are replaced by the saturated command.
struct ActuatorPath {
  double tau_max = 0, F_max = 0, ratio = 0, tau_add = 0, F_add = 0;
  int apply(double& tau, double& F_b, double& tau_plant, double& F_plant) const noexcept {
    const int sat = ActuatorLimits(ActuatorLimitSettings{tau_max, F_max, 0, 0}, 0).saturate(tau, F_b);
    InputDisturbance{ratio, tau_add, F_add}.apply(tau, F_b, tau_plant, F_plant);
    return sat;
  }
};

}  // namespace flexarm
