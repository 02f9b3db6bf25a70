#pragma once
/// @file pde_observer.hpp
/// The PDE partial-state observer (21)-(26) as a fixed-rate, real-time block.
///
/// Block (Drake style)
///  - inputs : measured theta, thd, w(l), w_t(l) (and thdd when measured), the applied inputs
///             (tau, F_b) held over the sample;
///  - state  : estimated nodal deflections w_hat, rates v_hat, and the last accelerations
///             [thdd_hat, vd_hat] (generalised-alpha history);
///  - outputs: w_hat(xi), w_t_hat(xi), the observer input u_ob, the joint acceleration used.
///
/// The observer is a copy of the beam equations (beam/beam_dynamics.hpp, the same class the
/// plant uses) driven by the measured theta, thd, with the observer input u_ob at the tip
/// as in (23): w_hat_tt(l) - w_hat(l) thd^2 + l thdd + g cos(theta) - s2 w_hat'''(l) + u_ob = F_b / M.
/// The tip error then obeys z_tt(l) = thd^2 z(l) + s2 z'''(l) + u_ob + d2 (28): u_ob must oppose
/// z_t(l) (docs/model-interpretation.md R5; the sign printed in (32) would feed the error).
/// Injection: u_ob = -kp z(l) - kd z_t(l), z = w - w_hat (docs/observer.md for the paper's variant).
///
/// Time stepping: generalised-alpha (Chung and Hulbert 1993), second order, unconditionally
/// stable, with spectral radius rho_inf at infinite frequency, so the unresolved stiff beam modes
/// (eigenvalues ~ N^8) are damped instead of ringing. The stiff linear part (EI S and the tip
/// injection) is implicit with a matrix factorised once in configure(); the hub coupling row (21)
/// is solved with it through a Schur complement, so thdd from the model is implicit too.
/// The small time-varying terms (thd^2 w, Coriolis, w^2 in the hub inertia) are explicit.
///
/// configure() allocates, validates and may throw. step() is noexcept, does not allocate (fixed
/// or dynamic size, once configured), costs one LU solve of size N plus O(N) work.
#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include "flexarm/beam/beam_dynamics.hpp"
#include "flexarm/beam/generalized_alpha.hpp"
#include "flexarm/observer/observer_settings.hpp"
#include "flexarm/numerics/dense_factorizations.hpp"
#include "flexarm/sensors/measurement.hpp"
#include "flexarm/numerics/ranges.hpp"
#include "flexarm/sensors/measurement_limits.hpp"

namespace flexarm {

/// Checks shared by the observers' configure(); throws std::invalid_argument naming the key.
inline void validate_observer_settings(const ObserverSettings& s, double T) {
  check_range(sampling_period_range(), T);
  visit_ranges(s, CheckRange{});
  validate_fault_limits(s.limits);
}

/// Outcome of one observer step (CSV column observer_status): 1 = the measurement was non-finite
/// or outside settings().limits (sample rejected, state unchanged); 2 = the step gave a
/// non-finite result (state restored) or an estimate beyond faults.estimate_max (diverged).
enum class ObserverStatus { Ok = 0, RejectedMeasurement = 1, Diverged = 2 };

template <typename Scalar = double, int N = Eigen::Dynamic>
class PdeObserver {
 public:
  using Beam = BeamDynamics<Scalar, N>;
  using Op = typename Beam::Op;
  using DofVector = typename Beam::DofVector;
  using DofMatrix = typename Beam::DofMatrix;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  PdeObserver(const Model& model, const Op& op) : beam_(model, op) {}

