#pragma once
/// @file finite_difference_operator.hpp
/// Second-order finite differences on a uniform grid, in energy-consistent (lumped-mass) form.
///
/// Grid xi_i = i h, h = l / N. Curvature kappa_i = (w_{i+1} - 2 w_i + w_{i-1}) / h^2 at
/// i = 0..N-1 with the ghost value w_{-1} = w_1 (clamp, w'(0) = 0, second order) and
/// kappa_N = 0 (w''(l) = 0). The elastic energy is 1/2 EI sum_i q_i kappa_i^2 with trapezoid
/// weights q, so S = C^T diag(q) C is symmetric positive definite: the clamped spectrum is real
/// and positive, and the semi-discrete arm is a Lagrangian system (energy is conserved exactly
/// up to time-integration error). Interior rows are the 5-point w'''' stencil times h; the tip
/// row gives w'''(l) = (kappa_N - kappa_{N-1}) / h. The tip node carries the trapezoid half-cell
/// of beam mass rho A h / 2 next to the payload M (the reduced model accounts for it).
/// Frequencies converge as O(h^2) (tests/test_operators.cpp).
///
/// Not real-time: construction allocates (compiled once, src/operators/finite_difference_operator.cpp).
#include <cmath>
#include <stdexcept>
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {
namespace detail {
/// The finite-difference operator of n unknown nodes on a beam of length l, built in long double.
/// Compiled once (src/operators/finite_difference_operator.cpp) for every Scalar and size. Throws
/// std::invalid_argument for n or l out of range. Not RT.
SpatialOperator<LD, Eigen::Dynamic> build_finite_difference(double beam_length, int n);
}  // namespace detail

template <typename Scalar = double, int N = Eigen::Dynamic>
class FiniteDifferenceOperator : public SpatialOperator<Scalar, N> {
 public:
  using Base = SpatialOperator<Scalar, N>;

  explicit FiniteDifferenceOperator(double beam_length, int n = (N == Eigen::Dynamic ? 64 : N)) {
    if (N != Eigen::Dynamic && n != N) throw std::invalid_argument("FiniteDifferenceOperator: n must equal the compile-time size");
    static_cast<Base&>(*this) = detail::build_finite_difference(beam_length, n).template cast<Scalar, N>();
  }

  /// Row vector r with r * w ~ w^(k)(xi) at any xi in [0, l], k = 0..4: piecewise-linear
  /// interpolation, between the two neighbouring nodes, of the node-wise derivative rows D[k]
  /// (exact on the nodes). Only about second-order accurate (linear interpolation error
  /// O(h^2) plus the O(h^2) or, at the ends, O(h) error of the stencils); meant for sensors,
  /// not for the dynamics. Not real-time: allocates. Throws std::invalid_argument for xi
  /// outside [0, l] or k outside 0..4.
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> evaluation_row(double x, int k) const {
    const double l = static_cast<double>(this->length);
    if (!(x >= 0.0 && x <= l))
      throw std::invalid_argument("FiniteDifferenceOperator::evaluation_row: xi must be in [0, l] (got " + std::to_string(x) + ")");
    if (k < 0 || k > 4)
      throw std::invalid_argument("FiniteDifferenceOperator::evaluation_row: derivative order k must be in 0..4 (got " + std::to_string(k) + ")");
    const int n = this->dofs();
    const double h = l / n;
    int i = static_cast<int>(std::floor(x / h));
    i = i < 0 ? 0 : (i > n - 1 ? n - 1 : i);
    double s = (x - static_cast<double>(this->xi_all(i))) / h;
    s = s < 0 ? 0.0 : (s > 1 ? 1.0 : s);
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> r =
        Scalar(1 - s) * this->D[k].row(i) + Scalar(s) * this->D[k].row(i + 1);
    return r;
  }
};

}  // namespace flexarm
