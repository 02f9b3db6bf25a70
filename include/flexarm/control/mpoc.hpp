#pragma once
/// @file mpoc.hpp
/// MPOC: the paper's MIMO Lyapunov boundary controller (Section 4, Theorem 2, Table 2), with the
/// corrections of docs/model-interpretation.md R2-R4 (derivation: docs/mpoc.md).
///
/// Block (Drake style)
///  - inputs : measured theta, thd; the beam estimate w_hat, v_hat on the unknown nodes (from the
///             observer, or the plant's state for exact-state feedback); the observer input u_ob;
///             the reference theta_r, thd_r, thdd_r;
///  - state  : the adapted parameter estimate s_hat = [M, s1, s2, m] (16) (constant when adaptation
///             is off) and the last finite command (held on a fault);
///  - outputs: u = [tau, F_b] and the diagnostics e1, e2, V, V_t, V_f, delta1, delta2, xi0.
///
/// The law. With the reduced form M q'' + h = B u evaluated on the estimate (beam/reduced_model.hpp)
///   e1 = (thd - thd_r) + lambda_theta (theta - theta_r),  e2 = w_t(l) + lambda_omega w(l)       (79)
///   v  = -M^-1 h + [-thdd_r + lambda_theta (thd - thd_r); lambda_omega w_t(l)],  gamma = M^-1 B  (80-81)
///   V  = e1^2/2 + e2^2/2 + c_f/2 int (w_t^2 + s1 w''^2)                                       (85-87)
/// and the boundary power identity d/dt c_f/2 int(...) = c_f (thd^2 I_ww - thdd I_xi - s1 w'''(l) w_t(l))
/// (docs/model-interpretation.md R4), requiring dV_t/dt = -delta1^2 - xi_d1 and dV_f/dt = -delta2^2 - xi_d2 gives the
/// 2x2 system (99)-(100). Its matrix has determinant e1 e2 det(gamma); dividing row 1 by e1 and
/// row 2 by e2 gives, exactly for e1, e2 != 0,
///   gamma u = rho,
///   rho1 = -v1 - (c_delta1^2 |v1| + D1) sgn(e1)
///   rho2 = -v2 - (delta2^2 + xi_d2 + c_f (X - I_xi rho1)) / e2,   X = thd^2 I_ww - v0_1 I_xi - s1 w'''(l) w_t(l)
/// with delta1 = c_delta1 sqrt|e1 v1|, delta2 = c_delta2 sqrt|xi0|, xi0 = e2 v2 + c_f X, and the
/// robust terms of (90), (98) for disturbance bounds |d_tau| <= D_tau, |d_F| <= D_F acting as
/// B (u + d). The boundary layer of Remark 13 replaces sgn(e) and 1/e near e = 0
/// (saturation: e/max(|e|, zeta), e/max(e^2, zeta^2); tanh: tanh(e/zeta), tanh(e/zeta)^2 / e),
/// so that the command is continuous and bounded; outside the layer the saturation form is the
/// exact solution (dV/dt = -delta1^2 - delta2^2).
///
/// Adaptation (Assumptions 5-6, Lemma 1): certainty-equivalence gradient law for
/// V + sum s_tilde_i^2 / (2 Gamma_i): s_hat_i' = Gamma_i P(s_hat_i, s_l, s_h, e1 d thdd / d s_i),
/// with the projection P of (18); the sampled form is an explicit Euler step followed by a clamp
/// to [s_l, s_h] (docs/mpoc.md explains why the paper's regressors (64)-(67) are not used).
///
/// configure() allocates, validates and may throw. step() and evaluate() are noexcept and
/// allocation-free; step() never returns a non-finite command.
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/control/controller.hpp"
#include "flexarm/control/mpoc_settings.hpp"
#include "flexarm/control/reference.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/numerics/ranges.hpp"
#include "flexarm/sensors/measurement_limits.hpp"

