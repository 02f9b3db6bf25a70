#pragma once
/// @file beam_dynamics.hpp
/// The semi-discrete beam equations (11)-(15), shared by the plant and the observer.
///
/// Unknowns: hub angle theta, nodal deflections w_1..w_N (w_N = w(l)), and their rates
/// thd, v_j = w_t(xi_j). With node masses mu_j = rho A q_j (+ M at the tip) the equations are
///
///   (I_h + sum mu (xi^2 + w^2)) thdd + sum mu xi vd + 2 thd sum mu w v
///        + (m/2 + M) g l cos(theta) - M g w_N sin(theta) = tau + F_b l + d1          (11)
///   mu_j (vd_j + xi_j thdd - thd^2 w_j) + EI (S w)_j
///        + [j = N] (M g cos(theta) - F_b - M d2) = 0                                 (12),(13)
///
/// i.e. (11) with the integrals as quadratures, (12) collocated at the interior nodes
/// (multiplied by rho A q_j) and (13) at the tip (multiplied by M). No modal truncation, no
/// small-angle or small-deflection simplification. Because the lower-right block of the mass
/// matrix is diagonal, the accelerations cost O(N) after the O(N^2) product S w.
///
/// Extensions (issue 9, docs/model.md), each switched by a Model flag and absent (the code paths
/// above, bit for bit) when off. With node forces e_j and a hub torque e_h on the left side:
///   distributed gravity  e_j += rho A q_j g cos(theta),  e_h -= g sin(theta) sum rho A q_j w_j
///   Kelvin-Voigt / air   e_j += c_kv EI (S v)_j + c_a q_j v_j        (Rayleigh dissipation)
///   geometric stiffening e_j += thd^2 (G w)_j,  G ~ -(p w')' with p(x) = rho A (l^2 - x^2)/2 + M l,
///                        tip row p(l) w'(l); hub: -2 Phi thdd - 2 thd dPhi/dt, Phi = 1/2 int p w'^2
///                        (the foreshortening term -thd^2 Phi of the kinetic energy).
///
/// Real-time safety: every member function taking a Workspace is noexcept and allocation-free
/// for fixed N and, for dynamic N, once the workspace was built by the constructor.
#include <cmath>
#include "flexarm/model/parameters.hpp"
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

/// Generalised inputs of the arm: hub torque, tip force, and the paper's disturbances
/// d1 (added to the hub equation) and d2 (an acceleration added to the tip equation (13)).
template <typename Scalar>
struct ArmInputs {
  Scalar tau{0}, F_b{0}, d1{0}, d2{0};
};

template <typename Scalar = double, int N = Eigen::Dynamic>
class BeamDynamics {
 public:
  using Op = SpatialOperator<Scalar, N>;
  using DofVector = typename Op::DofVector;
  using DofMatrix = typename Op::DofMatrix;
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW

  /// Allocates and precomputes; may throw (bad sizes). Not real-time. Defined below the class:
  /// BeamDynamics<double> is compiled once (extern template at the end of this file).
  BeamDynamics(const Model& model, const Op& op);

  const Model& model() const noexcept { return model_; }
  const Op& op() const noexcept { return op_; }
  int dofs() const noexcept { return op_.dofs(); }
  /// node masses mu_j (distributed mass of node j, plus M at the tip)
  const DofVector& node_masses() const noexcept { return mu_; }
  /// effective tip inertia mu_N = M + rho A q_N (= M for Chebyshev, M + rho A h/2 for FD)
  Scalar tip_inertia() const noexcept { return mu_(dofs() - 1); }
  /// any extension term on (docs/model.md)
  bool has_extensions() const noexcept { return dg_ || damped_ || gs_; }
  bool has_damping() const noexcept { return damped_; }
  /// damping matrix C of the node rows (c_kv EI S + c_a diag(q)); zero size when damping is off
  const DofMatrix& damping_matrix() const noexcept { return C_; }

