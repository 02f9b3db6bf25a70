#pragma once
/// @file analog_filter.hpp
/// The analog anti-alias low-pass in front of a sampled channel (sensors.filter.*,
/// docs/sensors.md, "Anti-alias filters"): Butterworth or Bessel, order 1-4, cut-off f_c in Hz
/// (the -3 dB frequency for both families: a Bessel filter normalised by magnitude, scipy's
/// norm='mag'), unit DC gain.
///
/// Realisation: a cascade of sections with scaled states, one first-order section
/// w0 / (s + w0) for an odd order and one w0^2 / (s^2 + 2 zeta w0 s + w0^2) per pole pair, with
/// states (y, y' / w0) per pair, so that every entry of A is O(w0) and the exponential is well
/// conditioned (a companion form would mix w_c^4 ~ 1e12 with 1).
///
/// Simulation between samples: the filter is driven by the plant's channel, read at sub-steps h
/// and interpolated linearly in between (first-order hold); the step over h is exact for that
/// input: x+ = Phi x + Gamma0 u_k + Gamma1 (u_{k+1} - u_k), from one exponential of
/// [[A h, B h, 0], [0, 0, 1], [0, 0, 0]].
///
/// Block: input = the channel's value at the sub-step, output = the filtered value; state = the
/// section states (at most 4).
/// Real-time: analog_filter_model(), AnalogFilter::configure() allocate nothing large but may
/// throw (not real-time); reset(), step(), output() are noexcept and allocation-free (fixed-size
/// 4 x 4 storage).
#include <Eigen/Core>
#include <complex>
#include <string>

#include "flexarm/sensors/sensor_settings.hpp"

namespace flexarm {

/// The continuous state-space x' = A x + B u, y = C x of a filter (n states, the rest of the 4 x 4
/// storage zero).
struct AnalogFilterModel {
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  int n = 0;
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d B = Eigen::Vector4d::Zero();
  Eigen::RowVector4d C = Eigen::RowVector4d::Zero();
  /// the state at rest under a constant input u is steady * u (unit DC gain: C steady = 1)
  Eigen::Vector4d steady = Eigen::Vector4d::Zero();
};

/// The model of `s`. Throws std::invalid_argument naming `key` (e.g. "sensors.filter.w_tip") for
/// an order outside 1-4 or a cut-off that is not finite and > 0; type none gives n = 0. Not RT.
AnalogFilterModel analog_filter_model(const AnalogFilterSettings& s, const std::string& key = "sensors.filter");

/// The poles of `s` in rad/s (the prototype's poles scaled to the cut-off). Not RT.
Eigen::VectorXcd analog_filter_poles(const AnalogFilterSettings& s);

/// H(j 2 pi f) of `s` (1 for type none): the product of the sections' responses. Not RT.
std::complex<double> analog_filter_response(const AnalogFilterSettings& s, double f_hz);

/// Appends the active filters (filters[k] on output row k of C, k in SensorChannel order; C has
/// kSensorChannels rows) to x' = A x + B u, y = C x: each filter is driven by its channel's row,
/// and that row of C then reads the filter's output, so that the sampler of the augmented system
/// sees the filtered channel. The filter states follow x, channel by channel. With `rest`, also
/// the (n_f x kSensorChannels) map from constant outputs y to the filter states at rest under
/// them (z = rest y). Returns n_f. Throws as analog_filter_model (naming sensors.filter.<channel>).
/// Not RT (the design models: the LQG, flexarm-sim analyze).
int append_analog_filters(const AnalogFilterSettings* filters, Eigen::MatrixXd& A, Eigen::MatrixXd& B, Eigen::MatrixXd& C,
                          Eigen::MatrixXd* rest = nullptr);

/// One channel's filter, stepped at a fixed sub-step h.
class AnalogFilter {
 public:
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  /// Builds the model and its exact first-order-hold step over h. Throws std::invalid_argument
  /// naming `key` (see analog_filter_model) or for h not finite and > 0. Not RT.
  void configure(const AnalogFilterSettings& s, double h, const std::string& key = "sensors.filter");
  /// At rest under the constant input u (the state a filter powered on long ago holds). RT-safe.
  void reset(double u) noexcept {
    x_ = model_.steady * u;
    u_ = u;
  }
  /// Advances over h with the input going linearly from the last input to u, plus a second input
  /// n held constant over the sub-step (the sensor element's wideband noise, drawn once per
  /// sub-step: docs/sensors.md, "Anti-alias filters"); exact for u(t) = FOH(u_prev, u) + n.
  /// Returns the output at the end; an inactive filter returns u + n. RT-safe: noexcept,
  /// allocation-free.
  double step(double u, double n = 0) noexcept {
    if (model_.n == 0) {
      u_ = u;
      return u + n;
    }
    x_ = Phi_ * x_ + G0_ * (u_ + n) + G1_ * (u - u_);
    u_ = u;
    return output();
  }
  /// The output y = C x (the last input for an inactive filter). RT-safe.
  double output() const noexcept { return model_.n == 0 ? u_ : model_.C.dot(x_); }
  bool active() const noexcept { return model_.n > 0; }
  const AnalogFilterModel& model() const noexcept { return model_; }
  double substep() const noexcept { return h_; }

 private:
  AnalogFilterModel model_;
  Eigen::Matrix4d Phi_ = Eigen::Matrix4d::Identity();
  Eigen::Vector4d G0_ = Eigen::Vector4d::Zero(), G1_ = Eigen::Vector4d::Zero(), x_ = Eigen::Vector4d::Zero();
  double u_ = 0, h_ = 0;
};

}  // namespace flexarm
