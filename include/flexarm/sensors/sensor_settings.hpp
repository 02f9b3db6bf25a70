#pragma once
/// @file sensor_settings.hpp
/// The sensors' settings (sensors.*, with the anti-alias filters' sensors.filter.*) and their
/// declared ranges, apart from SensorModel and AnalogFilter (sensors/sensor_model.hpp,
/// sensors/analog_filter.hpp): what the configuration needs. No Eigen.
#include <cstdint>

#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

/// sensors.filter.<channel>.type: none | butterworth | bessel
enum class AnalogFilterType { None, Butterworth, Bessel };

/// One channel's filter (sensors.filter.<channel>.*).
struct AnalogFilterSettings {
  AnalogFilterType type = AnalogFilterType::None;  ///< sensors.filter.<channel>.type
  int order = 2;                                   ///< sensors.filter.<channel>.order: 1-4
  double cutoff_hz = 200;                          ///< sensors.filter.<channel>.cutoff [Hz]: the -3 dB frequency, > 0
  bool active() const noexcept { return type != AnalogFilterType::None; }
};

/// The declared range of a filter's numeric keys (prefix: "sensors.filter.<channel>"):
/// f(range, value) for each.
template <class F>
void visit_ranges(const AnalogFilterSettings& s, const char* prefix, F&& f) {
  f(prefixed(closed(".order", 1, 4, "1, 2, 3 or 4"), prefix), s.order);
  f(prefixed(above(".cutoff", 0), prefix), s.cutoff_hz);
}

/// The measured channels in Measurement order (theta, theta_d, w(l), w_t(l), w'''(l)).
enum SensorChannel : int { ChannelTheta = 0, ChannelThetaD, ChannelWTip, ChannelWTipD, ChannelW3, kSensorChannels };
/// The config word of a channel: theta, theta_d, w_tip, w_tip_d, w3.
const char* sensor_channel_name(int channel) noexcept;
/// "sensors.filter.<channel>": the prefix of a channel's filter keys (static text).
const char* sensor_filter_prefix(int channel) noexcept;

/// sensors.type: exact | noisy (the multiplicative bias-and-noise model of Section 5).
enum class SensorType { Exact, Noisy };
/// sensors.w3: where w'''(l) comes from (docs/sensors.md): the plant's exact value, two strain
/// gauges, or a backward difference of the deflection.
enum class W3Source { Exact, StrainGauge, BackwardDifference };

/// Sensor settings (config keys sensors.*, docs/sensors.md).
struct SensorSettings {
  SensorType type = SensorType::Exact;  ///< sensors.type: exact | noisy
  std::uint64_t seed = 1;          ///< sensors.seed: seed of the std::mt19937_64 noise generator
  double bias = 0.95;              ///< sensors.bias: multiplicative bias (noisy)
  double sigma = 0.1;              ///< sensors.sigma: std of the multiplicative Gaussian noise (noisy), >= 0
  W3Source w3 = W3Source::Exact;   ///< sensors.w3: exact | strain_gauge | backward_difference
  double gauge_spacing = 0.05;     ///< sensors.gauge_spacing: strain-gauge spacing dl [m], in (0, l)
  double difference_spacing = 0.05;///< sensors.difference_spacing: backward-difference spacing d [m], in (0, l/3)
  int delay = 0;                   ///< sensors.delay: measurement delay in samples (>= 0; the first measurement is held until filled)
  /// sensors.quantisation.*: LSB per channel (0 = none): q = lsb * round(q / lsb), after the noise
  double lsb_theta = 0, lsb_theta_d = 0, lsb_w_tip = 0, lsb_w_tip_d = 0, lsb_w3 = 0;
  /// sensors.noise.*: additive Gaussian noise q + sigma_q n, n ~ N(0, 1), per channel, after the
  /// multiplicative model and before quantisation, from its own std::mt19937_64 (sensors.noise.seed),
  /// so that switching it on does not change the multiplicative sequence. Off by default; the
  /// default sigmas are those of real sensors (docs/sensors.md, "Additive noise").
  bool additive = false;                 ///< sensors.noise.enabled
  std::uint64_t noise_seed = 2;          ///< sensors.noise.seed
  double sigma_theta = 2e-5;             ///< sensors.noise.theta [rad]: a 17-bit encoder's quantisation-level noise
  double sigma_theta_d = 4e-3;           ///< sensors.noise.theta_d [rad/s]: MEMS rate gyro, 0.01 deg/s/sqrt(Hz) over 500 Hz
  double sigma_w_tip = 1e-5;             ///< sensors.noise.w_tip [m]: laser triangulation sensor at 1 kHz
  double sigma_w_tip_d = 2e-3;           ///< sensors.noise.w_tip_d [m/s]: differentiated w_tip / integrated accelerometer
  double sigma_w3 = 2e-3;                ///< sensors.noise.w3 [1/m^2]: two gauges 0.05 m apart, 1 microstrain each
  /// sensors.filter.<channel>.*: the analog anti-alias low-pass of each channel, in Measurement
  /// order (SensorChannel); all off by default (docs/sensors.md, "Anti-alias filters")
  AnalogFilterSettings filter[kSensorChannels];
  /// sensors.filter.substeps: plant sub-steps per sample at which the filters read the channels
  int filter_substeps = 8;
  bool filtered() const noexcept {
    for (const auto& f : filter)
      if (f.active()) return true;
    return false;
  }
};

/// The declared range of each numeric sensors.* key (the spacings depend on the beam length and
/// the w3 estimator: configure() checks them): f(range, value) for every one.
template <class F>
void visit_ranges(const SensorSettings& s, F&& f) {
  f(closed("sensors.delay", 0, 100000, "samples"), s.delay);
  f(finite("sensors.bias"), s.bias);
  f(at_least("sensors.sigma", 0), s.sigma);
  const char* lsb[] = {"sensors.quantisation.theta", "sensors.quantisation.theta_d", "sensors.quantisation.w_tip",
                       "sensors.quantisation.w_tip_d", "sensors.quantisation.w3"};
  const double lsb_v[] = {s.lsb_theta, s.lsb_theta_d, s.lsb_w_tip, s.lsb_w_tip_d, s.lsb_w3};
  const char* sigma[] = {"sensors.noise.theta", "sensors.noise.theta_d", "sensors.noise.w_tip", "sensors.noise.w_tip_d",
                         "sensors.noise.w3"};
  const double sigma_v[] = {s.sigma_theta, s.sigma_theta_d, s.sigma_w_tip, s.sigma_w_tip_d, s.sigma_w3};
  for (int i = 0; i < 5; ++i) f(at_least(lsb[i], 0, "0: no quantisation"), lsb_v[i]);
  for (int i = 0; i < 5; ++i) f(at_least(sigma[i], 0), sigma_v[i]);
}

/// The declared range of the anti-alias filters' keys (sensors.filter.*, every channel's, used
/// or not): f(range, value) for every one.
template <class F>
void visit_filter_ranges(const SensorSettings& s, F&& f) {
  for (int ch = 0; ch < kSensorChannels; ++ch) visit_ranges(s.filter[ch], sensor_filter_prefix(ch), f);
  f(closed("sensors.filter.substeps", 1, 1024), s.filter_substeps);
}

}  // namespace flexarm