  /// The extension terms at a state, left-side convention: node forces e (size N, written into
  /// e_out), hub torque e_h (without the inertia change) and the hub inertia change dI (= -2 Phi),
  /// so that the hub row reads (... + dI) thdd + ... + e_h and node j reads ... + e_j.
  /// with_damping = false leaves out the damping forces C v (the observer treats them implicitly).
  /// All zero when every switch is off. RT-safe (noexcept, preallocated workspace).
  template <typename V1, typename V2, typename V3>
  void extension_terms(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                       const Eigen::MatrixBase<V3>& e_out, Scalar& e_h, Scalar& dI, bool with_damping = true) const noexcept {
    auto& e = const_cast<Eigen::MatrixBase<V3>&>(e_out);
    using std::cos;
    using std::sin;
    e.setZero();
    e_h = 0;
    dI = 0;
    if (dg_) {
      e += (g_ * cos(theta)) * qrho_;
      e_h -= g_ * sin(theta) * qrho_.dot(w);
    }
    if (damped_ && with_damping) e.noalias() += C_ * v;
    if (gs_) {
      e.noalias() += (thd * thd) * (G_ * w);
      dw_.noalias() = Dphi_ * w;
      dv_.noalias() = Dphi_ * v;
      dI = -pw_.dot(dw_.cwiseAbs2());              // -2 Phi
      e_h -= Scalar(2) * thd * pw_.dot(dw_.cwiseProduct(dv_));  // -2 thd dPhi/dt
    }
  }

  /// Power dissipated by the damping forces, v . C v = c_kv EI v^T S v + c_a sum q v^2
  /// (the discrete c_kv EI int w_t''^2 + c_a int w_t^2). Zero when damping is off.
  template <typename V2>
  Scalar dissipation_power(const Eigen::MatrixBase<V2>& v) const noexcept {
    if (!damped_) return Scalar(0);
    return v.dot(C_ * v);
  }

  /// Foreshortening integral Phi = 1/2 int p(x) w'^2 dx (zero without geometric stiffening).
  template <typename V1>
  Scalar foreshortening(const Eigen::MatrixBase<V1>& w) const noexcept {
    if (!gs_) return Scalar(0);
    dw_.noalias() = Dphi_ * w;
    return Scalar(0.5) * pw_.dot(dw_.cwiseAbs2());
  }

  /// Node accelerations vd for a given (e.g. prescribed) hub acceleration thdd: the node rows
  /// (12)-(13) solved alone. RT-safe.
  template <typename V1, typename V2, typename V3>
  void node_accelerations(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                          const ArmInputs<Scalar>& u, Scalar thdd, const Eigen::MatrixBase<V3>& vd_out) noexcept {
    auto& vd = const_cast<Eigen::MatrixBase<V3>&>(vd_out);
    const int n = dofs();
    using std::cos;
    Sw_.noalias() = op_.stiffness * w;
    f_ = thd * thd * mu_.cwiseProduct(w) - EI_ * Sw_;
    f_(n - 1) += u.F_b + M_ * u.d2 - M_ * g_ * cos(theta);
    if (has_extensions()) {
      Scalar eh = 0, dI = 0;
      extension_terms(theta, thd, w, v, ext_, eh, dI);
      f_ -= ext_;
    }
    vd = f_.cwiseQuotient(mu_) - op_.xi * thdd;
  }

  /// Accelerations (thdd, vd) of the arm. RT-safe (noexcept, no allocation).
  template <typename V1, typename V2, typename V3>
  void accelerations(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                     const ArmInputs<Scalar>& u, Scalar& thdd, const Eigen::MatrixBase<V3>& vd_out) noexcept {
    auto& vd = const_cast<Eigen::MatrixBase<V3>&>(vd_out);
    const int n = dofs();
    using std::cos;
    using std::sin;
    const Scalar c = cos(theta), s = sin(theta);
    Sw_.noalias() = op_.stiffness * w;
    // node force f_j = mu_j thd^2 w_j - EI (S w)_j (+ tip loads); mu_j (vd_j + xi_j thdd) = f_j
    f_ = thd * thd * mu_.cwiseProduct(w) - EI_ * Sw_;
    f_(n - 1) += u.F_b + M_ * u.d2 - M_ * g_ * c;
    const Scalar Rth = u.tau + u.F_b * l_ + u.d1 - Scalar(2) * thd * mu_.cwiseProduct(w).dot(v) -
                       (Scalar(0.5) * m_ + M_) * g_ * l_ * c + M_ * g_ * w(n - 1) * s;
    Scalar det = Ih_ + mu_.dot(w.cwiseAbs2());  // = det of the reduced mass matrix
    if (has_extensions()) {
      Scalar eh = 0, dI = 0;
      extension_terms(theta, thd, w, v, ext_, eh, dI);
      f_ -= ext_;
      det += dI;
      thdd = (Rth - eh - op_.xi.dot(f_)) / det;
    } else {
      thdd = (Rth - op_.xi.dot(f_)) / det;
    }
    vd = f_.cwiseQuotient(mu_) - op_.xi * thdd;
  }

