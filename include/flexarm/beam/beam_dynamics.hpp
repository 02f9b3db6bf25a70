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

  /// Allocates and precomputes; may throw (bad sizes). Not real-time.
  BeamDynamics(const Model& model, const Op& op)
      : model_(model), op_(op), EI_(model.EI()), M_(model.tip_mass()), Ih_(model.hub_inertia()),
        g_(model.gravity()), l_(model.length()), m_(model.beam_mass()) {
    const int n = op.dofs();
    mu_ = op.mass_weights * Scalar(model.rho_A());
    mu_(n - 1) += M_;
    mu_xi_ = mu_.cwiseProduct(op.xi);
    sum_mu_xi2_ = mu_xi_.dot(op.xi);
    f_.resize(n);
    Sw_.resize(n);
  }

  const Model& model() const noexcept { return model_; }
  const Op& op() const noexcept { return op_; }
  int dofs() const noexcept { return op_.dofs(); }
  /// node masses mu_j (distributed mass of node j, plus M at the tip)
  const DofVector& node_masses() const noexcept { return mu_; }
  /// effective tip inertia mu_N = M + rho A q_N (= M for Chebyshev, M + rho A h/2 for FD)
  Scalar tip_inertia() const noexcept { return mu_(dofs() - 1); }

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
    const Scalar det = Ih_ + mu_.dot(w.cwiseAbs2());  // = det of the reduced mass matrix
    thdd = (Rth - op_.xi.dot(f_)) / det;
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
    return t_rigid + Scalar(0.5) * t;
  }

  /// Potential energy V of eq. (6). Not RT-critical (uses a temporary for w'').
  template <typename V1>
  Scalar potential_energy(Scalar theta, const Eigen::MatrixBase<V1>& w) const {
    using std::cos;
    using std::sin;
    const int n = dofs();
    return (Scalar(0.5) * m_ + M_) * g_ * l_ * sin(theta) + M_ * g_ * w(n - 1) * cos(theta) +
           Scalar(0.5) * EI_ * op_.bending_integral(w);
  }

  /// Power of the inputs: tau thd + F_b (l thd + w_t(l)) + d1 thd + M d2 (l thd + w_t(l)). RT-safe.
  template <typename V2>
  Scalar input_power(Scalar thd, const Eigen::MatrixBase<V2>& v, const ArmInputs<Scalar>& u) const noexcept {
    const Scalar tip_vel = l_ * thd + v(dofs() - 1);
    return (u.tau + u.d1) * thd + (u.F_b + M_ * u.d2) * tip_vel;
  }

 private:
  Model model_;
  Op op_;
  Scalar EI_, M_, Ih_, g_, l_, m_;
  DofVector mu_, mu_xi_;
  Scalar sum_mu_xi2_{0};
  DofVector f_, Sw_;  // workspace
};

}  // namespace flexarm