  /// Validate and prefactorise for the sample period T. May throw std::invalid_argument. Not RT.
  void configure(const ObserverSettings& s, Scalar T) {
    validate_observer_settings(s, double(T));
    s_ = s;
    ga_.configure(Scalar(s.rho_inf), T / Scalar(s.substeps));
    const int n = beam_.dofs();
    const Model& md = beam_.model();
    const Scalar M = Scalar(md.tip_mass());
    K_ = Scalar(md.EI()) * beam_.op().stiffness;
    // Injection: the tip damper kd is implicit in both variants (explicit damping through the
    // light hub's coupling is unstable at T = 1 ms); the PD spring kp is implicit too, while the
    // paper variant's state-dependent terms are explicit, held over the step.
    if (!s.paper_injection) K_(n - 1, n - 1) += M * Scalar(s.kp);
    cd_ = M * Scalar(s.kd);  // damping only on the tip rate
    // the generalised-alpha matrix da_da M + dv_da C + dx_da K (beam/generalized_alpha.hpp), step T / substeps
    DofMatrix D = ga_.dx_da() * K_;
    for (int j = 0; j < n; ++j) D(j, j) += ga_.da_da() * beam_.node_masses()(j);
    D(n - 1, n - 1) += ga_.dv_da() * cd_;
    // beam damping of the internal model (docs/model.md): implicit like the tip damper
    if (beam_.has_damping()) D += ga_.dv_da() * beam_.damping_matrix();
    lu_.compute(D);
    mu_xi_ = beam_.node_masses().cwiseProduct(beam_.op().xi);
    y_ = lu_.solve(mu_xi_);
    w_.setZero(n);
    v_.setZero(n);
    a_.setZero(n);
    r_.setZero(n);
    tmp_.setZero(n);
    ext_.setZero(n);
    thdd_ = 0;
    start_ = true;
    configured_ = true;
  }

  /// Set the estimate (e.g. the faulty initial profile). Accelerations restart at zero. RT-safe.
  template <typename V1, typename V2>
  void reset(const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    w_ = w;
    v_ = v;
    a_.setZero();
    thdd_ = 0;
    u_ob_ = 0;
    start_ = true;  // the first step computes consistent accelerations
  }

  /// Advance the estimate by one sample period T with the measurement taken at the start of the
  /// period and the inputs applied over it. RT-safe: noexcept, no allocation. A non-finite or
  /// out-of-range (settings().limits) measurement or a non-finite input is rejected (state
  /// unchanged); a non-finite result restores the state; an estimate beyond
  /// limits.estimate_max is reported as Diverged (the state is kept: the injection may still
  /// pull it back, and the controller holds its safe command meanwhile).
  ObserverStatus step(const Measurement& m, Scalar tau, Scalar F_b) noexcept {
    if (!configured_) return ObserverStatus::RejectedMeasurement;
    if (!std::isfinite(double(m.theta)) || !std::isfinite(double(m.theta_d)) || !std::isfinite(double(m.w_tip)) ||
        !std::isfinite(double(m.w_tip_d)) || !std::isfinite(double(tau)) || !std::isfinite(double(F_b)) ||
        (!s_.thdd_from_model && !std::isfinite(double(m.theta_dd))))
      return ObserverStatus::RejectedMeasurement;
    if (!measurement_in_range(m, s_.limits, beam_.model().length())) return ObserverStatus::RejectedMeasurement;
    for (int k = 0; k < s_.substeps; ++k)
      if (!substep(m, tau, F_b)) return ObserverStatus::Diverged;
    if (!estimate_in_range(w_, s_.limits, beam_.model().length())) return ObserverStatus::Diverged;
    return ObserverStatus::Ok;
  }