namespace flexarm {

/// The implicit (backward Euler) boundary layer: the solution x of x = e - step sat(x / zeta)
/// (zeta > 0), or of x in e - step Sgn(x) with the set-valued sign (zeta = 0). With step = T K
/// (K >= 0 the reaching gain) and g = step / zeta:
///  - |e| <= zeta + step: x = e zeta / (zeta + step) = e / (1 + g) (inside the layer);
///  - otherwise x = e - step sgn(e) (outside: a reaching step of bounded length).
/// It is the resolvent of a maximal monotone operator, hence |x| <= |e| and
/// |x(e) - x(e')| <= |e - e'| for every step >= 0 (a contraction for any g). Pure, RT-safe.
template <typename Scalar>
Scalar implicit_layer(Scalar e, Scalar step, Scalar zeta) noexcept {
  using std::abs;
  if (!(step > Scalar(0))) return e;
  if (abs(e) <= zeta + step) return zeta > Scalar(0) ? e * (zeta / (zeta + step)) : Scalar(0);
  return e > Scalar(0) ? e - step : e + step;
}


/// Projection (18): the update direction e, zeroed when it would push s_hat out of [lo, hi]. RT-safe.
template <typename Scalar>
Scalar projection(Scalar s_hat, Scalar lo, Scalar hi, Scalar e) noexcept {
  if (s_hat >= hi && e > 0) return Scalar(0);
  if (s_hat <= lo && e < 0) return Scalar(0);
  return e;
}

/// One sampled adaptation step: s <- clamp(s + T P(s, lo, hi, rate), lo, hi) (discrete Lemma 1:
/// the estimate never leaves [lo, hi]). A non-finite rate leaves s unchanged. RT-safe.
template <typename Scalar>
Scalar projected_update(Scalar s_hat, Scalar lo, Scalar hi, Scalar rate, Scalar T) noexcept {
  if (!std::isfinite(double(rate))) return s_hat;
  const Scalar s = s_hat + T * projection(s_hat, lo, hi, rate);
  return s < lo ? lo : (s > hi ? hi : s);
}

/// Regularised sgn(e) and 1/e of the boundary layer (Remark 13). RT-safe.
template <typename Scalar>
Scalar regularized_sign(Scalar e, Scalar zeta, Regularization r) noexcept {
  using std::abs;
  using std::tanh;
  if (r == Regularization::Tanh) return tanh(e / zeta);
  if (r == Regularization::Saturation && zeta > 0) return e / (abs(e) > zeta ? abs(e) : zeta);
  return e > 0 ? Scalar(1) : (e < 0 ? Scalar(-1) : Scalar(0));
}
template <typename Scalar>
Scalar regularized_inverse(Scalar e, Scalar zeta, Regularization r) noexcept {
  using std::tanh;
  if (r == Regularization::Tanh) {
    if (e == Scalar(0)) return Scalar(0);
    const Scalar t = tanh(e / zeta);
    return t * t / e;
  }
  if (r == Regularization::Saturation && zeta > 0) return e / (e * e > zeta * zeta ? e * e : zeta * zeta);
  return Scalar(1) / e;  // no layer: infinite at e = 0 (caught as a fault by step())
}

/// Output of one controller evaluation.
struct MpocOutput {
  double tau = 0, F_b = 0;
  double e1 = 0, e2 = 0, V = 0, V_t = 0, V_f = 0, delta1 = 0, delta2 = 0, xi0 = 0;
  /// why the safe command was returned (control/controller.hpp): NonFiniteInput (measurement,
  /// estimate or reference), NonFiniteCommand (singular law without boundary layer),
  /// CommandReplaced (the loop's last guard), MeasurementOutOfRange (faults.theta_max, theta_d_max),
  /// EstimateOutOfRange (faults.estimate_max: diverged observer); docs/hardening.md
  ControllerFault fault = ControllerFault::Ok;
  std::array<double, 4> s_hat{{0, 0, 0, 0}};  ///< parameter estimate used [M, s1, s2, m]
  /// implicit form: the predicted sliding variables e^+ of the next sample (0 otherwise)
  double e1_next = 0, e2_next = 0;
};

template <typename Scalar = double, int N = Eigen::Dynamic>
class MpocController {
 public:
  using Op = SpatialOperator<Scalar, N>;
  using DofVector = typename Op::DofVector;
  using NodeVector = typename Op::NodeVector;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  /// The controller's nominal model and operator (the estimate's grid). Not RT.
  MpocController(const Model& nominal, const Op& op) : model_(nominal), op_(op), beam_(nominal, op) {}

