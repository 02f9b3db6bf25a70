#pragma once
/// @file reduced_model.hpp
/// The reduced two-degree-of-freedom form (71)-(77) with the corrections of docs/model-interpretation.md R3:
///
///   M(q) [thdd; w_tt(l)] + h = B (u + d),   q = [theta, w(l)], u = [tau, F_b]
///   M = [[I_h + mu_N l^2 + sum mu w^2, mu_N l], [l, 1]],  B = [[1, l], [0, 1/mu_N]]
///   h1 = 2 thd sum mu w v + thd^2 sum_{j<N} mu_j xi_j w_j - EI (l w'''(l) + w''(0))
///        + (m/2 + M) g l cos(theta) - M g w(l) sin(theta)
///   h2 = -w(l) thd^2 + (M / mu_N) g cos(theta) - (EI / mu_N) w'''(l) + u_ob
///
/// where sum mu w^2 = M w(l)^2 + rho A int w^2 and mu_N is the tip inertia (= M for the
/// Chebyshev operator, whose tip node carries no distributed mass; M + rho A h/2 for FD).
/// The paper's (74) drops rho A thd^2 int xi w and the elastic hub term -EI (l w'''(l) + w''(0))
/// and flips the sign of M g w(l) sin(theta); see docs/model-interpretation.md.
/// w'''(l) and l w'''(l) + w''(0) are the operator's consistent boundary values, so this form is
/// exactly the discrete plant's (tests/test_reduced_model.cpp, 1e-9). d = [d1, M d2].
/// u_ob is the observer input of (23) (zero for the plant itself).
///
/// Two stages, so that a controller can re-evaluate the form for other parameter values
/// (adaptation, eqs. 16-20) at O(1) cost:
///  - BeamKinematics: the parameter-free sums of the beam state (O(N^2), one S w product);
///  - ReducedParameters: s = [M, s1, s2, m] (16) plus I_h, g, l; assembling the form is O(1).
/// Everything here is RT-safe (noexcept, no allocation).
#include "flexarm/beam/beam_dynamics.hpp"