 private:
  // One generalised-alpha step of length T_ with the measurement and inputs held. On a
  // non-finite result the state is left as it was and false is returned.
  bool substep(const Measurement& m, Scalar tau, Scalar F_b) noexcept {
    using std::cos;
    using std::sin;
    const int n = beam_.dofs();
    const Model& md = beam_.model();
    const Scalar M = Scalar(md.tip_mass()), g = Scalar(md.gravity()), l = Scalar(md.length());
    const Scalar th = Scalar(m.theta), thd = Scalar(m.theta_d);
    const auto& mu = beam_.node_masses();
    if (s_.paper_injection && !std::isfinite(double(m.w3_tip))) return false;
    u_ob_ = injection(m);
    if (start_) {  // generalised-alpha needs the accelerations of the initial state
      ArmInputs<Scalar> u;
      u.tau = tau;
      u.F_b = F_b;
      u.d2 = -u_ob_;  // the injection acts as a tip force -M u_ob
      beam_.accelerations(th, thd, w_, v_, u, thdd_, a_);
      if (!s_.thdd_from_model) {  // same node forces, measured hub acceleration
        a_ += (thdd_ - Scalar(m.theta_dd)) * beam_.op().xi;
        thdd_ = Scalar(m.theta_dd);
      }
      if (!a_.allFinite()) return false;
      start_ = false;
    }
    // explicit forces f (node rows) and f0 (hub row (21)) at the start of the sample
    r_ = thd * thd * mu.cwiseProduct(w_);
    r_(n - 1) += F_b - M * g * cos(th) + M * Scalar(s_.kd) * Scalar(m.w_tip_d);
    if (s_.paper_injection)  // explicit part: u_ob without its kd term
      r_(n - 1) -= M * (u_ob_ + Scalar(s_.kd) * (Scalar(m.w_tip_d) - v_(n - 1)));
    else
      r_(n - 1) += M * Scalar(s_.kp) * Scalar(m.w_tip);
    Scalar mthth = Scalar(md.hub_inertia()) + mu_xi_.dot(beam_.op().xi) + mu.dot(w_.cwiseAbs2());
    Scalar f0 = tau + F_b * l - Scalar(2) * thd * mu.cwiseProduct(w_).dot(v_) -
                (Scalar(0.5) * Scalar(md.beam_mass()) + M) * g * l * cos(th) + M * g * w_(n - 1) * sin(th);
    if (beam_.has_extensions()) {  // internal-model extensions: gravity, stiffening explicit; damping implicit below
      Scalar eh = 0, dI = 0;
      beam_.extension_terms(th, thd, w_, v_, ext_, eh, dI, /*with_damping=*/false);
      r_ -= ext_;
      f0 -= eh;
      mthth += dI;
    }
    // generalised-alpha right-hand side: r = f - am M a_n - C v_pred - K w_pred
    r_ -= ga_.am * (mu.cwiseProduct(a_) + mu_xi_ * thdd_);
    ga_.displacement_predictor(w_, v_, a_, tmp_);  // w predictor
    r_.noalias() -= K_ * tmp_;
    Scalar v_tip_pred = 0;
    ga_.velocity_predictor(v_(n - 1), a_(n - 1), v_tip_pred);
    r_(n - 1) -= cd_ * v_tip_pred;
    if (beam_.has_damping()) {
      ga_.velocity_predictor(v_, a_, ext_);  // v predictor
      r_.noalias() -= beam_.damping_matrix() * ext_;
    }
    f0 -= ga_.am * (mthth * thdd_ + mu_xi_.dot(a_));
    // solve [(1-am) [mthth, mu_xi^T; mu_xi, .] + D] [thdd; a] = [f0; r] by the Schur complement
    tmp_ = lu_.solve(r_);
    Scalar thdd_new;
    if (s_.thdd_from_model) {
      const Scalar om = ga_.da_da();
      thdd_new = (f0 / om - mu_xi_.dot(tmp_)) / (mthth - om * mu_xi_.dot(y_));
    } else {
      thdd_new = Scalar(m.theta_dd);
    }
    tmp_ -= ga_.da_da() * thdd_new * y_;  // a_{n+1}
    // Newmark updates
    const bool ok = tmp_.allFinite() && std::isfinite(double(thdd_new));
    if (!ok) return false;
    ga_.update(w_, v_, a_, tmp_);
    a_ = tmp_;
    thdd_ = thdd_new;
    return true;
  }

