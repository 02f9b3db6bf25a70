#include "flexarm/loop/continuous_mpoc.hpp"

#include <cmath>
#include <limits>

namespace flexarm {

namespace {
// Forward differences over every component of y: f(yw, k, h) is called with yw = y + h e_k
// (the law has kinks at the boundary layer's edges, so one-sided differences suffice).
template <typename F>
void forward_columns(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& yw, F&& f) {
  yw = y;
  const double eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (int k = 0; k < y.size(); ++k) {
    const double h = eps * std::max(1e-3, std::abs(y(k)));
    const double keep = yw(k);
    yw(k) = keep + h;
    f(yw, k, h);
    yw(k) = keep;
  }
}
}  // namespace

ContinuousMpoc::ContinuousMpoc(MpocController<double>& controller, PdeObserver<double>* observer, const Reference& ref,
                               const Plant& plant, const ActuatorPath& actuators)
    : ctl_(controller), obs_(observer), ref_(ref), plant_(plant), act_(actuators) {
  n_ = plant.dofs();
  nobs_ = observer ? 2 * n_ : 0;
  nadapt_ = controller.settings().adaptation.enabled ? 4 : 0;
  base_ = 2 * n_ + 2;
  w_.resize(n_);
  v_.resize(n_);
  vd_.resize(n_);
  zw_.resize(nobs_ + nadapt_);
  zw2_.resize(nobs_ + nadapt_);
}

Eigen::VectorXd ContinuousMpoc::initial_aux(const Eigen::VectorXd& w_hat0, const Eigen::VectorXd& v_hat0) const {
  Eigen::VectorXd z(aux_size());
  if (nobs_) {
    z.head(n_) = w_hat0;
    z.segment(n_, n_) = v_hat0;
  }
  for (int i = 0; i < nadapt_; ++i) z(nobs_ + i) = ctl_.nominal().get(i);
  return z;
}

ReducedParameters<double> ContinuousMpoc::params_at(const Eigen::Ref<const Eigen::VectorXd>& y) const {
  ReducedParameters<double> p = ctl_.nominal();
  for (int i = 0; i < nadapt_; ++i) p.set(i, y(base_ + nobs_ + i));
  return p;
}

Measurement ContinuousMpoc::measured(const Eigen::Ref<const Eigen::VectorXd>& y) const {
  Measurement m = measurement_from_state(plant_.beam().op(), y);
  if (noisy_) apply_noise(m, noise_);
  return m;
}

MpocOutput ContinuousMpoc::law_at(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& u_ob) {
  const int n = n_;
  meas_ = measured(y);
  const Measurement& m = meas_;
  if (nobs_) {
    w_ = y.segment(base_, n);
    v_ = y.segment(base_ + n, n);
    const ObserverSettings& s = obs_->settings();
    u_ob = s.kp * (w_(n - 1) - m.w_tip) + s.kd * (v_(n - 1) - m.w_tip_d);
  } else {
    w_ = y.segment(1, n);
    v_ = y.segment(n + 2, n);
    u_ob = 0;
  }
  return ctl_.evaluate(m.theta, m.theta_d, w_, v_, u_ob, ref_.evaluate(t), params_at(y));
}

void ContinuousMpoc::plant_inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b, int* sat) {
  double u_ob = 0;
  const MpocOutput o = law_at(t, y, u_ob);
  double tc = o.tau, fc = o.F_b;
  const int s = act_.apply(tc, fc, tau, F_b);
  if (sat) *sat = s;
}

void ContinuousMpoc::inputs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, double& tau, double& F_b, double* dtau,
                            double* dF) {
  plant_inputs(t, y, tau, F_b);
  if (!dtau && !dF) return;
  forward_columns(y, yw_, [&](const Eigen::VectorXd& yp, int k, double h) {
    double tp = 0, fp = 0;
    plant_inputs(t, yp, tp, fp);
    // The Plant adds dF to the tip rows itself (J rows get -dF), so gradients are the raw ones.
    if (dtau) dtau[k] = (tp - tau) / h;
    if (dF) dF[k] += (fp - F_b) / h;
  });
}

void ContinuousMpoc::rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> zdot) {
  const int n = n_;
  double u_ob = 0;
  const MpocOutput o = law_at(t, y, u_ob);  // fills w_, v_ with the estimate and meas_ with what it measured
  double tc = o.tau, fc = o.F_b, tp = 0, fp = 0;
  act_.apply(tc, fc, tp, fp);  // the observer is driven by the (saturated) command, not the disturbance
  if (nobs_) {
    zdot.head(n) = v_;
    obs_->rhs(meas_, tc, fc, w_, v_, vd_);  // the law's measurement at this y (no second evaluation)
    zdot.segment(n, n) = vd_;
  }
  if (nadapt_) {
    const ReducedParameters<double> p = params_at(y);
    const BeamKinematics<double> k = ctl_.kinematics(y(0), y(n + 1), w_, v_, u_ob);
    const auto r = ctl_.adaptation_rates(k, p, o.e1, tc, fc);
    for (int i = 0; i < 4; ++i) {
      const double rate = std::isfinite(r[i]) ? r[i] : 0.0;
      zdot(nobs_ + i) = projection(p.get(i), ctl_.lower_bound(i), ctl_.upper_bound(i), rate);
    }
  }
}

void ContinuousMpoc::aux_rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> zdot,
                             Eigen::MatrixXd* dz) {
  rhs(t, y, zdot);
  if (!dz) return;
  zw_ = zdot;
  forward_columns(y, yw_, [&](const Eigen::VectorXd& yp, int k, double h) {
    rhs(t, yp, zw2_);
    dz->col(k) = (zw2_ - zw_) / h;
  });
  // w_hat' = v_hat: the exact rows (the plant's linear solver eliminates v_hat through them)
  if (nobs_) {
    dz->topRows(n_).setZero();
    for (int i = 0; i < n_; ++i) (*dz)(i, base_ + n_ + i) = 1.0;
  }
}

MpocOutput ContinuousMpoc::evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* w_hat,
                                    Eigen::VectorXd* v_hat, double* u_ob, int* saturated) {
  double uo = 0;
  MpocOutput o = law_at(t, y, uo);
  if (w_hat) *w_hat = w_;
  if (v_hat) *v_hat = v_;
  if (u_ob) *u_ob = uo;
  double tc = o.tau, fc = o.F_b, tp = 0, fp = 0;
  const int s = act_.apply(tc, fc, tp, fp);
  if (saturated) *saturated = s;
  if (!std::isfinite(o.tau) || !std::isfinite(o.F_b)) o.fault = ControllerFault::NonFiniteCommand;
  return o;
}

}  // namespace flexarm