  /// Validate, allocate and reset for the sample period T. Throws std::invalid_argument. Not RT.
  void configure(const MpocSettings& s, Scalar T) {
    validate_mpoc_settings(s);
    check_range(sampling_period_range(), double(T));
    s_ = s;
    T_ = T;
    nominal_ = ReducedParameters<Scalar>::from_model(model_);
    for (int i = 0; i < 4; ++i) {
      lo_[i] = Scalar(s.adaptation.lower) * nominal_.get(i);
      hi_[i] = Scalar(s.adaptation.upper) * nominal_.get(i);
    }
    Sw_.setZero(op_.dofs());
    w2_.setZero(op_.nodes());
    // implicit form: the elastic hub term l w'''(l) + w''(0) = hub_row . w (as BeamKinematics::hub)
    // and the low-pass coefficient of the equivalent-control estimate (exact for a held input)
    const int n = op_.dofs();
    hub_row_.setZero(n);
    for (int i = 0; i < n - 1; ++i) hub_row_ += op_.xi(i) * op_.stiffness.row(i).transpose();
    const double pi = 3.14159265358979323846;
    lp_a_ = s.equivalent_bandwidth > 0 ? Scalar(std::exp(-2.0 * pi * s.equivalent_bandwidth * double(T))) : Scalar(0);
    lp_b_ = s.drift_bandwidth > 0 ? Scalar(std::exp(-2.0 * pi * s.drift_bandwidth * double(T))) : Scalar(1);
    configured_ = true;
    reset();
  }

  /// Restart: estimates back to nominal, held command zero. RT-safe.
  void reset() noexcept {
    params_ = nominal_;
    last_ = MpocOutput{};
    hub_f_ = w3_f_ = Scalar(0);
    d_[0] = d_[1] = pred_[0] = pred_[1] = Scalar(0);
    have_prediction_ = false;
    for (int i = 0; i < 4; ++i) last_.s_hat[i] = double(params_.get(i));
  }

  /// Analysis only, NOT real-time (allocates): the controller's own state that the next step()
  /// reads, for the finite-difference linearisation of the real-time path (loop/linear_analysis.hpp,
  /// docs/mpoc-implicit.md "Linear analysis"). Only the entries that act are listed: the low-passed
  /// elastic terms [hub_f, w3_f] (implicit form, equivalent_bandwidth > 0), the drift correction and
  /// the last prediction [d1, d2, e1^+, e2^+] (implicit form, drift_bandwidth > 0), the parameter
  /// estimate s_hat (adaptation on). The held command (used on a fault only) is not state here.
  Eigen::VectorXd linear_state() const {
    Eigen::VectorXd x(linear_state_size());
    int k = 0;
    if (filters_elastic()) {
      x(k++) = double(hub_f_);
      x(k++) = double(w3_f_);
    }
    if (corrects_drift())
      for (double v : {double(d_[0]), double(d_[1]), double(pred_[0]), double(pred_[1])}) x(k++) = v;
    if (s_.adaptation.enabled)
      for (int i = 0; i < 4; ++i) x(k++) = double(params_.get(i));
    return x;
  }
  /// Sets the state of linear_state() (a running controller: the last prediction is taken as
  /// made). Analysis only, NOT real-time; throws std::invalid_argument on a wrong size.
  void set_linear_state(const Eigen::VectorXd& x) {
    if (x.size() != linear_state_size()) throw std::invalid_argument("MpocController::set_linear_state: wrong size");
    int k = 0;
    if (filters_elastic()) {
      hub_f_ = Scalar(x(k++));
      w3_f_ = Scalar(x(k++));
    }
    if (corrects_drift()) {
      for (Scalar* v : {&d_[0], &d_[1], &pred_[0], &pred_[1]}) *v = Scalar(x(k++));
      have_prediction_ = true;
    }
    if (s_.adaptation.enabled)
      for (int i = 0; i < 4; ++i) params_.set(i, Scalar(x(k++)));
  }

