#pragma once
/// @file measurement_limits.hpp
/// Plausibility limits of the real-time path (config section faults.*, docs/hardening.md).
///
/// A measurement outside the limits is treated like a non-finite one: the MPOC controller
/// returns its safe command (hold, or zero torque and force) with fault 4, the PDE observer
/// rejects the sample (ObserverStatus::RejectedMeasurement, state unchanged). An estimate whose
/// deflection exceeds estimate_max is a diverged observer: the observer reports
/// ObserverStatus::Diverged and the controller, given that estimate, returns the safe command
/// with fault 5. A limit of 0 switches that check off. All checks are RT-safe (noexcept, O(1)
/// or O(N), no allocation).
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "flexarm/numerics/ranges.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

struct FaultLimits {
  double theta_max = 100.0;    ///< faults.theta_max [rad]: largest plausible |theta|
  double theta_d_max = 1000.0; ///< faults.theta_d_max [rad/s]: largest plausible |theta_t|
  double w_tip_max = 0.5;      ///< faults.w_tip_max: largest plausible |w(l)|, as a fraction of plant.length
  double w_tip_d_max = 100.0;  ///< faults.w_tip_d_max [m/s]: largest plausible |w_t(l)|
  double estimate_max = 0.5;   ///< faults.estimate_max: largest |w_hat| over the nodes, fraction of plant.length
};

/// The declared range of each limit (faults.*): f(range, value) for every one.
template <class F>
void visit_ranges(const FaultLimits& l, F&& f) {
  const char* unchecked = "0: unchecked";
  f(at_least("faults.theta_max", 0, unchecked), l.theta_max);
  f(at_least("faults.theta_d_max", 0, unchecked), l.theta_d_max);
  f(at_least("faults.w_tip_max", 0, unchecked), l.w_tip_max);
  f(at_least("faults.w_tip_d_max", 0, unchecked), l.w_tip_d_max);
  f(at_least("faults.estimate_max", 0, unchecked), l.estimate_max);
}

/// Each limit in its range; throws std::invalid_argument naming the config key. Not RT.
inline void validate_fault_limits(const FaultLimits& f) { visit_ranges(f, CheckRange{}); }

/// |x| <= limit (limit 0: unchecked); false for NaN. RT-safe.
inline bool within_limit(double x, double limit) noexcept { return limit == 0 || std::fabs(x) <= limit; }

/// theta and theta_t within the limits (what the controller reads). RT-safe.
inline bool hub_in_range(const Measurement& m, const FaultLimits& f) noexcept {
  return within_limit(m.theta, f.theta_max) && within_limit(m.theta_d, f.theta_d_max);
}

/// theta, theta_t, w(l), w_t(l) within the limits (what the observer reads); length = plant.length. RT-safe.
inline bool measurement_in_range(const Measurement& m, const FaultLimits& f, double length) noexcept {
  return hub_in_range(m, f) && within_limit(m.w_tip, f.w_tip_max * length) && within_limit(m.w_tip_d, f.w_tip_d_max);
}

/// Largest |w_hat| within estimate_max * length (a diverged estimate otherwise). RT-safe.
template <typename V>
bool estimate_in_range(const V& w_hat, const FaultLimits& f, double length) noexcept {
  if (f.estimate_max == 0 || w_hat.size() == 0) return true;
  return w_hat.cwiseAbs().maxCoeff() <= f.estimate_max * length;
}

}  // namespace flexarm