namespace flexarm {

template <typename Scalar>
struct ReducedForm {
  Eigen::Matrix<Scalar, 2, 2> M;  ///< mass matrix M(q)
  Eigen::Matrix<Scalar, 2, 1> h;  ///< bias h
  Eigen::Matrix<Scalar, 2, 2> B;  ///< input matrix
  /// accelerations [thdd, w_tt(l)] = M^-1 (B u - h) for u = [tau, F_b]
  Eigen::Matrix<Scalar, 2, 1> accelerations(Scalar tau, Scalar F_b) const noexcept {
    const Eigen::Matrix<Scalar, 2, 1> u(tau, F_b);
    return M.inverse() * (B * u - h);  // 2x2 closed-form inverse, no allocation
  }
};

/// The model parameters the reduced form depends on: the paper's s = [M, s1, s2, m] (16),
/// s1 = EI / (rho A), s2 = EI / M, m = rho A l, and the known I_h, g, l.
template <typename Scalar>
struct ReducedParameters {
  Scalar M{0}, s1{0}, s2{0}, m{0};
  Scalar I_h{0}, g{0}, l{1};
  static ReducedParameters from_model(const Model& md) noexcept {
    ReducedParameters p;
    p.M = Scalar(md.tip_mass());
    p.s1 = Scalar(md.s1());
    p.s2 = Scalar(md.s2());
    p.m = Scalar(md.beam_mass());
    p.I_h = Scalar(md.hub_inertia());
    p.g = Scalar(md.gravity());
    p.l = Scalar(md.length());
    return p;
  }
  Scalar get(int i) const noexcept { return i == 0 ? M : i == 1 ? s1 : i == 2 ? s2 : m; }
  void set(int i, Scalar v) noexcept { (i == 0 ? M : i == 1 ? s1 : i == 2 ? s2 : m) = v; }
};

/// Parameter-free sums of a beam state (theta, thd measured; w, v nodal) with the operator's
/// quadrature weights q (mass_weights): everything the reduced form and the controller need.
template <typename Scalar>
struct BeamKinematics {
  Scalar theta{0}, thd{0};
  Scalar w_tip{0}, v_tip{0};  ///< w(l), w_t(l)
  Scalar qw2{0};      ///< sum_j q_j w_j^2                (int w^2)
  Scalar qwv{0};      ///< sum_j q_j w_j v_j              (int w w_t)
  Scalar qxw{0};      ///< sum_{j<N} q_j xi_j w_j         (int xi w, no tip node)
  Scalar q_tip{0};    ///< q_N (0 for Chebyshev, h/2 for FD)
  Scalar hub{0};      ///< l w'''(l) + w''(0) = sum_{j<N} xi_j (S w)_j
  Scalar w3{0};       ///< w'''(l) = -(S w)_N
  Scalar u_ob{0};     ///< observer input (23) acting on the tip row [m/s^2]
  // for the controller's distributed Lyapunov term (V_f of (87)); interior nodes j < N
  Scalar qv2{0};      ///< sum_{j<N} q_j v_j^2            (int w_t^2)
  Scalar qwv_in{0};   ///< sum_{j<N} q_j w_j v_j          (int w w_t)
  Scalar qxv_in{0};   ///< sum_{j<N} q_j xi_j v_j         (I_xi = int xi w_t)
  // model extensions (docs/model.md; add_extension_terms), evaluated with the beam's own parameters
  bool has_ext{false};
  Scalar ext_m11{0};  ///< change of M(0,0): -2 Phi (geometric stiffening)
  Scalar ext_h1{0};   ///< e_h - sum_{j<N} xi_j e_j
  Scalar ext_h2{0};   ///< e_N / mu_N
};

/// Sums of a beam state. Sw is a caller-owned workspace of size N (RT: no allocation).
template <typename Scalar, int N, typename V1, typename V2, typename V3>
BeamKinematics<Scalar> beam_kinematics(const SpatialOperator<Scalar, N>& op, Scalar theta, Scalar thd,
                                       const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v,
                                       const Eigen::MatrixBase<V3>& Sw_out, Scalar u_ob = Scalar(0)) noexcept {
  auto& Sw = const_cast<Eigen::MatrixBase<V3>&>(Sw_out);
  const int n = op.dofs();
  Sw.noalias() = op.stiffness * w;
  BeamKinematics<Scalar> k;
  k.theta = theta;
  k.thd = thd;
  k.w_tip = w(n - 1);
  k.v_tip = v(n - 1);
  k.q_tip = op.mass_weights(n - 1);
  k.u_ob = u_ob;
  for (int j = 0; j < n - 1; ++j) {
    const Scalar q = op.mass_weights(j), x = op.xi(j);
    k.qxw += q * x * w(j);
    k.hub += x * Sw(j);
    k.qv2 += q * v(j) * v(j);
    k.qwv_in += q * w(j) * v(j);
    k.qxv_in += q * x * v(j);
    k.qw2 += q * w(j) * w(j);
  }
  k.qwv = k.qwv_in + k.q_tip * k.w_tip * k.v_tip;
  k.qw2 += k.q_tip * k.w_tip * k.w_tip;
  k.w3 = -Sw(n - 1);
  return k;
}

/// Adds the beam's extension terms (distributed gravity, damping, geometric stiffening) to the
/// sums: with node forces e_j and hub torque e_h on the left side (BeamDynamics::extension_terms),
/// eliminating the interior node accelerations as for the paper's terms gives
/// h1 += e_h - sum_{j<N} xi_j e_j, M(0,0) += -2 Phi, h2 += e_N / mu_N. e is a workspace of size N.
/// Nothing changes when the beam has no extension. RT-safe.
template <typename Scalar, int N, typename V1, typename V2, typename V3>
void add_extension_terms(const BeamDynamics<Scalar, N>& beam, BeamKinematics<Scalar>& k, const Eigen::MatrixBase<V1>& w,
                         const Eigen::MatrixBase<V2>& v, const Eigen::MatrixBase<V3>& e_ws) noexcept {
  if (!beam.has_extensions()) return;
  auto& e = const_cast<Eigen::MatrixBase<V3>&>(e_ws);
  Scalar eh = 0, dI = 0;
  beam.extension_terms(k.theta, k.thd, w, v, e, eh, dI);
  const int n = beam.dofs();
  Scalar sx = 0;
  for (int j = 0; j < n - 1; ++j) sx += beam.op().xi(j) * e(j);
  k.has_ext = true;
  k.ext_m11 = dI;
  k.ext_h1 = eh - sx;
  k.ext_h2 = e(n - 1) / beam.tip_inertia();
}

/// Assemble the reduced form from the sums and parameters. O(1), RT-safe.
template <typename Scalar>
ReducedForm<Scalar> reduced_form(const BeamKinematics<Scalar>& k, const ReducedParameters<Scalar>& p) noexcept {
  using std::cos;
  using std::sin;
  const Scalar rhoA = p.m / p.l, EI = p.s1 * rhoA;
  const Scalar muN = p.M + rhoA * k.q_tip;
  const Scalar sum_mu_w2 = rhoA * k.qw2 + p.M * k.w_tip * k.w_tip;
  const Scalar sum_mu_wv = rhoA * k.qwv + p.M * k.w_tip * k.v_tip;
  ReducedForm<Scalar> r;
  r.M << p.I_h + muN * p.l * p.l + sum_mu_w2, muN * p.l, p.l, Scalar(1);
  r.B << Scalar(1), p.l, Scalar(0), Scalar(1) / muN;
  r.h(0) = Scalar(2) * k.thd * sum_mu_wv + k.thd * k.thd * rhoA * k.qxw - EI * k.hub +
           (Scalar(0.5) * p.m + p.M) * p.g * p.l * cos(k.theta) - p.M * p.g * k.w_tip * sin(k.theta);
  // tip row (13) divided by mu_N: the shear coefficient EI / mu_N = s2 M / mu_N
  r.h(1) = -k.w_tip * k.thd * k.thd + (p.M / muN) * p.g * cos(k.theta) - (p.s2 * p.M / muN) * k.w3 + k.u_ob;
  if (k.has_ext) {
    r.M(0, 0) += k.ext_m11;
    r.h(0) += k.ext_h1;
    r.h(1) += k.ext_h2;
  }
  return r;
}

/// Evaluate the reduced form on a beam state with the beam's own parameters. RT-safe for fixed
/// N; for dynamic N the S w workspace is a temporary (tests, simulation side).
template <typename Scalar, int N, typename V1, typename V2>
ReducedForm<Scalar> reduced_form(const BeamDynamics<Scalar, N>& beam, Scalar theta, Scalar thd,
                                 const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) {
  typename BeamDynamics<Scalar, N>::DofVector Sw(beam.dofs());
  BeamKinematics<Scalar> k = beam_kinematics(beam.op(), theta, thd, w, v, Sw);
  add_extension_terms(beam, k, w, v, Sw);  // Sw reused as the workspace
  return reduced_form(k, ReducedParameters<Scalar>::from_model(beam.model()));
}

}  // namespace flexarm