  /// Residual of the implicit form M(q) q'' + ... = 0: r_th for (11), r_w (size N) for (12)-(13),
  /// given accelerations thdd, vd. RT-safe.
  template <typename V1, typename V2, typename V3, typename V4>
  void residual(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                Scalar thdd, const Eigen::MatrixBase<V3>& vd, const ArmInputs<Scalar>& u, Scalar& r_th,
                const Eigen::MatrixBase<V4>& r_w_out) noexcept {
    auto& r_w = const_cast<Eigen::MatrixBase<V4>&>(r_w_out);
    const int n = dofs();
    using std::cos;
    using std::sin;
    const Scalar c = cos(theta), s = sin(theta);
    r_th = (Ih_ + sum_mu_xi2_ + mu_.dot(w.cwiseAbs2())) * thdd + mu_xi_.dot(vd) +
           Scalar(2) * thd * mu_.cwiseProduct(w).dot(v) + (Scalar(0.5) * m_ + M_) * g_ * l_ * c -
           M_ * g_ * w(n - 1) * s - u.tau - u.F_b * l_ - u.d1;
    Sw_.noalias() = op_.stiffness * w;
    r_w = mu_.cwiseProduct(vd + op_.xi * thdd - thd * thd * w) + EI_ * Sw_;
    r_w(n - 1) += M_ * g_ * c - u.F_b - M_ * u.d2;
    if (has_extensions()) {
      Scalar eh = 0, dI = 0;
      extension_terms(theta, thd, w, v, ext_, eh, dI);
      r_w += ext_;
      r_th += dI * thdd + eh;
    }
  }

  /// Partial derivatives of (r_th, r_w) with respect to the state and accelerations, written
  /// into a dense block of size (N+1) x (2N+2) ordered [theta, w, thd, v] plus cj times the
  /// derivative with respect to [thdd, vd] added to the [thd, v] columns (IDA's J = dF/dy + cj dF/dy').
  /// Inputs are held fixed (their own derivatives are added by the caller). RT-safe.
  template <typename V1, typename V2, typename V3, typename Mat>
  void residual_jacobian(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                         Scalar thdd, const Eigen::MatrixBase<V3>& vd, Scalar cj, Mat& J) const noexcept {
    const int n = dofs();
    using std::cos;
    using std::sin;
    const Scalar c = cos(theta), s = sin(theta);
    // columns: 0 theta, 1..n w, n+1 thd, n+2..2n+1 v
    // row 0: r_th
    J(0, 0) = -(Scalar(0.5) * m_ + M_) * g_ * l_ * s - M_ * g_ * w(n - 1) * c;
    for (int j = 0; j < n; ++j) {
      J(0, 1 + j) = Scalar(2) * mu_(j) * w(j) * thdd + Scalar(2) * thd * mu_(j) * v(j);
      J(0, n + 2 + j) = Scalar(2) * thd * mu_(j) * w(j) + cj * mu_xi_(j);
    }
    J(0, n) -= M_ * g_ * s;
    J(0, n + 1) = Scalar(2) * mu_.cwiseProduct(w).dot(v) + cj * (Ih_ + sum_mu_xi2_ + mu_.dot(w.cwiseAbs2()));
    // rows 1..n: r_w
    for (int j = 0; j < n; ++j) {
      J(1 + j, 0) = 0;
      for (int k = 0; k < n; ++k) {
        J(1 + j, 1 + k) = EI_ * op_.stiffness(j, k);
        J(1 + j, n + 2 + k) = 0;
      }
      J(1 + j, 1 + j) -= mu_(j) * thd * thd;
      J(1 + j, n + 1) = -Scalar(2) * mu_(j) * thd * w(j) + cj * mu_xi_(j);
      J(1 + j, n + 2 + j) = cj * mu_(j);
    }
    J(n, 0) = -M_ * g_ * s;
    (void)vd;
    if (has_extensions()) extension_jacobian(theta, thd, w, v, thdd, cj, J);
  }

