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
/// Not real-time: construction allocates.
#include <cmath>
#include <stdexcept>
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

template <typename Scalar = double, int N = Eigen::Dynamic>
class FiniteDifferenceOperator : public SpatialOperator<Scalar, N> {
 public:
  using Base = SpatialOperator<Scalar, N>;

  explicit FiniteDifferenceOperator(double beam_length, int n = (N == Eigen::Dynamic ? 64 : N)) {
    if (N != Eigen::Dynamic && n != N) throw std::invalid_argument("FiniteDifferenceOperator: n must equal the compile-time size");
    check_range(nodes_range(SpatialMethod::FiniteDifference), n);
    if (!(beam_length > 0) || !std::isfinite(beam_length)) throw std::invalid_argument("beam length must be > 0");
    using LD = long double;
    using MatLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
    using VecLD = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
    SpatialOperator<LD, Eigen::Dynamic> o;
    o.method = SpatialMethod::FiniteDifference;
    const LD l = beam_length, h = l / n;
    o.length = l;
    o.xi_all = VecLD::LinSpaced(n + 1, 0, l);
    o.xi_all(n) = l;
    o.xi = o.xi_all.tail(n);
    o.weights = VecLD::Constant(n + 1, h);
    o.weights(0) = o.weights(n) = h / 2;
    o.mass_weights = o.weights.tail(n);
    // Nodal values at all nodes from unknowns: P ((n+1) x n), root row zero.
    MatLD P = MatLD::Zero(n + 1, n);
    for (int j = 1; j <= n; ++j) P(j, j - 1) = 1;
    auto val = [&](int i) -> Eigen::Matrix<LD, 1, Eigen::Dynamic> {  // row giving w_i incl. ghosts
      if (i == -1) return P.row(1);                                   // w_{-1} = w_1
      if (i == n + 1) return 2 * P.row(n) - P.row(n - 1);             // kappa_N = 0
      return P.row(i);
    };
    MatLD K(n + 1, n);  // curvature at nodes 0..n
    for (int i = 0; i < n; ++i) K.row(i) = (val(i + 1) - 2 * val(i) + val(i - 1)) / (h * h);
    K.row(n).setZero();
    o.stiffness = K.transpose() * o.weights.asDiagonal() * K;
    o.D[0] = P;
    o.D[2] = K;
    MatLD D1(n + 1, n), D3(n + 1, n), D4(n + 1, n);
    D1.row(0).setZero();  // w'(0) = 0
    for (int i = 1; i < n; ++i) D1.row(i) = (val(i + 1) - val(i - 1)) / (2 * h);
    D1.row(n) = (val(n + 1) - val(n - 1)) / (2 * h);
    for (int i = 1; i < n; ++i) D3.row(i) = (K.row(i + 1) - K.row(i - 1)) / (2 * h);
    D3.row(0) = (-3 * K.row(0) + 4 * K.row(1) - K.row(2)) / (2 * h);
    D3.row(n) = (K.row(n) - K.row(n - 1)) / h;  // consistent tip shear (= -S row n)
    for (int i = 1; i < n; ++i) D4.row(i) = (K.row(i + 1) - 2 * K.row(i) + K.row(i - 1)) / (h * h);
    D4.row(0) = (2 * K.row(0) - 5 * K.row(1) + 4 * K.row(2) - K.row(3)) / (h * h);
    D4.row(n) = (2 * K.row(n) - 5 * K.row(n - 1) + 4 * K.row(n - 2) - K.row(n - 3)) / (h * h);
    o.D[1] = D1;
    o.D[3] = D3;
    o.D[4] = D4;
    static_cast<Base&>(*this) = o.template cast<Scalar, N>();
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
