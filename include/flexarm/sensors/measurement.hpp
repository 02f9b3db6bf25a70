#pragma once
/// @file measurement.hpp
/// The measured quantities (Remark 10): theta, thd, w(l), w_t(l), w'''(l).
/// ExactSensor reads them from the plant without error (noise and strain-gauge models come
/// with the observer). Block: input = plant state, output = Measurement, no state.
#include <cmath>

#include "flexarm/plant/plant.hpp"

namespace flexarm {

struct Measurement {
  double theta = 0, theta_d = 0, w_tip = 0, w_tip_d = 0, w3_tip = 0;
  /// joint acceleration, when a sensor provides it (NaN otherwise); used by the observer's
  /// `observer.joint_acceleration: measured` option only
  double theta_dd = std::nan("");
};

struct ExactSensor {
  /// Not RT-relevant (simulation side). Reads the plant outputs.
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

}  // namespace flexarm