  /// Kinetic energy T of eq. (5) with the model quadrature. RT-safe.
  template <typename V1, typename V2>
  Scalar kinetic_energy(Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) const noexcept {
    // T = 1/2 I_h thd^2 + 1/2 sum mu [(v + xi thd)^2 + w^2 thd^2]
    const Scalar t_rigid = Scalar(0.5) * Ih_ * thd * thd;
    Scalar t = 0;
    for (int j = 0; j < dofs(); ++j) {
      const Scalar a = v(j) + op_.xi(j) * thd;
      t += mu_(j) * (a * a + w(j) * w(j) * thd * thd);
    }
    if (gs_) return t_rigid + Scalar(0.5) * t - thd * thd * foreshortening(w);  // foreshortening: -thd^2 Phi
    return t_rigid + Scalar(0.5) * t;
  }

  /// Potential energy V of eq. (6). Not RT-critical (uses a temporary for w'').
  template <typename V1>
  Scalar potential_energy(Scalar theta, const Eigen::MatrixBase<V1>& w) const {
    using std::cos;
    using std::sin;
    const int n = dofs();
    const Scalar V = (Scalar(0.5) * m_ + M_) * g_ * l_ * sin(theta) + M_ * g_ * w(n - 1) * cos(theta) +
                     Scalar(0.5) * EI_ * op_.bending_integral(w);
    if (dg_) return V + g_ * cos(theta) * qrho_.dot(w);  // distributed gravity: g cos(theta) int rho A w
    return V;
  }

  /// Power of the inputs: tau thd + F_b (l thd + w_t(l)) + d1 thd + M d2 (l thd + w_t(l)). RT-safe.
  template <typename V2>
  Scalar input_power(Scalar thd, const Eigen::MatrixBase<V2>& v, const ArmInputs<Scalar>& u) const noexcept {
    const Scalar tip_vel = l_ * thd + v(dofs() - 1);
    return (u.tau + u.d1) * thd + (u.F_b + M_ * u.d2) * tip_vel;
  }

 private:
  using DynMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using DynVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  // Precomputes the extension operators (not RT; allocates).
  void build_extensions(const Model& model, const Op& op);

  // Adds the extension terms' partial derivatives to the residual Jacobian block (see residual_jacobian).
  template <typename V1, typename V2, typename Mat>
  void extension_jacobian(Scalar theta, Scalar thd, const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                          Scalar thdd, Scalar cj, Mat& J) const noexcept {
    const int n = dofs();
    using std::cos;
    using std::sin;
    if (dg_) {
      const Scalar c = cos(theta), s = sin(theta);
      J(0, 0) -= g_ * c * qrho_.dot(w);
      for (int j = 0; j < n; ++j) {
        J(0, 1 + j) -= g_ * s * qrho_(j);
        J(1 + j, 0) -= g_ * s * qrho_(j);
      }
    }
    if (damped_)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) J(1 + j, n + 2 + k) += C_(j, k);
    if (gs_) {
      // node rows: thd^2 G w
      gw_.noalias() = G_ * w;
      for (int j = 0; j < n; ++j) {
        for (int k = 0; k < n; ++k) J(1 + j, 1 + k) += thd * thd * G_(j, k);
        J(1 + j, n + 1) += Scalar(2) * thd * gw_(j);
      }
      // hub row: -2 Phi thdd - 2 thd dPhi/dt, dPhi/dt = w^T Gs v
      gw_.noalias() = Gs_ * w;
      gv_.noalias() = Gs_ * v;
      const Scalar phi = Scalar(0.5) * w.dot(gw_), phid = v.dot(gw_);
      for (int k = 0; k < n; ++k) {
        J(0, 1 + k) -= Scalar(2) * thdd * gw_(k) + Scalar(2) * thd * gv_(k);
        J(0, n + 2 + k) -= Scalar(2) * thd * gw_(k);
      }
      J(0, n + 1) -= Scalar(2) * phid + cj * Scalar(2) * phi;
    }
  }

  Model model_;
  Op op_;
  Scalar EI_, M_, Ih_, g_, l_, m_;
  DofVector mu_, mu_xi_;
  Scalar sum_mu_xi2_{0};
  DofVector f_, Sw_;  // workspace
  // extensions (sizes zero when off)
  bool dg_ = false, damped_ = false, gs_ = false;
  DofVector qrho_;         ///< rho A q_j (distributed node masses, no tip mass)
  DofMatrix C_;            ///< damping matrix
  DofMatrix G_, Gs_;       ///< stiffening operator (node forces per thd^2) and the gradient matrix of Phi
  DynMatrix Dphi_;         ///< w' rows used for Phi
  DynVector pw_;           ///< quadrature weights times p at the Dphi rows
  mutable DofVector ext_, gw_, gv_;  // workspace
  mutable DynVector dw_, dv_;
};