  /// Evaluate the law on a state with given parameter estimates (no state change): what the
  /// continuous loop calls inside the plant residual. May return non-finite values (zeta = 0).
  /// RT-safe (uses the controller's workspace, hence non-const).
  template <typename V1, typename V2>
  MpocOutput evaluate(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w_hat, const Eigen::MatrixBase<V2>& v_hat,
                      Scalar u_ob, const ReferenceSample& ref, const ReducedParameters<Scalar>& p) noexcept {
    const BeamKinematics<Scalar> k = kin(theta, thd, w_hat, v_hat, u_ob);
    w2_.noalias() = op_.D[2] * w_hat;
    const Scalar bend = op_.weights.dot(w2_.cwiseAbs2());
    return law(k, p, ref, bend);
  }

  /// Adaptation rates s_hat' = Gamma e1 d thdd / d s (before projection) at the applied command.
  /// O(1) given the kinematics; RT-safe.
  std::array<Scalar, 4> adaptation_rates(const BeamKinematics<Scalar>& k, const ReducedParameters<Scalar>& p, Scalar e1,
                                         Scalar tau, Scalar F_b) const noexcept {
    std::array<Scalar, 4> r{{0, 0, 0, 0}};
    for (int i = 0; i < 4; ++i) {
      if (s_.adaptation.gain[i] == 0) continue;
      const Scalar h = Scalar(1e-6) * nominal_.get(i);
      ReducedParameters<Scalar> pp = p, pm = p;
      pp.set(i, p.get(i) + h);
      pm.set(i, p.get(i) - h);
      const Scalar dthdd = (reduced_form(k, pp).accelerations(tau, F_b)(0) - reduced_form(k, pm).accelerations(tau, F_b)(0)) /
                           (Scalar(2) * h);
      r[i] = Scalar(s_.adaptation.gain[i]) * e1 * dthdd;
    }
    return r;
  }

  /// One sample of Table 2 (x-xvi): the command held over [nT, (n+1)T), then the adaptation step;
  /// the law is law() (discretization explicit) or law_implicit() on the low-passed elastic terms.
  /// RT-safe: noexcept, no allocation, bounded work (two O(N^2) products, O(1) otherwise). A
  /// non-finite input or command, a measurement or estimate outside settings().limits, returns
  /// the safe command (hold or zero) with fault != 0 (fault codes at MpocOutput::fault).
  template <typename V1, typename V2>
  MpocOutput step(const Measurement& m, const ReferenceSample& ref, const Eigen::MatrixBase<V1>& w_hat,
                  const Eigen::MatrixBase<V2>& v_hat, Scalar u_ob) noexcept {
    MpocOutput out;
    const bool finite_in = configured_ && std::isfinite(m.theta) && std::isfinite(m.theta_d) && std::isfinite(ref.r) &&
                           std::isfinite(ref.rd) && std::isfinite(ref.rdd) && std::isfinite(double(u_ob)) &&
                           w_hat.allFinite() && v_hat.allFinite() &&
                           (s_.discretization != MpocDiscretization::Implicit ||
                            (std::isfinite(m.w_tip) && std::isfinite(m.w_tip_d)));
    if (finite_in && !hub_in_range(m, s_.limits)) return safe_output(ControllerFault::MeasurementOutOfRange);
    if (finite_in && !estimate_in_range(w_hat, s_.limits, model_.length())) return safe_output(ControllerFault::EstimateOutOfRange);
    if (finite_in) {
      BeamKinematics<Scalar> k = kin(Scalar(m.theta), Scalar(m.theta_d), w_hat, v_hat, u_ob);
      w2_.noalias() = op_.D[2] * w_hat;
      if (s_.discretization == MpocDiscretization::Implicit) {
        const Scalar hub_raw = k.hub, hub_rate = hub_row_.dot(v_hat);
        const Scalar T = T_;
        // the prediction is the arm's: its tip is measured, and the observer's injection u_ob acts
        // on the observer's copy only (docs/mpoc-implicit.md)
        k.w_tip = Scalar(m.w_tip);
        k.v_tip = Scalar(m.w_tip_d);
        k.u_ob = Scalar(0);
        filter_elastic(k);
        out = law_implicit(k, params_, ref, op_.weights.dot(w2_.cwiseAbs2()), T, hub_raw, hub_rate, d_[0], d_[1]);
        // the drift the reduced model missed over the last period, (e - e^+_predicted) / T, low-passed:
        // added to v from the next sample on (one-step-delayed equivalent-control estimate)
        if (std::isfinite(out.tau) && std::isfinite(out.F_b)) {
          if (have_prediction_) {
            const Scalar g = Scalar(1) - lp_b_;
            d_[0] += g * (Scalar(out.e1) - pred_[0]) / T;
            d_[1] += g * (Scalar(out.e2) - pred_[1]) / T;
          }
          pred_[0] = Scalar(out.e1_next);
          pred_[1] = Scalar(out.e2_next);
          have_prediction_ = true;
        }
      } else {
        out = law(k, params_, ref, op_.weights.dot(w2_.cwiseAbs2()));
      }
      if (std::isfinite(out.tau) && std::isfinite(out.F_b)) {
        if (s_.adaptation.enabled) {
          const auto r = adaptation_rates(k, params_, Scalar(out.e1), Scalar(out.tau), Scalar(out.F_b));
          for (int i = 0; i < 4; ++i) params_.set(i, projected_update(params_.get(i), lo_[i], hi_[i], r[i], T_));
        }
        last_ = out;
        return out;
      }
      // the law's diagnostics are kept, the command is the safe one
      const MpocOutput safe = safe_output(ControllerFault::NonFiniteCommand);
      out.tau = safe.tau;
      out.F_b = safe.F_b;
      out.fault = ControllerFault::NonFiniteCommand;
      out.s_hat = safe.s_hat;
      return out;
    }
    return safe_output(ControllerFault::NonFiniteInput);
  }