  // Our reading of the paper's observer input (31)-(32), Section 5: p = 2.01 max(|thd|, 1),
  // delta = 1/2, c the midpoint p/2 of the roots of c^2 - p c + thd^2, alpha^2 = s2/s1 (the
  // weighting that cancels the measured shear cross terms of (32)), beta = alpha c. With the
  // damping sign of (28), u_ob cancels the measurable terms of (32) and adds kd damping:
  //   u_ob = -(1 - thd^2) z(l) - kd z_t(l) - delta alpha beta s1 z'''(l) z_t(l) / (z_t(l)^2 + eps^2)
  // The terms in z'''(0) and z'(l), which no sensor gives, are dropped (the paper bounds them by
  // xi_ob). RT-safe.
  Scalar paper_u_ob(const Measurement& m) const noexcept {
    using std::abs;
    using std::sqrt;
    const int n = beam_.dofs();
    const Model& md = beam_.model();
    const Scalar thd = Scalar(m.theta_d);
    const Scalar p = Scalar(2.01) * (abs(thd) > Scalar(1) ? abs(thd) : Scalar(1));
    const Scalar delta = Scalar(0.5);
    const Scalar c = p / Scalar(2);
    const Scalar s1 = Scalar(md.s1()), s2 = Scalar(md.s2());
    const Scalar alpha = sqrt(s2 / s1), beta = alpha * c;
    const Scalar z = Scalar(m.w_tip) - w_(n - 1), zt = Scalar(m.w_tip_d) - v_(n - 1);
    const Scalar z3 = Scalar(m.w3_tip) - beam_.op().tip_third_derivative(w_);
    const Scalar eps = Scalar(s_.epsilon);
    return -(Scalar(1) - thd * thd) * z - Scalar(s_.kd) * zt - delta * alpha * beta * s1 * z3 * zt / (zt * zt + eps * eps);
  }

 public:
  /// Continuous-time observer dynamics (for a later continuous closed-loop mode): the
  /// accelerations of the estimate for given measured theta, thd and applied inputs, with the
  /// injection u_ob from the measured tip. Same equations as the plant. RT-safe.
  template <typename V1, typename V2, typename V3>
  Scalar rhs(const Measurement& m, Scalar tau, Scalar F_b, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
             const Eigen::MatrixBase<V3>& vd_out) noexcept {
    const int n = beam_.dofs();
    ArmInputs<Scalar> u;
    u.tau = tau;
    u.F_b = F_b;
    u.d2 = -(Scalar(s_.kp) * (w(n - 1) - Scalar(m.w_tip)) + Scalar(s_.kd) * (v(n - 1) - Scalar(m.w_tip_d)));
    Scalar thdd = 0;
    beam_.accelerations(Scalar(m.theta), Scalar(m.theta_d), w, v, u, thdd, vd_out);
    return thdd;
  }

  /// The observer input u_ob that the next step applies for measurement m (an acceleration, as
  /// in (23)); what the controller's reduced model needs for the tip row h2 (74). RT-safe.
  Scalar injection(const Measurement& m) const noexcept {
    const int n = beam_.dofs();
    if (s_.paper_injection) return paper_u_ob(m);
    return Scalar(s_.kp) * (w_(n - 1) - Scalar(m.w_tip)) + Scalar(s_.kd) * (v_(n - 1) - Scalar(m.w_tip_d));
  }

