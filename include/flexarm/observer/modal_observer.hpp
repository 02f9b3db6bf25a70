#pragma once
/// @file modal_observer.hpp
/// The reduced-order (modal) observer of Remark 7 as a fixed-rate, real-time block.
///
/// Remark 7 drops the distributed terms of the observer's Lyapunov function for real-time
/// use (V_ob = V_s + 1/2 z(l)^2 + 1/2 z_t(l)^2: only the tip error is guaranteed to converge) and
/// estimates the deflection along the link from modal analysis, w_hat(xi) = sum_i eta_i phi_i(xi).
/// Our reading (docs/observer-modal.md): the observer of pde_observer.hpp written in m modal
/// coordinates instead of N nodal values, i.e. a Galerkin projection of the SAME semi-discrete
/// beam equations (beam/beam_dynamics.hpp) onto the first m clamped mode shapes.
///
/// Mode shapes: the generalised eigenproblem of the plant's own discrete clamped operator,
///   EI S phi = omega^2 diag(mu) phi   (mu = node masses incl. the tip mass M),
/// solved as the standard problem (EI S)^{-1} diag(mu) phi = omega^{-2} phi (the low modes are
/// then the large eigenvalues, computed to full relative accuracy), in long double, real parts,
/// ascending omega, normalised to phi^T diag(mu) phi = 1 with phi(l) > 0. diag(mu) is the
/// discrete form of rho A int phi_i phi_j + M phi_i(l) phi_j(l) (Remark 9's orthogonality,
/// with the tip mass). S is not symmetric for Chebyshev collocation, so the shapes are
/// mass-orthogonal only up to the discretisation (measured in tests/test_modal_observer.cpp);
/// the projection therefore keeps the exact Galerkin matrices instead of assuming I and Omega^2:
///
///   Mm eta'' + b thdd + (Ke + M kp p p^T) eta + M kd p p^T eta'
///        = thd^2 Mm eta + p (F_b - M g cos(theta) + M (kp w(l) + kd w_t(l)))
///   (I_h + sum mu xi^2 + eta^T Mm eta) thdd + b^T eta'' = tau + F_b l - 2 thd eta^T Mm eta'
///        - (m/2 + M) g l cos(theta) + M g p^T eta sin(theta)          (hub row (21), optional)
///
/// with Phi = [phi_1..phi_m] (N x m), Mm = Phi^T diag(mu) Phi (~ I), Ke = EI Phi^T S Phi
/// (~ Omega^2), b = Phi^T (mu xi), p = Phi^T e_N (the modes' tip values), w_hat = Phi eta.
/// The tip injection is the PDE observer's u_ob = -kp z(l) - kd z_t(l), z = w - w_hat, both
/// terms implicit (observer.injection: pd only; the paper variant is rejected by configure()).
/// With m = N the basis is complete and the observer is the PDE observer in other coordinates.
///
/// Time stepping: exactly PdeObserver's generalised-alpha scheme (same rho_inf, the same
/// implicit/explicit split, the hub row through a Schur complement, or the measured thdd),
/// with an m x m matrix factorised once in configure().
///
/// Real time: the constructor (mode computation) and configure() allocate and may throw.
/// reset() and step() are noexcept and allocation-free once configured; for fixed N every
/// modal array has compile-time maximum size N, so configure() does not allocate either.
/// step() costs one m x m LU solve, two m x m products and the reconstruction Phi eta,
/// Phi eta' (2 N m): O(m^2 + N m) against the PDE observer's O(N^2).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>
#include "flexarm/beam/clamped_modes.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"
#include "flexarm/observer/pde_observer.hpp"

namespace flexarm {

template <typename Scalar = double, int N = Eigen::Dynamic>
class ModalObserver {
 public:
  using Beam = BeamDynamics<Scalar, N>;
  using Op = typename Beam::Op;
  using DofVector = typename Beam::DofVector;
  using DofMatrix = typename Beam::DofMatrix;
  /// modal vectors/matrices: run-time size m, compile-time maximum N (no heap for fixed N)
  using ModalVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, N, 1>;
  using ModalMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, N, N>;
  /// mode shapes at the unknown nodes, N x m
  using ShapeMatrix = Eigen::Matrix<Scalar, N, Eigen::Dynamic, Eigen::ColMajor, N, N>;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  /// Computes all N clamped modes of the operator. Allocates, O(N^3); may throw
  /// std::runtime_error when the clamped spectrum is not real and positive. Not RT.
  ModalObserver(const Model& model, const Op& op) : beam_(model, op) { compute_modes(); }