  /// The block-shape step (control/controller.hpp): the same law on the input's estimate. RT-safe.
  template <int M>
  MpocOutput step(const ControllerInput<Scalar, M>& in) noexcept {
    return step(in.m, in.ref, in.w_hat, in.v_hat, in.u_ob);
  }

  /// The safe command with the given fault code: the last finite command (fault_action hold)
  /// or zero torque and force (fault_action zero); no state change. RT-safe.
  MpocOutput safe_output(ControllerFault fault) const noexcept {
    MpocOutput out;
    out.tau = s_.fault_hold ? last_.tau : 0.0;
    out.F_b = s_.fault_hold ? last_.F_b : 0.0;
    out.fault = fault;
    for (int i = 0; i < 4; ++i) out.s_hat[i] = double(params_.get(i));
    return out;
  }

  /// The law on precomputed sums; bend = int w''^2. Pure, O(1), RT-safe.
  MpocOutput law(const BeamKinematics<Scalar>& k, const ReducedParameters<Scalar>& p, const ReferenceSample& ref,
                 Scalar bend) const noexcept {
    using std::abs;
    using std::sqrt;
    const ReducedForm<Scalar> rf = reduced_form(k, p);
    const Eigen::Matrix<Scalar, 2, 2> Minv = rf.M.inverse();
    const Eigen::Matrix<Scalar, 2, 1> v0 = -Minv * rf.h;  // (93)
    const Eigen::Matrix<Scalar, 2, 2> gamma = Minv * rf.B;  // (81) = (94)
    const Scalar lt = Scalar(s_.lambda_theta), lw = Scalar(s_.lambda_omega), cf = Scalar(s_.c_f);
    const Scalar de = k.thd - Scalar(ref.rd), ee = k.theta - Scalar(ref.r);
    const Scalar e1 = de + lt * ee;                      // (79)
    const Scalar e2 = k.v_tip + lw * k.w_tip;
    const Scalar v1 = v0(0) - Scalar(ref.rdd) + lt * de;  // (80)
    const Scalar v2 = v0(1) + lw * k.v_tip;
    const Scalar s1 = p.s1;
    // distributed boundary power with the model's own thdd: X = thd^2 I_ww - v0_1 I_xi - s1 w'''(l) w_t(l)
    const Scalar Iww = k.qwv_in, Ixi = k.qxv_in;
    const Scalar X = k.thd * k.thd * Iww - v0(0) * Ixi - s1 * k.w3 * k.v_tip;
    const Scalar xi0 = e2 * v2 + cf * X;  // (97), corrected
    const Scalar cd1 = Scalar(s_.c_delta1), cd2 = Scalar(s_.c_delta2);
    const Scalar delta1 = cd1 * sqrt(abs(e1 * v1)), delta2 = cd2 * sqrt(abs(xi0));
    const Scalar sg1 = regularized_sign(e1, Scalar(s_.zeta1), s_.regularization);
    const Scalar inv2 = regularized_inverse(e2, Scalar(s_.zeta2), s_.regularization);
    // robust terms: xi_d1 / e1 = sgn(e1) sup|gamma_1 . d|, xi_d2 = sup |row 2 of (99) . d|
    const Scalar Dt = Scalar(s_.d_tau_bound), DF = Scalar(s_.d_F_bound);
    const Scalar D1 = abs(gamma(0, 0)) * Dt + abs(gamma(0, 1)) * DF;
    const Scalar rho1 = -v1 - (cd1 * cd1 * abs(v1) + D1) * sg1;
    const Scalar m21 = e2 * gamma(1, 0) - cf * gamma(0, 0) * Ixi, m22 = e2 * gamma(1, 1) - cf * gamma(0, 1) * Ixi;
    const Scalar xid2 = abs(m21) * Dt + abs(m22) * DF;
    const Scalar rho2 = -v2 - (delta2 * delta2 + xid2 + cf * (X - Ixi * rho1)) * inv2;
    const Eigen::Matrix<Scalar, 2, 1> u = gamma.inverse() * Eigen::Matrix<Scalar, 2, 1>(rho1, rho2);
    MpocOutput o;
    o.tau = double(u(0));
    o.F_b = double(u(1));
    o.e1 = double(e1);
    o.e2 = double(e2);
    o.V_t = double(Scalar(0.5) * e1 * e1);
    o.V_f = double(Scalar(0.5) * e2 * e2 + Scalar(0.5) * cf * (k.qv2 + s1 * bend));
    o.V = o.V_t + o.V_f;
    o.delta1 = double(delta1);
    o.delta2 = double(delta2);
    o.xi0 = double(xi0);
    for (int i = 0; i < 4; ++i) o.s_hat[i] = double(p.get(i));
    return o;
  }

