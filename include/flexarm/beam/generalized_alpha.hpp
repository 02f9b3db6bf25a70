#pragma once
/// @file generalized_alpha.hpp
/// The generalised-alpha method of Chung and Hulbert (1993) for second-order systems
/// M(x) x'' + f(x, x', t) = 0, the one piece shared by the PDE observer, the modal observer
/// (both linearly implicit: stiff linear part implicit, the rest explicit) and the plant's
/// structural integrator (plant/plant.hpp, integrator.type: generalized_alpha: fully implicit,
/// Newton on the nonlinear beam equations with the analytic Jacobian).
///
/// One step of length h from (x_n, v_n, a_n) to (x_{n+1}, v_{n+1}, a_{n+1}): the equation of
/// motion holds at the intermediate levels
///   M a_{n+1-am} + f(x_{n+1-af}, v_{n+1-af}, t_{n+1-af}) = 0,
///   a_{n+1-am} = (1 - am) a_{n+1} + am a_n,  x_{n+1-af} = (1 - af) x_{n+1} + af x_n (same for v),
/// with the Newmark relations
///   x_{n+1} = x_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1}),
///   v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1}).
/// So the alpha-level state is affine in the new acceleration a_{n+1}:
///   x_{n+1-af} = x_pred + dx_da() a_{n+1},  v_{n+1-af} = v_pred + dv_da() a_{n+1},
///   a_{n+1-am} = am a_n + da_da() a_{n+1},
/// with the predictors (a_{n+1} = 0) below, and the Newton/linear system for a_{n+1} has the
/// matrix da_da() M + dv_da() C + dx_da() K (C, K: the tangent damping and stiffness).
/// rho_inf in [0, 1] is the spectral radius at h omega -> infinity: 1 = no numerical damping
/// (trapezoidal rule), 0 = asymptotic annihilation of the unresolved modes. Second order and
/// unconditionally stable for linear systems at every rho_inf in [0, 1].
///
/// Every function is noexcept and allocation-free (Eigen expressions evaluated into the caller's
/// storage); RT-safe.
#include <Eigen/Core>

namespace flexarm {

/// Generalised-alpha parameters (Chung and Hulbert 1993) for spectral radius rho_inf at infinity:
/// second order, unconditionally stable, maximal high-frequency damping for the given rho_inf.
template <typename Scalar>
void generalized_alpha_coefficients(Scalar rho_inf, Scalar& am, Scalar& af, Scalar& gamma, Scalar& beta) noexcept {
  am = (Scalar(2) * rho_inf - Scalar(1)) / (rho_inf + Scalar(1));
  af = rho_inf / (rho_inf + Scalar(1));
  gamma = Scalar(0.5) - am + af;
  beta = Scalar(0.25) * (Scalar(1) - am + af) * (Scalar(1) - am + af);
}

/// The coefficients and the affine maps of one generalised-alpha step of length h (see the file
/// comment). Works on Eigen vectors/blocks and on scalars alike. RT-safe.
template <typename Scalar>
struct GeneralizedAlpha {
  Scalar h{0}, am{0}, af{0}, gamma{0}, beta{0};

  void configure(Scalar rho_inf, Scalar step) noexcept {
    h = step;
    generalized_alpha_coefficients(rho_inf, am, af, gamma, beta);
  }
  /// d x_{n+1-af} / d a_{n+1} = (1 - af) beta h^2
  Scalar dx_da() const noexcept { return (Scalar(1) - af) * beta * h * h; }
  /// d v_{n+1-af} / d a_{n+1} = (1 - af) gamma h
  Scalar dv_da() const noexcept { return (Scalar(1) - af) * gamma * h; }
  /// d a_{n+1-am} / d a_{n+1} = 1 - am
  Scalar da_da() const noexcept { return Scalar(1) - am; }

  /// out = x_{n+1-af} at a_{n+1} = 0: (1 - af) (x + h v + h^2 (1/2 - beta) a) + af x
  template <typename X, typename V, typename A, typename Out>
  void displacement_predictor(const X& x, const V& v, const A& a, Out&& out) const noexcept {
    out = (Scalar(1) - af) * (x + h * v + h * h * (Scalar(0.5) - beta) * a) + af * x;
  }
  /// out = v_{n+1-af} at a_{n+1} = 0: (1 - af) (v + h (1 - gamma) a) + af v
  template <typename V, typename A, typename Out>
  void velocity_predictor(const V& v, const A& a, Out&& out) const noexcept {
    out = (Scalar(1) - af) * (v + h * (Scalar(1) - gamma) * a) + af * v;
  }
  /// Newmark update of x and v with the old acceleration a and the new one a1 (the caller then
  /// stores a1 as the acceleration history).
  template <typename X, typename V, typename A, typename A1>
  void update(X&& x, V&& v, const A& a, const A1& a1) const noexcept {
    x += h * v + h * h * ((Scalar(0.5) - beta) * a + beta * a1);
    v += h * ((Scalar(1) - gamma) * a + gamma * a1);
  }
};

}  // namespace flexarm