  /// The block-shape configure (docs/architecture.md): s.modes modes. Not RT, may throw.
  void configure(const ObserverSettings& s, Scalar T) { configure(s, s.modes, T); }

  /// Validate and prefactorise for `modes` modes and the sample period T. May throw
  /// std::invalid_argument naming the key. Not RT.
  void configure(const ObserverSettings& s, int modes, Scalar T) {
    const int n = beam_.dofs();
    validate_observer_settings(s, double(T));
    if (s.paper_injection)
      throw std::invalid_argument("observer.injection: the modal observer supports only pd (u_ob = -kp z(l) - kd z_t(l))");
    check_range(observer_modes_range(n), modes);
    s_ = s;
    m_ = modes;
    ga_.configure(Scalar(s.rho_inf), T / Scalar(s.substeps));
    const Model& md = beam_.model();
    const Scalar M = Scalar(md.tip_mass());
    const auto& mu = beam_.node_masses();
    Phi_ = Phi_all_.leftCols(m_);
    omega_ = omega_all_.head(m_);
    // exact Galerkin matrices (computed in long double from the Scalar shapes)
    {
      // (fixed maximum sizes: for fixed N not even configure() touches the heap)
      using LD = long double;
      using ShapeLD = Eigen::Matrix<LD, N, Eigen::Dynamic, Eigen::ColMajor, N, N>;
      using ModalLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, N, N>;
      const ShapeLD P = Phi_.template cast<LD>();
      ShapeLD KP(n, m_);
      KP.noalias() = beam_.op().stiffness.template cast<LD>() * P;
      ModalLD G(m_, m_);
      G.noalias() = P.transpose() * (mu.template cast<LD>().asDiagonal() * P);
      Mm_ = (LD(0.5) * (G + G.transpose())).template cast<Scalar>();
      G.noalias() = P.transpose() * KP;
      Ke_ = (LD(md.EI()) * G).template cast<Scalar>();
      b_ = (P.transpose() * mu.cwiseProduct(beam_.op().xi).template cast<LD>()).template cast<Scalar>();
    }
    p_ = Phi_.row(n - 1).transpose();
    K_ = Ke_ + M * Scalar(s.kp) * p_ * p_.transpose();
    cd_ = M * Scalar(s.kd);
    ModalMatrix D = ga_.dx_da() * K_ + ga_.da_da() * Mm_;  // beam/generalized_alpha.hpp
    D += ga_.dv_da() * cd_ * p_ * p_.transpose();
    lu_.compute(D);
    y_ = lu_.solve(b_);
    mllt_.compute(Mm_);
    ym_ = mllt_.solve(b_);
    sum_mu_xi2_ = mu.cwiseProduct(beam_.op().xi).dot(beam_.op().xi);
    eta_.setZero(m_);
    nu_.setZero(m_);
    al_.setZero(m_);
    r_.setZero(m_);
    tmp_.setZero(m_);
    q_.setZero(m_);
    w_.setZero(n);
    v_.setZero(n);
    thdd_ = 0;
    u_ob_ = 0;
    start_ = true;
    configured_ = true;
  }

  /// Set the estimate from nodal deflections and rates: the mass-weighted (Galerkin) projection
  /// eta = Mm^{-1} Phi^T diag(mu) w (exact when w lies in the span of the modes). Accelerations
  /// restart at zero. RT-safe; does nothing before configure().
  template <typename V1, typename V2>
  void reset(const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
    if (!configured_) return;
    const auto& mu = beam_.node_masses();
    w_ = mu.cwiseProduct(w);
    r_.noalias() = Phi_.transpose() * w_;
    eta_ = mllt_.solve(r_);
    w_ = mu.cwiseProduct(v);
    r_.noalias() = Phi_.transpose() * w_;
    nu_ = mllt_.solve(r_);
    al_.setZero();
    thdd_ = 0;
    u_ob_ = 0;
    start_ = true;  // the first step computes consistent accelerations
    reconstruct();
  }

  /// Advance the estimate by one sample period T with the measurement taken at the start of the
  /// period and the inputs applied over it. RT-safe: noexcept, no allocation. A non-finite
  /// measurement or input is rejected (state unchanged); a non-finite result leaves the state
  /// of the failed substep unchanged and returns Diverged.
  ObserverStatus step(const Measurement& m, Scalar tau, Scalar F_b) noexcept {
    if (!configured_) return ObserverStatus::RejectedMeasurement;
    if (!std::isfinite(double(m.theta)) || !std::isfinite(double(m.theta_d)) || !std::isfinite(double(m.w_tip)) ||
        !std::isfinite(double(m.w_tip_d)) || !std::isfinite(double(tau)) || !std::isfinite(double(F_b)) ||
        (!s_.thdd_from_model && !std::isfinite(double(m.theta_dd))))
      return ObserverStatus::RejectedMeasurement;
    ObserverStatus st = ObserverStatus::Ok;
    for (int k = 0; k < s_.substeps; ++k)
      if (!substep(m, tau, F_b)) {
        st = ObserverStatus::Diverged;
        break;
      }
    reconstruct();
    return st;
  }

