#pragma once
/// @file controller.hpp
/// The one shape every sampled controller block has (docs/architecture.md, "Blocks").
///
///   Controller(const Model& nominal, const Op& op);          // not RT (allocates)
///   void configure(const Settings& s, double T);             // not RT: validates, allocates, may throw
///   void reset() noexcept;                                    // RT: back to the configured initial state
///   Output step(const ControllerInput<double, N>& in) noexcept;  // RT: one sample, fixed cost
///
/// Output has at least `tau`, `F_b` (the command held over [t, t + T)) and `fault`
/// (ControllerFault). A controller never returns a non-finite command: on a fault it returns its
/// safe command (the last finite one, or zero) and says which fault in `fault`.
///
/// Inputs (ControllerInput): the sample time, the processed measurement, the reference sample and
/// the beam estimate (w_hat, v_hat on the unknown nodes of the operator, u_ob the observer's
/// boundary injection); with observer.type none the estimate is the exact beam state.
/// A controller that has its own estimator (LQG's Kalman filter) may ignore the estimate.
#include <Eigen/Core>
#include <cstdint>

#include "flexarm/control/reference.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

/// Why a controller returned its safe command (CSV column controller_fault; docs/hardening.md).
enum class ControllerFault : std::uint8_t {
  Ok = 0,
  NonFiniteInput = 1,         ///< measurement, estimate or reference not finite
  NonFiniteCommand = 2,       ///< the law itself gave a non-finite command (singular without boundary layer)
  CommandReplaced = 3,        ///< last guard of the loop: a non-finite command replaced by zero
  MeasurementOutOfRange = 4,  ///< faults.theta_max / theta_d_max / w_tip_max / w_tip_d_max
  EstimateOutOfRange = 5,     ///< faults.estimate_max (a diverged observer)
};

/// What a controller sees at one sample t = nT. Holds references: build it on the stack inside
/// the loop's step (no copy of the estimate is made).
template <typename Scalar = double, int N = Eigen::Dynamic>
struct ControllerInput {
  using DofRef = Eigen::Ref<const Eigen::Matrix<Scalar, N, 1>>;
  double t;                    ///< sample time [s]
  const Measurement& m;        ///< processed measurement (sensor model applied)
  const ReferenceSample& ref;  ///< theta_r and its derivatives at t
  DofRef w_hat;                ///< deflection estimate on the unknown nodes [m]
  DofRef v_hat;                ///< its rate [m/s]
  Scalar u_ob;                 ///< the observer's boundary injection at this sample
};

/// The command part every controller output has.
struct ControlCommand {
  double tau = 0, F_b = 0;
  ControllerFault fault = ControllerFault::Ok;
};

}  // namespace flexarm
