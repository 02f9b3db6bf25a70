#pragma once
/// @file continuous_mpoc.hpp
/// `loop.mode: continuous`: plant, observer and MPOC integrated together by IDA as one system.
/// The controller is evaluated inside the plant residual (as a simulation with the law inside an
/// ODE solver's right-hand side does); the observer's estimate (w_hat, v_hat) and the adapted
/// parameters s_hat are auxiliary states of the plant's DAE:
///   w_hat' = v_hat,  v_hat' = PdeObserver::rhs(...)  (the observer's continuous dynamics),
///   s_hat' = P(s_hat, s_l, s_h, MpocController::adaptation_rates(...))  (18).
/// The same observer and controller code as the sampled loop: the sampled path wraps the same
/// dynamics in its fixed-step integrators (generalised-alpha, explicit Euler + clamp).
/// The measurement is the plant's exact output, times the noise factors held over the current
/// sampling period (hold_noise(); all ones without noise): Section 5's q_hat = (0.95 + 0.1 n) q
/// with one draw per quantity and sample, applied to a continuous q. With noise the law jumps at
/// every sample (jumps_at_samples()), so the plant stops there and restarts its history.
/// Jacobians of the law and of the auxiliary dynamics are forward differences (the law is not
/// smooth everywhere).
/// Simulation side: not real-time.
#include <memory>

#include "flexarm/control/mpoc.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/loop/actuator_path.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/plant/plant.hpp"
#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

class ContinuousMpoc : public ContinuousFeedback {
 public:
  /// observer may be nullptr (exact-state feedback: the controller reads the plant's w, w_t).
  /// The observer must be configured (its settings give the injection gains); the controller too.
  ContinuousMpoc(MpocController<double>& controller, PdeObserver<double>* observer, const Reference& ref,
                 const Plant& plant, const ActuatorPath& actuators);

  int aux_size() const override { return nobs_ + nadapt_; }
  bool jumps_at_samples() const override { return noisy_; }
  bool aux_is_rate(int k) const override { return nobs_ > 0 && k >= nobs_ / 2 && k < nobs_; }
  void inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b, double* dtau,
              double* dF) override;
  void aux_rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> zdot,
               Eigen::MatrixXd* dz) override;

  /// Noise factors for the next sampling period (the sensor's draw). A change of the factors is
  /// a jump of the residual: the caller restarts the plant's history (Plant::restart_history()).
  /// The first call switches the law into sample-and-hold mode (jumps_at_samples()).
  void hold_noise(const NoiseFactors& f) {
    noise_ = f;
    noisy_ = true;
  }

  /// Initial auxiliary state: the observer's estimate and the nominal parameters.
  Eigen::VectorXd initial_aux(const Eigen::VectorXd& w_hat0, const Eigen::VectorXd& v_hat0) const;
  /// The controller's output (diagnostics) and actuator state at (t, y); also fills w_hat, v_hat.
  MpocOutput evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* w_hat = nullptr,
                      Eigen::VectorXd* v_hat = nullptr, double* u_ob = nullptr, int* saturated = nullptr);

 private:
  // commanded u (before saturation and disturbance) and the law's output at (t, y)
  MpocOutput law_at(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& u_ob);
  void plant_inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b, int* sat = nullptr);
  void rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> zdot);
  ReducedParameters<double> params_at(const Eigen::Ref<const Eigen::VectorXd>& y) const;
  // what the law and the observer see at y: the exact outputs times the held noise factors
  Measurement measured(const Eigen::Ref<const Eigen::VectorXd>& y) const;

  MpocController<double>& ctl_;
  PdeObserver<double>* obs_;
  Reference ref_;
  const Plant& plant_;
  ActuatorPath act_;
  int n_ = 0, nobs_ = 0, nadapt_ = 0, base_ = 0;
  bool noisy_ = false;
  NoiseFactors noise_;
  Measurement meas_;  // the last law_at()'s measurement, reused by rhs() at the same y
  Eigen::VectorXd yw_, zw_, zw2_, w_, v_, vd_;
};

}  // namespace flexarm
