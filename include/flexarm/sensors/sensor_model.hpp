#pragma once
/// @file sensor_model.hpp
/// Sensor model for the five measured quantities of the paper's Remark 10: theta, thd, w(l),
/// w_t(l), w'''(l) (docs/sensors.md).
///
///  - w'''(l) ("w3"): exact (the plant's consistent tip shear / EI, op.tip_third_derivative(w)),
///    or estimated as in Remark 3, either from two strain gauges,
///        w'''(l) ~ [w''(l) - w''(l - dl)] / dl
///    (the paper prints "/ l"; the difference quotient divides by the gauge spacing dl), or from
///    a backward difference of four positions,
///        w'''(l) ~ [w(l) - 3 w(l - d) + 3 w(l - 2d) - w(l - 3d)] / d^3.
///    The beam quantities at l - dl, l - d, ... are read from the operator's reconstruction
///    (evaluation_row of ChebyshevOperator / FiniteDifferenceOperator).
///  - noise (Section 5): q_hat = (bias + sigma n) q with n ~ N(0, 1), one draw per quantity and
///    sample, in the fixed order theta, theta_d, w_tip, w_tip_d, w3, from a std::mt19937_64
///    seeded with `seed` (runs are reproducible). Applied after the w''' estimate.
///  - additive noise (sensors.noise.*): q + sigma_q n per channel, its own seeded generator, after
///    the multiplicative model (off by default);
///  - anti-alias filters (sensors.filter.*): an analog low-pass per channel (AnalogFilter), fed
///    by the plant side at sub-steps T / sensors.filter.substeps (feed_filters()); measure()
///    returns the filter's output for a filtered channel. The additive noise of a filtered channel
///    enters before its filter (drawn per sub-step with std sigma_q sqrt(substeps)), the
///    multiplicative noise, quantisation and delay after it (docs/sensors.md, "Anti-alias filters");
///  - quantisation (sensors.quantisation.*): q = lsb round(q / lsb) per channel (0 = none), after
///    the noise; delay (sensors.delay = k samples): the k-th previous processed measurement is
///    returned (a ring buffer allocated in configure()); until k measurements were taken, the
///    first one is held. Both off by default (the code path is then the one without them).
///
/// Block: input = plant state (theta, thd, w, v), output = Measurement; state = the generators,
/// the delay line and the filters' states.
///
/// Real-time: configure() allocates and may throw (not real-time). measure(theta, ...) is
/// noexcept and allocation-free after configure() (tests/test_sensors.cpp checks it with
/// EIGEN_RUNTIME_NO_MALLOC). Pass contiguous vectors (VectorXd, Plant::w(), segments) so that
/// the Eigen::Ref arguments bind without a temporary copy.
///
/// The operator argument is the plain SpatialOperator<double> the plant runs on (the type
/// make_operator returns). Evaluation off the grid needs the operator class, so configure()
/// rebuilds ChebyshevOperator / FiniteDifferenceOperator from op.method, op.length and
/// op.dofs() and checks that the rebuilt operator is the one given (same nodes and S).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "flexarm/operators/spatial_operator.hpp"
#include "flexarm/sensors/analog_filter.hpp"
#include "flexarm/sensors/sensor_settings.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

/// A column vector of doubles with unit inner stride whose data() can be viewed as a VectorXd.
template <typename V>
struct is_contiguous_vector
    : std::integral_constant<bool, std::is_same<typename V::Scalar, double>::value && V::ColsAtCompileTime == 1 &&
                                       (int(Eigen::internal::traits<V>::Flags) & Eigen::DirectAccessBit) != 0 &&
                                       int(V::InnerStrideAtCompileTime) == 1> {};

class SensorModel {
 public:
  using RowVector = Eigen::Matrix<double, 1, Eigen::Dynamic>;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  SensorModel() = default;
  SensorModel(const SpatialOperator<double>& op, const SensorSettings& s, double T = 0) { configure(op, s, T); }

  /// Validates the settings, precomputes the evaluation rows, seeds the generators and builds the
  /// anti-alias filters for the sampling period T (their sub-step is T / s.filter_substeps; T is
  /// needed only with a filter active). Throws std::invalid_argument naming the offending key
  /// (e.g. "sensors.gauge_spacing must be in (0, l) = (0, 1) m (got 2)",
  /// "sensors.filter.w_tip.cutoff must be finite and > 0 (got 0)"). On a throw the previous
  /// configuration is kept. Not real-time (allocates).
  void configure(const SpatialOperator<double>& op, const SensorSettings& s, double T = 0);

