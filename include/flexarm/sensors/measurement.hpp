#pragma once
/// @file measurement.hpp
/// The measured quantities (Remark 10): theta, thd, w(l), w_t(l), w'''(l).
/// Real-time header: it knows nothing of the simulated plant (reading a Plant is simulation
/// side, loop/plant_sensing.hpp).
#include <cmath>

#include "flexarm/numerics/ranges.hpp"
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

/// sampling.period T [s]: one measurement, one observer and one controller step every T.
inline Range sampling_period_range() { return above("sampling.period", 0); }

struct Measurement {
  double theta = 0, theta_d = 0, w_tip = 0, w_tip_d = 0, w3_tip = 0;
  /// joint acceleration, when a sensor provides it (NaN otherwise); used by the observer's
  /// `observer.joint_acceleration: measured` option only
  double theta_dd = std::nan("");
};

/// Multiplicative measurement noise of one sample, q_hat = f q per quantity (Section 5:
/// f = bias + sigma N(0, 1)); all ones = no noise. Drawn by SensorModel::draw_noise().
struct NoiseFactors {
  double theta = 1, theta_d = 1, w_tip = 1, w_tip_d = 1, w3_tip = 1;
};

/// m <- f m, quantity by quantity. RT-safe.
inline void apply_noise(Measurement& m, const NoiseFactors& f) noexcept {
  m.theta *= f.theta;
  m.theta_d *= f.theta_d;
  m.w_tip *= f.w_tip;
  m.w_tip_d *= f.w_tip_d;
  m.w3_tip *= f.w3_tip;
}

/// The exact measurement from a plant state vector y = [theta, w(N), thd, v(N), ...] (what a law
/// evaluated inside the plant residual sees). RT-safe.
template <typename Vec>
Measurement measurement_from_state(const SpatialOperator<double>& op, const Vec& y) noexcept {
  const int n = op.dofs();
  Measurement m;
  m.theta = y(0);
  m.theta_d = y(n + 1);
  m.w_tip = y(n);
  m.w_tip_d = y(2 * n + 1);
  m.w3_tip = op.tip_third_derivative(y.segment(1, n));
  return m;
}

}  // namespace flexarm