  /// The implicit (backward-Euler) law of one sample (docs/mpoc-implicit.md), on sums k whose
  /// elastic terms hub and w3 are the caller's estimate (step(): low-passed), with the raw elastic
  /// hub term hub_raw = l w'''(l) + w''(0) and its rate hub_rate for the root damping. With
  /// e_i^+ = e_i + T (v_i + (gamma u)_i) the one-sample prediction of the reduced model, the
  /// command makes e^+ the backward-Euler solution of the set-valued law,
  ///   e1^+ = e1 - T K1 sat(e1^+ / zeta1),  e2^+ = e2 - T K2 sat(e2^+ / zeta2),
  /// with the Table 2 gains K1 = c_delta1^2 |v1| + D1 and K2 = max(0, delta2^2 + xi_d2 +
  /// c_f (X - I_xi rho1)) / max(|e2|, zeta2) (the continuous law written as rho_i = -v_i - K_i
  /// sat(e_i / zeta_i)), each clamped to [reach_min_i, reach_max_i]; then rho = (e^+ - e) / T - v,
  /// gamma u = rho.
  /// As T -> 0 (no floors or bounds, no filter, k_b = 0) this is law(). Pure, O(1), RT-safe.
  MpocOutput law_implicit(const BeamKinematics<Scalar>& k, const ReducedParameters<Scalar>& p, const ReferenceSample& ref,
                          Scalar bend, Scalar T, Scalar hub_raw, Scalar hub_rate, Scalar d1 = Scalar(0),
                          Scalar d2 = Scalar(0)) const noexcept {
    using std::abs;
    using std::sqrt;
    const ReducedForm<Scalar> rf = reduced_form(k, p);
    const Eigen::Matrix<Scalar, 2, 2> Minv = rf.M.inverse();
    const Eigen::Matrix<Scalar, 2, 1> v0 = -Minv * rf.h;
    const Eigen::Matrix<Scalar, 2, 2> gamma = Minv * rf.B;
    const Scalar lt = Scalar(s_.lambda_theta), lw = Scalar(s_.lambda_omega), cf = Scalar(s_.c_f);
    const Scalar EI = p.s1 * p.m / p.l, kb = Scalar(s_.root_damping) * EI;
    const Scalar de = k.thd - Scalar(ref.rd), ee = k.theta - Scalar(ref.r);
    // root damping: the hub rate tracks thd_r + k_b EI (l w'''(l) + w''(0)) (an admittance at the hub)
    const Scalar e1 = de - kb * hub_raw + lt * ee;
    const Scalar e2 = k.v_tip + lw * k.w_tip;
    const Scalar v1 = v0(0) - Scalar(ref.rdd) + lt * de - kb * hub_rate + d1;
    const Scalar v2 = v0(1) + lw * k.v_tip + d2;
    const Scalar s1 = p.s1;
    const Scalar Iww = k.qwv_in, Ixi = k.qxv_in;
    const Scalar X = k.thd * k.thd * Iww - v0(0) * Ixi - s1 * k.w3 * k.v_tip;
    const Scalar xi0 = e2 * v2 + cf * X;
    const Scalar cd1 = Scalar(s_.c_delta1), cd2 = Scalar(s_.c_delta2);
    const Scalar delta1 = cd1 * sqrt(abs(e1 * v1)), delta2 = cd2 * sqrt(abs(xi0));
    const bool layer = s_.regularization != Regularization::None;
    const Scalar z1 = layer ? Scalar(s_.zeta1) : Scalar(0), z2 = layer ? Scalar(s_.zeta2) : Scalar(0);
    const Scalar Dt = Scalar(s_.d_tau_bound), DF = Scalar(s_.d_F_bound);
    auto bounded = [](Scalar K, double kmin, double kmax) {
      if (K < Scalar(kmin)) K = Scalar(kmin);
      return kmax > 0 && K > Scalar(kmax) ? Scalar(kmax) : K;
    };
    const Scalar K1 =
        bounded(cd1 * cd1 * abs(v1) + abs(gamma(0, 0)) * Dt + abs(gamma(0, 1)) * DF, s_.reach_min1, s_.reach_max1);
    const Scalar x1 = implicit_layer(e1, T * K1, sampled_layer(z1, T * K1));
    const Scalar rho1 = (x1 - e1) / T - v1;
    const Scalar m21 = e2 * gamma(1, 0) - cf * gamma(0, 0) * Ixi, m22 = e2 * gamma(1, 1) - cf * gamma(0, 1) * Ixi;
    const Scalar num = delta2 * delta2 + abs(m21) * Dt + abs(m22) * DF + cf * (X - Ixi * rho1);
    const Scalar den = abs(e2) > z2 ? abs(e2) : z2;
    const Scalar K2 = bounded(num > Scalar(0) && den > Scalar(0) ? num / den : Scalar(0), s_.reach_min2, s_.reach_max2);
    const Scalar x2 = implicit_layer(e2, T * K2, sampled_layer(z2, T * K2));
    const Scalar rho2 = (x2 - e2) / T - v2;
    const Eigen::Matrix<Scalar, 2, 1> u = gamma.inverse() * Eigen::Matrix<Scalar, 2, 1>(rho1, rho2);
    MpocOutput o;
    o.tau = double(u(0));
    o.F_b = double(u(1));
    o.e1 = double(e1);
    o.e2 = double(e2);
    o.V_t = double(Scalar(0.5) * e1 * e1);
    o.V_f = double(Scalar(0.5) * e2 * e2 + Scalar(0.5) * cf * (k.qv2 + s1 * bend));
    o.V = o.V_t + o.V_f;
    o.delta1 = double(delta1);
    o.delta2 = double(delta2);
    o.xi0 = double(xi0);
    o.e1_next = double(x1);
    o.e2_next = double(x2);
    for (int i = 0; i < 4; ++i) o.s_hat[i] = double(p.get(i));
    return o;
  }