  /// Measurement from the arm state: hub angle and rate, nodal deflections w = (w_1..w_N) and
  /// rates v (w_N = w(l)). Real-time safe: noexcept, no allocation after configure(). Before
  /// configure() (or for vectors of the wrong size) every output is NaN. theta_dd is not one
  /// of the measured quantities and stays NaN.
  Measurement measure(double theta, double theta_d, const Eigen::Ref<const Eigen::VectorXd>& w,
                      const Eigen::Ref<const Eigen::VectorXd>& v) noexcept {
    Measurement m = front_end(theta, theta_d, w, v);
    // no draw when misconfigured (all NaN), as before: the sequence depends on valid samples only
    if (noisy_ && configured_ && w.size() == n_ && v.size() == n_) apply_noise(m, draw_noise());
    if (configured_ && w.size() == n_ && v.size() == n_) add_noise(m);
    return delayed(quantised(m));
  }

 private:
  // the measurement now, before noise, quantisation and delay (with the w''' estimate)
  Measurement noise_free(double theta, double theta_d, const Eigen::Ref<const Eigen::VectorXd>& w,
                         const Eigen::Ref<const Eigen::VectorXd>& v) const noexcept {
    Measurement m;
    if (!configured_ || w.size() != n_ || v.size() != n_) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      m.theta = m.theta_d = m.w_tip = m.w_tip_d = m.w3_tip = nan;
      return m;
    }
    m.theta = theta;
    m.theta_d = theta_d;
    m.w_tip = w(n_ - 1);
    m.w_tip_d = v(n_ - 1);
    switch (mode_) {
      case W3Source::Exact:
        m.w3_tip = tip_third_derivative(w);
        break;
      case W3Source::StrainGauge:
        m.w3_tip = (gauge_tip_.dot(w) - gauge_in_.dot(w)) * inv_dl_;
        break;
      case W3Source::BackwardDifference:
        m.w3_tip = (bd_[0].dot(w) - 3.0 * bd_[1].dot(w) + 3.0 * bd_[2].dot(w) - bd_[3].dot(w)) * inv_d3_;
        break;
    }
    return m;
  }
  // what reaches the sampler: the noise-free values, a filtered channel replaced by its filter's
  // output (the filters are primed at rest on this state if nothing fed them yet)
  Measurement front_end(double theta, double theta_d, const Eigen::Ref<const Eigen::VectorXd>& w,
                        const Eigen::Ref<const Eigen::VectorXd>& v) noexcept {
    Measurement m = noise_free(theta, theta_d, w, v);
    if (filtered_ && configured_ && w.size() == n_ && v.size() == n_) {
      if (!primed_) prime(m);
      for (int c = 0; c < kSensorChannels; ++c)
        if (filter_[c].active()) channel(m, c) = filter_[c].output();
    }
    return m;
  }
  static double& channel(Measurement& m, int c) noexcept {
    switch (c) {
      case ChannelTheta: return m.theta;
      case ChannelThetaD: return m.theta_d;
      case ChannelWTip: return m.w_tip;
      case ChannelWTipD: return m.w_tip_d;
      default: return m.w3_tip;
    }
  }
  // every active filter at rest on its channel's value in m (a filter powered on long ago)
  void prime(Measurement& m) noexcept {
    for (int c = 0; c < kSensorChannels; ++c)
      if (filter_[c].active()) filter_[c].reset(channel(m, c));
    primed_ = true;
  }
  Measurement quantised(Measurement m) const noexcept {
    if (quantised_) {
      m.theta = quantise(m.theta, settings_.lsb_theta);
      m.theta_d = quantise(m.theta_d, settings_.lsb_theta_d);
      m.w_tip = quantise(m.w_tip, settings_.lsb_w_tip);
      m.w_tip_d = quantise(m.w_tip_d, settings_.lsb_w_tip_d);
      m.w3_tip = quantise(m.w3_tip, settings_.lsb_w3);
    }
    return m;
  }
  static double quantise(double x, double lsb) noexcept { return lsb > 0 ? lsb * std::round(x / lsb) : x; }
  // sensors.delay: store m, return the measurement taken `delay` calls ago (the first one until then)
  Measurement delayed(const Measurement& m) noexcept {
    const long k = settings_.delay;
    if (k == 0 || ring_.empty()) return m;
    ring_[static_cast<std::size_t>(taken_ % (k + 1))] = m;
    const Measurement out = taken_ >= k ? ring_[static_cast<std::size_t>((taken_ + 1) % (k + 1))] : ring_[0];
    ++taken_;
    return out;
  }

 public:
  /// The same for contiguous vectors of any size type (VectorXd, Matrix<double, N, 1>, segments,
  /// Plant::w()): viewed in place (Eigen::Map), so the call itself is noexcept and cannot
  /// allocate, and the result is bit-identical to the Eigen::Ref overload above. Other
  /// expressions take the Ref overload (which may evaluate them into a temporary).
  template <typename V1, typename V2,
            typename = std::enable_if_t<is_contiguous_vector<V1>::value && is_contiguous_vector<V2>::value>>
  Measurement measure(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    return measure(theta, theta_d, Eigen::Ref<const Eigen::VectorXd>(Eigen::Map<const Eigen::VectorXd>(w.derived().data(), w.size())),
                   Eigen::Ref<const Eigen::VectorXd>(Eigen::Map<const Eigen::VectorXd>(v.derived().data(), v.size())));
  }
  /// The contiguous-vector form of measure(theta, theta_d, w, v, theta_dd). RT-safe.
  template <typename V1, typename V2,
            typename = std::enable_if_t<is_contiguous_vector<V1>::value && is_contiguous_vector<V2>::value>>
  Measurement measure(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                      double theta_dd) noexcept {
    return measure(theta, theta_d, Eigen::Ref<const Eigen::VectorXd>(Eigen::Map<const Eigen::VectorXd>(w.derived().data(), w.size())),
                   Eigen::Ref<const Eigen::VectorXd>(Eigen::Map<const Eigen::VectorXd>(v.derived().data(), v.size())), theta_dd);
  }

  /// The same with a joint-acceleration reading passed through unchanged in theta_dd (no noise,
  /// no quantisation; delayed with the rest), for the observer's `joint_acceleration: measured`
  /// option. RT-safe.
  Measurement measure(double theta, double theta_d, const Eigen::Ref<const Eigen::VectorXd>& w,
                      const Eigen::Ref<const Eigen::VectorXd>& v, double theta_dd) noexcept {
    Measurement m = front_end(theta, theta_d, w, v);
    if (noisy_ && configured_ && w.size() == n_ && v.size() == n_) apply_noise(m, draw_noise());
    add_noise(m);
    m = quantised(m);
    m.theta_dd = theta_dd;
    return delayed(m);
  }

  /// The measurement with given noise factors (no draw): the sample-and-hold noise of the
  /// continuous loops, where the law and the observer must see the same factors. Quantised like
  /// measure(); no delay (the continuous loops reject sensors.delay). RT-safe.
  Measurement measure_with_noise(double theta, double theta_d, const Eigen::Ref<const Eigen::VectorXd>& w,
                                 const Eigen::Ref<const Eigen::VectorXd>& v, double theta_dd,
                                 const NoiseFactors& f) noexcept {
    Measurement m = front_end(theta, theta_d, w, v);
    apply_noise(m, f);
    add_noise(m);
    m = quantised(m);
    m.theta_dd = theta_dd;
    return m;
  }

  /// One sub-step of the analog front end (sensors.filter.*, docs/sensors.md, "Anti-alias
  /// filters"): the plant side calls it after each of its sensors.filter.substeps advances of
  /// filter_substep() within a sample, with the arm's state at the end of the sub-step. The
  /// noise-free channel values (with the w''' estimate) drive the active filters, interpolated
  /// linearly from the last call; with sensors.noise.enabled each filtered channel gets a draw of
  /// std sigma_q sqrt(substeps) from the additive generator, held over the sub-step, in the order
  /// theta, theta_d, w_tip, w_tip_d, w3. The first call after configure() / reset_filters() (or
  /// the first measurement, whichever comes first) only sets the filters at rest on the state.
  /// No effect without an active filter. RT-safe: noexcept, allocation-free.
  void feed_filters(double theta, double theta_d, const Eigen::Ref<const Eigen::VectorXd>& w,
                    const Eigen::Ref<const Eigen::VectorXd>& v) noexcept {
    if (!filtered_ || !configured_ || w.size() != n_ || v.size() != n_) return;
    Measurement m = noise_free(theta, theta_d, w, v);
    if (!primed_) {
      prime(m);
      return;
    }
    for (int c = 0; c < kSensorChannels; ++c)
      if (filter_[c].active()) filter_[c].step(channel(m, c), settings_.additive ? sub_sigma_[c] * add_normal_(add_rng_) : 0.0);
  }
  /// The contiguous-vector form of feed_filters() (viewed in place, as measure()). RT-safe.
  template <typename V1, typename V2,
            typename = std::enable_if_t<is_contiguous_vector<V1>::value && is_contiguous_vector<V2>::value>>
  void feed_filters(double theta, double theta_d, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    feed_filters(theta, theta_d,
                 Eigen::Ref<const Eigen::VectorXd>(Eigen::Map<const Eigen::VectorXd>(w.derived().data(), w.size())),
                 Eigen::Ref<const Eigen::VectorXd>(Eigen::Map<const Eigen::VectorXd>(v.derived().data(), v.size())));
  }
  /// The filters forget their state: the next feed_filters() or measurement sets them at rest
  /// again. RT-safe.
  void reset_filters() noexcept { primed_ = false; }

  /// The next sample's noise factors (all ones for sensors.type exact, no draw then), in the
  /// fixed order theta, theta_d, w_tip, w_tip_d, w3 that measure() uses: measure() is
  /// apply_noise(noise-free, draw_noise()), then quantisation and delay. The continuous loops
  /// hold them over one sampling period (sample-and-hold noise on the law's exact inputs).
  /// Real-time safe.
  NoiseFactors draw_noise() noexcept {
    if (!noisy_) return {};
    // a braced list is evaluated left to right: the draws keep their order
    return NoiseFactors{factor(), factor(), factor(), factor(), factor()};
  }

  /// Restart the noise sequence from `seed` (as after configure()). Real-time safe.
  void reseed(std::uint64_t seed) noexcept {
    settings_.seed = seed;
    rng_.seed(seed);
    normal_.reset();
  }
  /// Restart the additive-noise sequence (sensors.noise.seed). Real-time safe.
  void reseed_additive(std::uint64_t seed) noexcept {
    settings_.noise_seed = seed;
    add_rng_.seed(seed);
    add_normal_.reset();
  }
  /// Empty the delay line (the next measurement is held again until it fills). Real-time safe.
  void reset_delay() noexcept { taken_ = 0; }

  bool configured() const noexcept { return configured_; }
  /// Whether an anti-alias filter is active (the plant side must then call feed_filters()).
  bool filtered() const noexcept { return filtered_; }
  /// Sub-steps per sample at which feed_filters() is called (1 without a filter).
  int filter_substeps() const noexcept { return substeps_; }
  /// The filters' sub-step T / filter_substeps() [s] (0 without a filter).
  double filter_substep() const noexcept { return h_; }
  /// The sampling period given to configure() (0 if none was given).
  double sampling_period() const noexcept { return T_; }
  /// The filter of a channel (SensorChannel order); inactive ones pass their input.
  const AnalogFilter& filter(int channel) const noexcept { return filter_[channel]; }
  /// Unknown nodes of the configured operator (0 before configure()).
  int dofs() const noexcept { return n_; }
  const SensorSettings& settings() const noexcept { return settings_; }

 private:

  double factor() noexcept { return settings_.bias + settings_.sigma * normal_(rng_); }
  // sensors.noise.*: one draw per channel in the order theta, theta_d, w_tip, w_tip_d, w3 (none when off)
  // for the unfiltered channels; a filtered channel's additive noise entered before its filter (feed_filters)
  void add_noise(Measurement& m) noexcept {
    if (!settings_.additive) return;
    add(m.theta, ChannelTheta, settings_.sigma_theta);
    add(m.theta_d, ChannelThetaD, settings_.sigma_theta_d);
    add(m.w_tip, ChannelWTip, settings_.sigma_w_tip);
    add(m.w_tip_d, ChannelWTipD, settings_.sigma_w_tip_d);
    add(m.w3_tip, ChannelW3, settings_.sigma_w3);
  }
  void add(double& q, int c, double sigma) noexcept {
    if (!filter_[c].active()) q += sigma * add_normal_(add_rng_);
  }

  /// Same expression as SpatialOperator::tip_third_derivative (a row block of a dynamic
  /// column-major matrix dotted with an Eigen::Ref), so the default sensor reproduces the
  /// plant's w3_tip() / ExactSensor bit for bit (the tip row has large entries of both signs;
  /// another summation order differs by ~1e-10 relative).
  double tip_third_derivative(const Eigen::Ref<const Eigen::VectorXd>& w) const noexcept {
    return -tip_row_.row(0).dot(w);
  }


  SensorSettings settings_;
  bool configured_ = false;
  bool noisy_ = false;
  W3Source mode_ = W3Source::Exact;
  int n_ = 0;
  Eigen::MatrixXd tip_row_;        ///< 1 x N: S.row(N-1); w'''(l) = -tip_row_ w (op.tip_third_derivative)
  RowVector gauge_tip_, gauge_in_; ///< w'' rows at l and l - dl
  RowVector bd_[4];                ///< w rows at l, l - d, l - 2d, l - 3d
  double inv_dl_ = 0, inv_d3_ = 0;
  std::mt19937_64 rng_{1};
  bool quantised_ = false;
  std::vector<Measurement> ring_;  ///< delay line (sensors.delay + 1 entries)
  long taken_ = 0;                 ///< measurements taken since configure() / reset_delay()
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::mt19937_64 add_rng_{2};                             ///< sensors.noise.* generator
  std::normal_distribution<double> add_normal_{0.0, 1.0};
  AnalogFilter filter_[kSensorChannels];  ///< sensors.filter.*, SensorChannel order (inactive: pass-through)
  double sub_sigma_[kSensorChannels] = {}; ///< additive-noise std per sub-step of a filtered channel
  bool filtered_ = false, primed_ = false;
  int substeps_ = 1;
  double T_ = 0, h_ = 0;
};

}  // namespace flexarm
