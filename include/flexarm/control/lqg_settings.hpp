#pragma once
/// @file lqg_settings.hpp
/// The LQG's settings (controller.lqg.*) and their declared ranges, apart from its design and
/// controller (control/lqg.hpp): what the configuration needs.
#include <string>

#include "flexarm/numerics/ranges.hpp"
#include "flexarm/sensors/sensor_settings.hpp"

namespace flexarm {

/// Output channels of the Kalman filter (controller.lqg.outputs), bit k for y_k of LinearArm::C.
enum LqgOutput : unsigned { LqgTheta = 1u, LqgThetaD = 2u, LqgWTip = 4u, LqgWTipD = 8u, LqgW3Tip = 16u };

/// controller.lqg.* (docs/config.md). Weights of the quadratic cost per sample:
///   q_theta e_th^2 + q_theta_d e_thd^2 + q_w_tip w(l)^2 + q_w_tip_d w_t(l)^2 + q_energy E_flex
///   + q_int_theta i_th^2 + q_int_w_tip i_w^2 + r_tau dtau^2 + r_F dF^2
/// (E_flex = sum over the kept flexible modes of (omega_i^2 eta_i^2 + eta_i'^2) / 2, the modal
/// elastic + kinetic energy of the beam's interior).
struct LqgSettings {
  int modes = 15;                ///< controller.lqg.modes: flexible modes in the design (plus the rigid mode)
  int delay = 1;                 ///< controller.lqg.delay: computation delay in samples (0 | 1)
  double q_theta = 1e6, q_theta_d = 1e2, q_w_tip = 1e8, q_w_tip_d = 1e3, q_energy = 1e6;
  double q_int_theta = 1e8, q_int_w_tip = 1e9;
  double r_tau = 1e-4, r_F = 1e-4;  ///< command-rate penalty: r (du / T)^2 per unit time [1/(N m / s)^2], [1/(N / s)^2]
  unsigned outputs = LqgTheta | LqgThetaD | LqgWTip | LqgWTipD;  ///< controller.lqg.outputs
  /// Kalman filter: measurement noise std per output, input-disturbance std held over a sample.
  /// The defaults are 5-10x the additive sensor sigmas of docs/sensors.md (a low-bandwidth filter
  /// that keeps the sensor noise out of the command; docs/lqg.md, "Second pass")
  double sigma_theta = 1e-4, sigma_theta_d = 4e-2, sigma_w_tip = 1e-4, sigma_w_tip_d = 2e-2, sigma_w3_tip = 1e-1;
  double process_tau = 0.5, process_F = 2.0;  ///< controller.lqg.process_tau [N m], process_F [N]
  bool feedforward = true;       ///< controller.lqg.feedforward: reference rdd + gravity feed-forward
  /// controller.lqg.tau_max, F_max: the LQG clamps its own command (0 = no limit); the filter
  /// and the increment state see the clamped command (no wind-up of u_a) and the integrators
  /// are held while a limit is active (conditional integration)
  double tau_max = 100, F_max = 400;  ///< the issue-15 actuator bounds (docs/lqg.md)
  /// controller.lqg.model_filters: the design models the sensors' anti-alias filters
  /// (sensors.filter.*; lqg_settings() copies them into `filter`): their states join the Kalman
  /// filter's model and the LQR's state (docs/lqg.md, "Anti-alias filters")
  bool model_filters = true;
  AnalogFilterSettings filter[kSensorChannels];  ///< the filters the design assumes (all none by default)
};

/// The declared range of each numeric controller.lqg.* key (controller.lqg.modes depends on the
/// grid: design_lqg checks it): f(range, value) for every one.
template <class F>
void visit_ranges(const LqgSettings& s, F&& f) {
  f(closed("controller.lqg.delay", 0, 1, "0 or 1"), s.delay);
  const char* q[] = {"controller.lqg.q_theta", "controller.lqg.q_theta_d", "controller.lqg.q_w_tip", "controller.lqg.q_w_tip_d",
                     "controller.lqg.q_energy", "controller.lqg.q_int_theta", "controller.lqg.q_int_w_tip"};
  const double qv[] = {s.q_theta, s.q_theta_d, s.q_w_tip, s.q_w_tip_d, s.q_energy, s.q_int_theta, s.q_int_w_tip};
  for (int i = 0; i < 7; ++i) f(at_least(q[i], 0), qv[i]);
  const char* p[] = {"controller.lqg.r_tau",        "controller.lqg.r_F",           "controller.lqg.sigma_theta",
                     "controller.lqg.sigma_theta_d", "controller.lqg.sigma_w_tip",   "controller.lqg.sigma_w_tip_d",
                     "controller.lqg.sigma_w3_tip",  "controller.lqg.process_tau",   "controller.lqg.process_F"};
  const double pv[] = {s.r_tau, s.r_F, s.sigma_theta, s.sigma_theta_d, s.sigma_w_tip, s.sigma_w_tip_d, s.sigma_w3_tip,
                       s.process_tau, s.process_F};
  for (int i = 0; i < 9; ++i) f(above(p[i], 0), pv[i]);
  f(at_least("controller.lqg.tau_max", 0, "0: no limit"), s.tau_max);
  f(at_least("controller.lqg.F_max", 0, "0: no limit"), s.F_max);
}

/// controller.lqg.modes: the flexible modes, 0 to the grid's unknown nodes.
inline Range lqg_modes_range(int nodes) { return closed("controller.lqg.modes", 0, nodes, "the unknown nodes"); }

/// Parses controller.lqg.outputs ("theta,theta_d,w_tip,w_tip_d,w3_tip", any non-empty subset);
/// throws std::invalid_argument naming the key.
unsigned parse_lqg_outputs(const std::string& list);

}  // namespace flexarm
