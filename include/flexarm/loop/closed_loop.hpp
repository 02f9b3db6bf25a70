#pragma once
/// @file closed_loop.hpp
/// The loop of Figure 2: reference -> sensor -> observer -> controller -> actuators -> plant, one
/// sample period T per iteration (Table 2 at t = nT). A sampled run with a free hub is the
/// config's SimulatedArm behind the arm interface (loop/arm_loop.hpp), the loop flexarm-rt runs.
/// With controller.pds.continuous the PDS law, and with loop.mode: continuous the observer and
/// MPOC, run inside the plant residual and the loop only samples the outputs (docs/mpoc.md
/// compares the two modes); plant.hub prescribed moves the hub along the reference.
#include <functional>
#include <memory>
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/operators/spatial_operator.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/plant/plant.hpp"

namespace flexarm {

/// One output row (CSV columns t,theta,theta_d,theta_r,w_tip,w_tip_d,tau,F_b,energy, ...).
struct SampleRecord {
  double t = 0, theta = 0, theta_d = 0, theta_r = 0, w_tip = 0, w_tip_d = 0, tau = 0, F_b = 0, energy = 0;
  double w3_tip = 0, w2_root = 0, input_power = 0;
  // observer (NaN when observer.type is none)
  double w_tip_hat = 0, w_tip_hat_d = 0, u_ob = 0;
  double V_ob = 0;  ///< error energy of the estimate (observer_error_energy; simulation only)
  double z_l2 = 0;  ///< L2 norm of w - w_hat (simulation only)
  int observer_status = 0;  ///< ObserverStatus of the last step (0 ok)
  // MPOC diagnostics (NaN unless controller.type is mpoc)
  double e1 = 0, e2 = 0, V = 0, V_t = 0, V_f = 0, delta1 = 0, delta2 = 0, xi0 = 0;
  double s_hat_M = 0, s_hat_s1 = 0, s_hat_s2 = 0, s_hat_m = 0;
  int controller_fault = 0;  ///< MpocOutput::fault of the last step (0 ok, 1 non-finite input, 2 non-finite law)
  int saturated = 0;         ///< actuator saturation acting: 1 tau, 2 F_b, 3 both
  /// max over xi in [0, l] of |w(xi, t)| of the true beam: the operator's own interpolant evaluated
  /// on kBeamMaxPoints uniform points and at the grid nodes (docs/sampled-control.md)
  double w_beam_max = 0;
  double xi_beam_max = 0;    ///< where that maximum lies [m]
};

/// Points of the uniform interpolation grid of SampleRecord::w_beam_max (besides the nodes).
constexpr int kBeamMaxPoints = 201;
/// The rows that evaluate the operator's interpolant of w on kBeamMaxPoints uniform points in
/// [0, l] (points x rows); with the points in xi. Throws for an operator that cannot be evaluated
/// off the grid. Not RT.
Eigen::MatrixXd beam_interpolation_rows(const SpatialOperator<double>& op, Eigen::VectorXd& xi);

/// What a sample callback can look at besides the record.
struct LoopView {
  const Plant& plant;
  const Eigen::VectorXd* w_hat;  ///< the estimate on the unknown nodes; nullptr when observer.type is none
};

/// Runs the closed loop of the config. on_sample is called at t = 0 and after every sample
/// with the record and the plant (for profile output). Throws on bad config or solver failure.
void run_closed_loop(const SimulationConfig& cfg, const std::function<void(const SampleRecord&, const LoopView&)>& on_sample);
/// Same, for callbacks that need only the plant.
void run_closed_loop(const SimulationConfig& cfg, const std::function<void(const SampleRecord&, const Plant&)>& on_sample);

/// Natural frequencies of the arm linearised at rest (gravity does not enter the linear
/// stiffness at theta = 0, w = 0).
struct ModeFrequency {
  double clamped = 0;   ///< hub locked [rad/s]
  double free_hub = 0;  ///< hub free with inertia I_h [rad/s] (flexible modes; rigid mode omitted)
};
std::vector<ModeFrequency> compute_modes(const SimulationConfig& cfg, int count);

}  // namespace flexarm
