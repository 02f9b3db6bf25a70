#pragma once
/// @file plant_sensing.hpp
/// Simulation side: reading the measured quantities (Remark 10) off a simulated Plant. The
/// real-time sensor blocks (sensors/) take plain numbers and vectors; these helpers hand them
/// the plant's state, and advance_sample() advances the arm over one sample with its analog
/// front end (the anti-alias filters). Not real-time (they may throw on a size mismatch).
#include <cmath>
#include <stdexcept>
#include <string>

#include "flexarm/plant/plant.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/sensors/sensor_model.hpp"

namespace flexarm {

/// The plant's outputs without error, with the joint acceleration in theta_dd.
struct ExactSensor {
  static Measurement measure(const Plant& p) {
    Measurement m;
    m.theta = p.theta();
    m.theta_d = p.theta_d();
    m.w_tip = p.w_tip();
    m.w_tip_d = p.w_tip_d();
    m.w3_tip = p.w3_tip();
    m.theta_dd = p.theta_dd();
    return m;
  }
};

namespace detail {
inline void check_sensor_fits(const SensorModel& s, const Plant& p) {
  if (!s.configured()) throw std::invalid_argument("SensorModel::measure: configure() was not called");
  if (p.dofs() != s.dofs())
    throw std::invalid_argument("SensorModel::measure: plant has " + std::to_string(p.dofs()) +
                                " nodes, the sensor was configured for " + std::to_string(s.dofs()));
}
}  // namespace detail

/// The sensor model applied to the plant's current state; like ExactSensor it passes the
/// plant's joint acceleration through in theta_dd. Throws std::invalid_argument if the plant
/// has another number of nodes than the sensor was configured for. Allocation-free.
inline Measurement measure(SensorModel& s, const Plant& p) {
  detail::check_sensor_fits(s, p);
  return s.measure(p.theta(), p.theta_d(), p.w(), p.w_t(), p.theta_dd());
}

/// The same with given noise factors (sample-and-hold noise of the continuous laws; no draw, no delay).
inline Measurement measure(SensorModel& s, const Plant& p, const NoiseFactors& f) {
  detail::check_sensor_fits(s, p);
  return s.measure_with_noise(p.theta(), p.theta_d(), p.w(), p.w_t(), p.theta_dd(), f);
}

/// The length of one plant advance in advance_sample(): the filters' sub-step T / substeps with
/// an anti-alias filter active, else T. What Plant::prepare() should be given before the first
/// sample (the exponential plant builds its exponentials for this length once).
inline double plant_substep(const SensorModel& s, double T) noexcept { return s.filtered() ? s.filter_substep() : T; }

/// The arm over one sample of length T with its analog front end (docs/sensors.md, "Anti-alias
/// filters"): without an active filter one Plant::advance(T); with one, sensors.filter.substeps
/// advances of T / substeps, the sensor's filters fed with the arm's state after each. The one
/// plant-side sample of the sampled simulation (src/loop/closed_loop.cpp), flexarm-rt's simulated arm
/// and tests/test_one_loop.cpp. Throws std::invalid_argument if the sensor's filters were built
/// for another period or another node count; the plant's own errors pass through. Not RT.
inline void advance_sample(Plant& p, SensorModel& s, double T) {
  if (!s.filtered()) {
    p.advance(T);
    return;
  }
  detail::check_sensor_fits(s, p);
  if (std::abs(T - s.sampling_period()) > 1e-12 * s.sampling_period())
    throw std::invalid_argument("advance_sample: the sensor's anti-alias filters were built for the period " +
                                std::to_string(s.sampling_period()) + " s, not " + std::to_string(T) + " s");
  const double h = s.filter_substep();
  for (int i = 0; i < s.filter_substeps(); ++i) {
    p.advance(h);
    s.feed_filters(p.theta(), p.theta_d(), p.w(), p.w_t());
  }
}

}  // namespace flexarm