  /// The layer width of the implicit map for a reaching step T K: max(zeta, T K / g_max), so that
  /// the per-sample gain T K / width inside the layer is at most g_max (layer_gain_max; 0: zeta
  /// unchanged). Pure, RT-safe.
  Scalar sampled_layer(Scalar zeta, Scalar step) const noexcept {
    if (!(s_.layer_gain_max > 0)) return zeta;
    const Scalar w = step / Scalar(s_.layer_gain_max);
    return w > zeta ? w : zeta;
  }

  /// The elastic hub term l w'''(l) + w''(0) of a nodal deflection (as BeamKinematics::hub). RT-safe.
  template <typename V>
  Scalar hub_term(const Eigen::MatrixBase<V>& w) const noexcept { return hub_row_.dot(w); }

  const ReducedParameters<Scalar>& parameters() const noexcept { return params_; }
  const ReducedParameters<Scalar>& nominal() const noexcept { return nominal_; }
  Scalar lower_bound(int i) const noexcept { return lo_[i]; }
  Scalar upper_bound(int i) const noexcept { return hi_[i]; }
  const MpocSettings& settings() const noexcept { return s_; }
  const Op& op() const noexcept { return op_; }
  /// workspace access for continuous-loop callers that evaluate the kinematics themselves
  BeamKinematics<Scalar> kinematics(Scalar theta, Scalar thd, const DofVector& w, const DofVector& v, Scalar u_ob) noexcept {
    return kin(theta, thd, w, v, u_ob);
  }

