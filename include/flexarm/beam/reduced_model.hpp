#pragma once
/// @file reduced_model.hpp
/// The reduced two-degree-of-freedom form (71)-(77) with the corrections of notes section 3:
///
///   M(q) [thdd; w_tt(l)] + h = B (u + d),   q = [theta, w(l)], u = [tau, F_b]
///   M = [[I_h + mu_N l^2 + sum mu w^2, mu_N l], [l, 1]],  B = [[1, l], [0, 1/mu_N]]
///   h1 = 2 thd sum mu w v + thd^2 sum_{j<N} mu_j xi_j w_j - EI (l w'''(l) + w''(0))
///        + (m/2 + M) g l cos(theta) - M g w(l) sin(theta)
///   h2 = -w(l) thd^2 + (M / mu_N) g cos(theta) - (EI / mu_N) w'''(l)
///
/// where sum mu w^2 = M w(l)^2 + rho A int w^2 and mu_N is the tip inertia (= M for the
/// Chebyshev operator, whose tip node carries no distributed mass; M + rho A h/2 for FD).
/// The paper's (74) drops rho A thd^2 int xi w and the elastic hub term -EI (l w'''(l) + w''(0))
/// and flips the sign of M g w(l) sin(theta); see docs/model-interpretation.md.
/// w'''(l) and l w'''(l) + w''(0) are the operator's consistent boundary values, so this form is
/// exactly the discrete plant's (tests/test_reduced_model.cpp, 1e-9). d = [d1, M d2].
///
/// Evaluated on any beam state (the plant's, or later the observer's estimate). RT-safe.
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

/// Evaluate the reduced form on a beam state. RT-safe.
template <typename Scalar, int N, typename V1, typename V2>
ReducedForm<Scalar> reduced_form(const BeamDynamics<Scalar, N>& beam, Scalar theta, Scalar thd,
                                 const Eigen::MatrixBase<V1>& w, const Eigen::MatrixBase<V2>& v) noexcept {
  using std::cos;
  using std::sin;
  const auto& op = beam.op();
  const auto& mu = beam.node_masses();
  const Model& md = beam.model();
  const int n = op.dofs();
  const Scalar l = Scalar(md.length()), EI = Scalar(md.EI()), M = Scalar(md.tip_mass()), g = Scalar(md.gravity());
  const Scalar muN = mu(n - 1);
  const Scalar sum_mu_w2 = mu.dot(w.cwiseAbs2());
  // sum_{j<N} mu_j xi_j w_j and the hub term l w'''(l) + w''(0) = sum_{j<N} xi_j (S w)_j
  Scalar sxw = 0, hub = 0;
  for (int j = 0; j < n - 1; ++j) {
    sxw += mu(j) * op.xi(j) * w(j);
    hub += op.xi(j) * op.stiffness.row(j).dot(w);
  }
  const Scalar w3 = op.tip_third_derivative(w);
  ReducedForm<Scalar> r;
  r.M << Scalar(md.hub_inertia()) + muN * l * l + sum_mu_w2, muN * l, l, Scalar(1);
  r.B << Scalar(1), l, Scalar(0), Scalar(1) / muN;
  r.h(0) = Scalar(2) * thd * mu.cwiseProduct(w).dot(v) + thd * thd * sxw - EI * hub +
           (Scalar(0.5) * Scalar(md.beam_mass()) + M) * g * l * cos(theta) - M * g * w(n - 1) * sin(theta);
  r.h(1) = -w(n - 1) * thd * thd + (M / muN) * g * cos(theta) - (EI / muN) * w3;
  return r;
}

}  // namespace flexarm
