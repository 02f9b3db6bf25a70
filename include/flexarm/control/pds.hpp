#pragma once
/// @file pds.hpp
/// The paper's high-gain PD + strain baseline (Section 5, Figure 9):
///   tau = -kp e - kd e_t - ki Int e,  e = theta - theta_r
///   F_b = -kpw w(l) - kdw w_t(l) - ksw w'''(l)
/// Gains default to the paper's (kp = kpw = 5e4, kd = kdw = 2e3, ksw = 5); the paper gives no
/// ki (default 0). The paper writes e_1; we read e_1 as the plain angle error theta - theta_r
/// (the sliding variable of (79) would make kd act on thdd) - docs/model-interpretation.md.
///
/// Two forms share the same law pds_law():
///  - PdsController (here): sampled, step() once per period T (zero-order hold). RT-safe.
///  - ContinuousPds (loop/continuous_pds.hpp, simulation side): evaluated inside the plant
///    residual (controller.pds.continuous: true).
/// With the light hub (I_h = 0.01) the sampled law is unstable for T above about 1e-5 s
/// (docs/pds-sampling.md).
#include <cmath>

#include <stdexcept>

#include "flexarm/control/controller.hpp"
#include "flexarm/control/pds_settings.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

using PdsCommand = ControlCommand;

/// PD + strain law on one measurement. RT-safe.
inline PdsCommand pds_law(const PdsSettings& g, const Measurement& m, const ReferenceSample& r, double integral) noexcept {
  PdsCommand c;
  c.tau = -g.kp * (m.theta - r.r) - g.kd * (m.theta_d - r.rd) - g.ki * integral;
  c.F_b = -g.kpw * m.w_tip - g.kdw * m.w_tip_d - g.ksw * m.w3_tip;
  return c;
}

/// Sampled PDS block (the shape of control/controller.hpp). configure() may throw; reset() and
/// step() are noexcept and allocation-free.
/// Input: Measurement and reference at t = nT (the estimate is not used); output: (tau, F_b)
/// held over [nT, (n+1)T); state: the integral of e (rectangle rule) and the last command.
class PdsController {
 public:
  using Settings = PdsSettings;
  using Output = ControlCommand;

  /// Not RT. Throws std::invalid_argument for a period that is not > 0.
  void configure(const PdsSettings& gains, double period) {
    if (!(period > 0)) throw std::invalid_argument("PdsController: the sample period must be > 0");
    g_ = gains;
    T_ = period;
    reset();
  }
  /// RT-safe.
  void reset() noexcept {
    integral_ = 0;
    last_ = PdsCommand{};
  }
  /// A non-finite measurement or command never reaches the actuator: the last finite command is
  /// held (zero before the first) with fault NonFiniteInput, and the integral is left unchanged. RT-safe.
  PdsCommand step(const Measurement& m, const ReferenceSample& r) noexcept {
    const PdsCommand c = pds_law(g_, m, r, integral_);
    if (!std::isfinite(c.tau) || !std::isfinite(c.F_b)) {
      PdsCommand held = last_;
      held.fault = ControllerFault::NonFiniteInput;
      return held;
    }
    integral_ += (m.theta - r.r) * T_;
    last_ = c;
    return c;
  }
  /// The block-shape step (control/controller.hpp). RT-safe.
  template <typename Scalar, int N>
  PdsCommand step(const ControllerInput<Scalar, N>& in) noexcept {
    return step(in.m, in.ref);
  }

  /// Analysis only, NOT real-time (allocates): the state the next step() reads, x = [Int e]
  /// (loop/linear_analysis.hpp).
  Eigen::VectorXd linear_state() const { return Eigen::VectorXd::Constant(1, integral_); }
  /// Sets it. Analysis only, NOT real-time; throws std::invalid_argument on a wrong size.
  void set_linear_state(const Eigen::VectorXd& x) {
    if (x.size() != 1) throw std::invalid_argument("PdsController::set_linear_state: wrong size");
    integral_ = x(0);
  }

 private:
  PdsSettings g_;
  double T_ = 1e-3, integral_ = 0;
  PdsCommand last_;
};

}  // namespace flexarm