 private:
  // the sums of the state, with the internal model's extension terms (docs/model.md) when it has any
  template <typename V1, typename V2>
  BeamKinematics<Scalar> kin(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                             Scalar u_ob) noexcept {
    BeamKinematics<Scalar> k = beam_kinematics(op_, theta, thd, w, v, Sw_, u_ob);
    add_extension_terms(beam_, k, w, v, Sw_);  // Sw_ is free again: reused as the workspace
    return k;
  }

  bool filters_elastic() const noexcept { return s_.discretization == MpocDiscretization::Implicit && lp_a_ > Scalar(0); }
  bool corrects_drift() const noexcept { return s_.discretization == MpocDiscretization::Implicit && lp_b_ < Scalar(1); }
  int linear_state_size() const noexcept {
    return (filters_elastic() ? 2 : 0) + (corrects_drift() ? 4 : 0) + (s_.adaptation.enabled ? 4 : 0);
  }

  // the equivalent-control estimate of the implicit form: a first-order low-pass (corner
  // equivalent_bandwidth) of the elastic sums hub and w3, started from zero (an initial estimate
  // is not trusted before the observer has had time to correct it)
  void filter_elastic(BeamKinematics<Scalar>& k) noexcept {
    if (!(lp_a_ > Scalar(0))) return;
    hub_f_ = lp_a_ * hub_f_ + (Scalar(1) - lp_a_) * k.hub;
    w3_f_ = lp_a_ * w3_f_ + (Scalar(1) - lp_a_) * k.w3;
    k.hub = hub_f_;
    k.w3 = w3_f_;
  }

  Model model_;
  Op op_;
  BeamDynamics<Scalar, N> beam_;  ///< the internal model's beam equations (extension terms only)
  MpocSettings s_;
  Scalar T_{1e-3};
  ReducedParameters<Scalar> nominal_, params_;
  std::array<Scalar, 4> lo_{}, hi_{};
  DofVector Sw_;
  NodeVector w2_;
  DofVector hub_row_;
  Scalar lp_a_{0}, hub_f_{0}, w3_f_{0};
  Scalar lp_b_{1}, d_[2] = {0, 0}, pred_[2] = {0, 0};  ///< drift correction d and the last prediction e^+
  bool have_prediction_ = false;
  MpocOutput last_;
  bool configured_ = false;
};

}  // namespace flexarm
