#pragma once
/// @file pds.hpp
/// The paper's high-gain PD + strain baseline (Section 5, Figure 9):
///   tau = -kp e - kd e_t - ki Int e,  e = theta - theta_r
///   F_b = -kpw w(l) - kdw w_t(l) - ksw w'''(l)
/// Gains default to the paper's (kp = kpw = 5e4, kd = kdw = 2e3, ksw = 5); the paper gives no
/// ki (default 0). The paper writes e_1; we read e_1 as the plain angle error theta - theta_r
/// (the sliding variable of (79) would make kd act on thdd) - docs/model-interpretation.md.
///
/// Two forms share the same law:
///  - PdsController: sampled, step() once per period T (zero-order hold). RT-safe.
///  - ContinuousPds: evaluated inside the plant residual (controller.pds.continuous: true).
/// With the light hub (I_h = 0.01) the sampled law is unstable for T above about 1e-5 s
/// (docs/pds-sampling.md).
#include <cmath>

#include "flexarm/control/reference.hpp"
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/plant/plant.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

struct PdsCommand {
  double tau = 0, F_b = 0;
};

/// PD + strain law on one measurement. RT-safe.
inline PdsCommand pds_law(const PdsConfig& g, const Measurement& m, const ReferenceSample& r, double integral) noexcept {
  PdsCommand c;
  c.tau = -g.kp * (m.theta - r.r) - g.kd * (m.theta_d - r.rd) - g.ki * integral;
  c.F_b = -g.kpw * m.w_tip - g.kdw * m.w_tip_d - g.ksw * m.w3_tip;
  return c;
}

/// Sampled PDS. configure() may throw; step() is noexcept and allocation-free.
/// Input: Measurement and reference at t = nT; output: (tau, F_b) held over [nT, (n+1)T);
/// state: the integral of e (rectangle rule).
class PdsController {
 public:
  void configure(const PdsConfig& gains, double period) {
    if (!(period > 0)) throw std::invalid_argument("sampling.period must be > 0");
    g_ = gains;
    T_ = period;
    reset();
  }
  void reset() noexcept {
    integral_ = 0;
    last_ = PdsCommand{};
  }
  /// A non-finite measurement or command never reaches the actuator: the last finite command is
  /// held (zero before the first) and the integral is left unchanged.
  PdsCommand step(const Measurement& m, const ReferenceSample& r) noexcept {
    const PdsCommand c = pds_law(g_, m, r, integral_);
    if (!std::isfinite(c.tau) || !std::isfinite(c.F_b)) return last_;
    integral_ += (m.theta - r.r) * T_;
    last_ = c;
    return c;
  }

 private:
  PdsConfig g_;
  double T_ = 1e-3, integral_ = 0;
  PdsCommand last_;
};

/// PDS evaluated continuously inside the plant's residual, from the plant's own exact
/// sensor quantities; one auxiliary state (Int e) when ki != 0.
class ContinuousPds : public ContinuousFeedback {
 public:
  ContinuousPds(const PdsConfig& g, const Reference& ref, const Plant& plant) : g_(g), ref_(ref), plant_(plant) {}
  int aux_size() const override { return g_.ki != 0.0 ? 1 : 0; }
  /// Sample-and-hold measurement noise, as for the continuous MPOC (ContinuousMpoc::hold_noise):
  /// the law sees f q over the sample; the caller restarts the plant's history after each call.
  void hold_noise(const NoiseFactors& f) {
    f_ = f;
    noisy_ = true;
  }
  bool jumps_at_samples() const override { return noisy_; }
  void inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b, double* dtau,
              double* dF) override {
    const int n = plant_.dofs();
    const ReferenceSample r = ref_.evaluate(t);
    const auto& S = plant_.beam().op().stiffness;
    Measurement m = measurement_from_state(plant_.beam().op(), y);
    apply_noise(m, f_);  // all ones without noise
    const double z = aux_size() ? y(2 * n + 2) : 0.0;
    const PdsCommand c = pds_law(g_, m, r, z);
    tau = c.tau;
    F_b = c.F_b;
    if (dtau) {
      dtau[0] = -g_.kp * f_.theta;
      dtau[n + 1] = -g_.kd * f_.theta_d;
      if (aux_size()) dtau[2 * n + 2] = -g_.ki;
    }
    if (dF) {
      dF[n] += -g_.kpw * f_.w_tip;
      dF[2 * n + 1] += -g_.kdw * f_.w_tip_d;
      for (int k = 0; k < n; ++k) dF[1 + k] += g_.ksw * f_.w3_tip * S(n - 1, k);
    }
  }
  void aux_rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> zdot,
               Eigen::MatrixXd* dz) override {
    if (!aux_size()) return;
    zdot(0) = f_.theta * y(0) - ref_.evaluate(t).r;  // the integral of the measured error
    if (dz) (*dz)(0, 0) = f_.theta;
  }

 private:
  PdsConfig g_;
  Reference ref_;
  const Plant& plant_;
  NoiseFactors f_;
  bool noisy_ = false;
};

}  // namespace flexarm