  /// Analysis only, NOT real-time (allocates): the state the next step() starts from,
  /// x = [w_hat; v_hat; a; thdd] (3 N + 1 values; a, thdd the generalised-alpha accelerations),
  /// for the finite-difference linearisation of the real-time path (loop/linear_analysis.hpp,
  /// docs/lqg.md "Linearising the real-time path").
  Eigen::VectorXd linear_state() const {
    const int n = beam_.dofs();
    Eigen::VectorXd x(3 * n + 1);
    for (int j = 0; j < n; ++j) {
      x(j) = double(w_(j));
      x(n + j) = double(v_(j));
      x(2 * n + j) = double(a_(j));
    }
    x(3 * n) = double(thdd_);
    return x;
  }
  /// Sets the state of linear_state(); the next step() is a running step (no start-up solve of
  /// the accelerations). Analysis only, NOT real-time; throws std::invalid_argument on a wrong size.
  void set_linear_state(const Eigen::VectorXd& x) {
    const int n = beam_.dofs();
    if (x.size() != 3 * n + 1) throw std::invalid_argument("PdeObserver::set_linear_state: wrong size");
    for (int j = 0; j < n; ++j) {
      w_(j) = Scalar(x(j));
      v_(j) = Scalar(x(n + j));
      a_(j) = Scalar(x(2 * n + j));
    }
    thdd_ = Scalar(x(3 * n));
    start_ = false;
  }

  const DofVector& w_hat() const noexcept { return w_; }
  const DofVector& v_hat() const noexcept { return v_; }
  Scalar w_tip_hat() const noexcept { return w_(beam_.dofs() - 1); }
  Scalar w_tip_hat_d() const noexcept { return v_(beam_.dofs() - 1); }
  /// observer input u_ob of the last step (an acceleration, as in (23)) [m/s^2]
  Scalar u_ob() const noexcept { return u_ob_; }
  /// joint acceleration used in the last step (model or measured)
  Scalar theta_dd() const noexcept { return thdd_; }
  const Beam& beam() const noexcept { return beam_; }
  const ObserverSettings& settings() const noexcept { return s_; }

 private:
  Beam beam_;
  ObserverSettings s_;
  GeneralizedAlpha<Scalar> ga_;  ///< step T / substeps
  Scalar cd_{0};
  DofMatrix K_;
  Eigen::PartialPivLU<DofMatrix> lu_;
  DofVector mu_xi_, y_, w_, v_, a_, r_, tmp_, ext_;
  Scalar thdd_{0}, u_ob_{0};
  bool configured_ = false, start_ = true;
};

/// Error energy of the estimate (simulation only: needs the true state). With the PD
/// injection this is the observer's Lyapunov function:
///   V_ob = 1/2 rho A int z_t^2 + 1/2 M z_t(l)^2 + 1/2 EI int z''^2 + 1/2 M kp z(l)^2
/// and dV_ob/dt = thd^2 (rho A int z z_t + M z(l) z_t(l)) - M kd z_t(l)^2 (+ M d2 z_t(l)).
template <typename Scalar, int N, typename V1, typename V2, typename V3, typename V4>
Scalar observer_error_energy(const BeamDynamics<Scalar, N>& beam, double kp, const Eigen::MatrixBase<V1>& w,
                             const Eigen::MatrixBase<V2>& v, const Eigen::MatrixBase<V3>& w_hat,
                             const Eigen::MatrixBase<V4>& v_hat) {
  const int n = beam.dofs();
  const auto z = (w - w_hat).eval();
  const auto zt = (v - v_hat).eval();
  const Scalar M = Scalar(beam.model().tip_mass());
  return Scalar(0.5) * beam.node_masses().dot(zt.cwiseAbs2()) + Scalar(0.5) * Scalar(beam.model().EI()) * beam.op().bending_integral(z) +
         Scalar(0.5) * M * Scalar(kp) * z(n - 1) * z(n - 1);
}

/// L2 norm of a grid function with the model quadrature: sqrt(int f^2). RT-safe.
template <typename Scalar, int N, typename V>
Scalar l2_norm(const SpatialOperator<Scalar, N>& op, const Eigen::MatrixBase<V>& f) noexcept {
  using std::sqrt;
  return sqrt(op.mass_weights.dot(f.cwiseAbs2()));
}

}  // namespace flexarm