  /// Analysis only, NOT real-time (allocates): the state the next step() starts from,
  /// x = [eta; eta'; eta''; thdd; u_ob] (3 m + 2 values: the modal coordinates, the
  /// generalised-alpha accelerations and the injection of the last step, which injection()
  /// hands to the controller), for the finite-difference linearisation of the real-time path
  /// (loop/linear_analysis.hpp, docs/lqg.md "Linearising the real-time path").
  Eigen::VectorXd linear_state() const {
    Eigen::VectorXd x(3 * m_ + 2);
    for (int j = 0; j < m_; ++j) {
      x(j) = double(eta_(j));
      x(m_ + j) = double(nu_(j));
      x(2 * m_ + j) = double(al_(j));
    }
    x(3 * m_) = double(thdd_);
    x(3 * m_ + 1) = double(u_ob_);
    return x;
  }
  /// Sets the state of linear_state() (and the reconstructed w_hat, v_hat); the next step() is a
  /// running step. Analysis only, NOT real-time; throws std::invalid_argument on a wrong size.
  void set_linear_state(const Eigen::VectorXd& x) {
    if (x.size() != 3 * m_ + 2) throw std::invalid_argument("ModalObserver::set_linear_state: wrong size");
    for (int j = 0; j < m_; ++j) {
      eta_(j) = Scalar(x(j));
      nu_(j) = Scalar(x(m_ + j));
      al_(j) = Scalar(x(2 * m_ + j));
    }
    thdd_ = Scalar(x(3 * m_));
    u_ob_ = Scalar(x(3 * m_ + 1));
    start_ = false;
    reconstruct();
  }

  /// reconstructed nodal deflection Phi eta and rate Phi eta' (updated by reset() and step())
  const DofVector& w_hat() const noexcept { return w_; }
  const DofVector& v_hat() const noexcept { return v_; }
  Scalar w_tip_hat() const noexcept { return p_.dot(eta_); }
  Scalar w_tip_hat_d() const noexcept { return p_.dot(nu_); }
  /// observer input u_ob of the last step (an acceleration, as in (23)) [m/s^2]
  Scalar u_ob() const noexcept { return u_ob_; }
  /// The injection a controller sees at this sample: the modal observer computes it inside
  /// step(), so this is the one of the last step (the measurement is not used). RT-safe.
  Scalar injection(const Measurement&) const noexcept { return u_ob_; }
  /// joint acceleration used in the last step (model or measured)
  Scalar theta_dd() const noexcept { return thdd_; }
  /// modal coordinates eta, eta'
  const ModalVector& eta() const noexcept { return eta_; }
  const ModalVector& eta_d() const noexcept { return nu_; }
  /// number of modes in use (0 before configure())
  int modes() const noexcept { return m_; }
  /// the m mode shapes in use (N x m) and their natural frequencies omega_i [rad/s]
  const ShapeMatrix& mode_shapes() const noexcept { return Phi_; }
  const ModalVector& omega() const noexcept { return omega_; }
  /// all N clamped modes of the operator (computed by the constructor)
  const DofMatrix& all_mode_shapes() const noexcept { return Phi_all_; }
  const DofVector& all_omega() const noexcept { return omega_all_; }
  /// max |Im lambda| / |lambda| over the N eigenvalues (0 for an exactly real spectrum)
  Scalar max_imag_ratio() const noexcept { return imag_ratio_; }
  /// Galerkin mass matrix Phi^T diag(mu) Phi of the modes in use (the identity up to the
  /// mass-orthogonality error of the discrete shapes)
  const ModalMatrix& modal_mass() const noexcept { return Mm_; }
  /// Galerkin elastic stiffness EI Phi^T S Phi of the modes in use (~ diag(omega^2))
  const ModalMatrix& modal_stiffness() const noexcept { return Ke_; }
  const Beam& beam() const noexcept { return beam_; }
  const ObserverSettings& settings() const noexcept { return s_; }

 private:
  void compute_modes() { clamped_modes(beam_, Phi_all_, omega_all_, imag_ratio_); }

  void reconstruct() noexcept {
    w_.noalias() = Phi_ * eta_;
    v_.noalias() = Phi_ * nu_;
  }