template <typename Scalar, int N>
BeamDynamics<Scalar, N>::BeamDynamics(const Model& model, const Op& op)
    : model_(model), op_(op), EI_(model.EI()), M_(model.tip_mass()), Ih_(model.hub_inertia()),
      g_(model.gravity()), l_(model.length()), m_(model.beam_mass()) {
  const int n = op.dofs();
  mu_ = op.mass_weights * Scalar(model.rho_A());
  mu_(n - 1) += M_;
  mu_xi_ = mu_.cwiseProduct(op.xi);
  sum_mu_xi2_ = mu_xi_.dot(op.xi);
  f_.resize(n);
  Sw_.resize(n);
  build_extensions(model, op);
}

template <typename Scalar, int N>
void BeamDynamics<Scalar, N>::build_extensions(const Model& model, const Op& op) {
  const int n = op.dofs();
  const Scalar rhoA = Scalar(model.rho_A());
  dg_ = model.distributed_gravity();
  damped_ = model.kelvin_voigt() != 0.0 || model.air_damping() != 0.0;
  gs_ = model.geometric_stiffening();
  ext_.setZero(n);
  if (dg_) qrho_ = op.mass_weights * rhoA;
  if (damped_) {
    C_ = (Scalar(model.kelvin_voigt()) * EI_) * op.stiffness;
    C_.diagonal() += Scalar(model.air_damping()) * op.mass_weights;
  }
  if (gs_) {
    // p(x) = rho A (l^2 - x^2) / 2 + M l: the centrifugal tension per thd^2
    auto p = [&](Scalar x) { return rhoA * (l_ * l_ - x * x) / Scalar(2) + M_ * l_; };
    const int nn = op.nodes();
    if (op.method == SpatialMethod::FiniteDifference) {
      // energy form: Phi = 1/2 sum_cells h p(x_{i+1/2}) ((w_{i+1} - w_i) / h)^2, G = C^T diag(h p) C
      const Scalar h = l_ / Scalar(n);
      Dphi_.setZero(n, n);
      pw_.resize(n);
      for (int i = 0; i < n; ++i) {  // cell i between nodes i and i+1 (node 0 = root, w = 0)
        Dphi_(i, i) = Scalar(1) / h;
        if (i > 0) Dphi_(i, i - 1) = -Scalar(1) / h;
        pw_(i) = h * p((Scalar(i) + Scalar(0.5)) * h);
      }
      G_ = Dphi_.transpose() * pw_.asDiagonal() * Dphi_;
    } else {
      // collocation, as for S: interior rows q_j (-(p w')')(xi_j), tip row p(l) w'(l);
      // Phi with the model quadrature on all nodes
      Dphi_ = op.D[1];
      pw_.resize(nn);
      for (int k = 0; k < nn; ++k) pw_(k) = op.weights(k) * p(op.xi_all(k));
      G_.setZero(n, n);
      for (int j = 0; j < n - 1; ++j) {
        const Scalar x = op.xi(j);
        G_.row(j) = op.mass_weights(j) * (rhoA * x * op.D[1].row(j + 1) - p(x) * op.D[2].row(j + 1));
      }
      G_.row(n - 1) = p(l_) * op.D[1].row(nn - 1);
    }
    Gs_ = Dphi_.transpose() * pw_.asDiagonal() * Dphi_;  // gradient of Phi
    dw_.setZero(Dphi_.rows());
    dv_.setZero(Dphi_.rows());
    gw_.setZero(n);
    gv_.setZero(n);
  }
}

// The run-time-size beam of the simulation and the observers, compiled once in flexarm_rt_core
// (src/beam/beam_dynamics.cpp): the constructor and build_extensions above are not compiled again
// in the plant's and the closed loop's units (docs/architecture.md, "Build cost").
extern template class BeamDynamics<double, Eigen::Dynamic>;

}  // namespace flexarm
