#pragma once
/// @file plant_sensing.hpp
/// Simulation side: reading the measured quantities (Remark 10) off a simulated Plant. The
/// real-time sensor blocks (sensors/) take plain numbers and vectors; these helpers hand them
/// the plant's state. Not real-time (they may throw on a size mismatch).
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

}  // namespace flexarm