  // One generalised-alpha step of length T_ (PdeObserver::substep in modal coordinates).
  bool substep(const Measurement& m, Scalar tau, Scalar F_b) noexcept {
    using std::cos;
    using std::sin;
    const Model& md = beam_.model();
    const Scalar M = Scalar(md.tip_mass()), g = Scalar(md.gravity()), l = Scalar(md.length());
    const Scalar th = Scalar(m.theta), thd = Scalar(m.theta_d);
    const Scalar kp = Scalar(s_.kp), kd = Scalar(s_.kd);
    const Scalar om = ga_.da_da();
    const Scalar c = cos(th), s = sin(th);
    const Scalar w_tip = p_.dot(eta_), v_tip = p_.dot(nu_);
    u_ob_ = kp * (w_tip - Scalar(m.w_tip)) + kd * (v_tip - Scalar(m.w_tip_d));
    q_.noalias() = Mm_ * eta_;  // Phi^T diag(mu) w
    const Scalar mthth = Scalar(md.hub_inertia()) + sum_mu_xi2_ + q_.dot(eta_);
    // hub row (21) without the inertia terms: tau + F_b l - 2 thd sum mu w v - gravity
    Scalar f0 = tau + F_b * l - Scalar(2) * thd * q_.dot(nu_) - (Scalar(0.5) * Scalar(md.beam_mass()) + M) * g * l * c +
                M * g * w_tip * s;
    if (start_) {  // consistent accelerations of the continuous Galerkin system
      // Mm al + b thdd = thd^2 Mm eta - Ke eta + p (F_b - M g cos - M u_ob); hub: mthth thdd + b.al = f0
      r_ = thd * thd * q_;
      r_.noalias() -= Ke_ * eta_;
      r_ += (F_b - M * g * c - M * u_ob_) * p_;
      tmp_ = mllt_.solve(r_);
      const Scalar thdd0 = s_.thdd_from_model ? (f0 - b_.dot(tmp_)) / (mthth - b_.dot(ym_)) : Scalar(m.theta_dd);
      tmp_ -= thdd0 * ym_;
      if (!tmp_.allFinite() || !std::isfinite(double(thdd0))) return false;
      al_ = tmp_;
      thdd_ = thdd0;
      start_ = false;
    }
    // explicit forces projected: thd^2 Mm eta + p (F_b - M g cos + M (kp w(l) + kd w_t(l)))
    r_ = thd * thd * q_;
    r_ += (F_b - M * g * c + M * (kp * Scalar(m.w_tip) + kd * Scalar(m.w_tip_d))) * p_;
    // generalised-alpha right-hand side: r = f - am (Mm al + b thdd) - C nu_pred - K eta_pred
    q_.noalias() = Mm_ * al_;
    r_ -= ga_.am * (q_ + b_ * thdd_);
    ga_.displacement_predictor(eta_, nu_, al_, tmp_);  // predictor
    r_.noalias() -= K_ * tmp_;
    Scalar v_tip_pred = 0;
    ga_.velocity_predictor(v_tip, p_.dot(al_), v_tip_pred);
    r_ -= (cd_ * v_tip_pred) * p_;
    f0 -= ga_.am * (mthth * thdd_ + b_.dot(al_));
    // [(1-am) [mthth, b^T; b, Mm] + D] [thdd; al] = [f0; r] by the Schur complement
    tmp_ = lu_.solve(r_);
    const Scalar thdd_new = s_.thdd_from_model ? (f0 / om - b_.dot(tmp_)) / (mthth - om * b_.dot(y_)) : Scalar(m.theta_dd);
    tmp_ -= om * thdd_new * y_;  // al_{n+1}
    if (!tmp_.allFinite() || !std::isfinite(double(thdd_new))) return false;
    ga_.update(eta_, nu_, al_, tmp_);
    al_ = tmp_;
    thdd_ = thdd_new;
    return true;
  }

  Beam beam_;
  ObserverSettings s_;
  int m_ = 0;
  GeneralizedAlpha<Scalar> ga_;  ///< step T / substeps
  Scalar cd_{0}, sum_mu_xi2_{0}, imag_ratio_{0};
  DofMatrix Phi_all_;
  DofVector omega_all_;
  ShapeMatrix Phi_;
  ModalVector omega_;
  ModalMatrix Mm_, Ke_, K_;
  Eigen::PartialPivLU<ModalMatrix> lu_;
  Eigen::LLT<ModalMatrix> mllt_;
  ModalVector b_, p_, y_, ym_, eta_, nu_, al_, r_, tmp_, q_;
  DofVector w_, v_;
  Scalar thdd_{0}, u_ob_{0};
  bool configured_ = false, start_ = true;
};

}  // namespace flexarm
