#pragma once
/// @file chebyshev_operator.hpp
/// Chebyshev collocation on Gauss-Lobatto points with the boundary conditions built into the
/// polynomial (no row replacement).
///
/// Grid: xi_j = l/2 (1 - cos(j pi / N)), j = 0..N. The deflection is the polynomial of degree
/// N + 2 that takes the nodal values w_1..w_N and satisfies w(0) = w'(0) = 0 and w''(l) = 0
/// exactly (N + 3 conditions). The beam equation (12) is collocated at the N - 1 interior
/// nodes and the tip node obeys the boundary equation (13), so that S has rows
/// q_j w''''(xi_j) (j < N) and -w'''(l) (tip). This square "raised degree" collocation keeps the
/// clamped spectrum real and positive (tests/test_operators.cpp checks N = 8..48), unlike
/// replacing PDE rows by boundary rows.
///
/// Model quadrature: the interpolatory rule on nodes 0..N-1 (Clenshaw-Curtis-Radau, all
/// weights >= 0, exact to degree N - 1). It gives the tip node zero distributed mass, as in
/// the continuum where the tip is a point carrying only M; this makes
/// int xi w'''' = l w'''(l) + w''(0) and the reduced two-degree-of-freedom form (docs/model-interpretation.md R3)
/// hold exactly in the discrete model. The standard Clenshaw-Curtis weights on all N + 1
/// nodes (exact to degree N) are available for integrating general grid functions.
///
/// Not real-time: construction allocates and costs O(N^3) in long double. The construction is
/// compiled once (src/operators/chebyshev_operator.cpp) for every Scalar and size.
#include <stdexcept>
#include <utility>

#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {
namespace detail {

/// The Chebyshev operator of n unknown nodes on a beam of length l, built in long double: the
/// operator, the Clenshaw-Curtis weights on all nodes and the coefficients (T_0..T_{n+2}) of the
/// reconstruction from the nodal values. Compiled once (src/operators/chebyshev_operator.cpp):
/// the construction does not depend on the operator's Scalar or compile-time size, only the cast
/// does. Throws std::invalid_argument for n or l out of range. Not RT.
struct ChebyshevConstruction {
  SpatialOperator<LD, Eigen::Dynamic> op;
  VecLD clenshaw_curtis;
  MatLD coefficients;
};
ChebyshevConstruction build_chebyshev(double beam_length, int n);

/// The row r with r * w = w^(k)(x) of the reconstruction with these coefficients (see
/// ChebyshevOperator::evaluation_row). Throws std::invalid_argument for x outside [0, l] or k
/// outside 0..4. Not RT.
Eigen::Matrix<LD, 1, Eigen::Dynamic> chebyshev_evaluation_row(const MatLD& coefficients, double beam_length, double x, int k);

}  // namespace detail

/// Chebyshev operator with N unknown nodes (N = Eigen::Dynamic: size given at run time).
template <typename Scalar = double, int N = Eigen::Dynamic>
class ChebyshevOperator : public SpatialOperator<Scalar, N> {
 public:
  using Base = SpatialOperator<Scalar, N>;

  /// @param length beam length (> 0); @param n unknown nodes (must equal N when N is fixed).
  /// Throws std::invalid_argument on a bad size or length.
  explicit ChebyshevOperator(double beam_length, int n = (N == Eigen::Dynamic ? 16 : N)) {
    if (N != Eigen::Dynamic && n != N) throw std::invalid_argument("ChebyshevOperator: n must equal the compile-time size");
    detail::ChebyshevConstruction c = detail::build_chebyshev(beam_length, n);
    static_cast<Base&>(*this) = c.op.template cast<Scalar, N>();
    cc_weights_ = c.clenshaw_curtis.template cast<Scalar>();
    coeff_ = std::move(c.coefficients);
  }

  /// Clenshaw-Curtis weights on all N + 1 nodes (exact for polynomials of degree N).
  const typename Base::NodeVector& clenshaw_curtis_weights() const noexcept { return cc_weights_; }

  /// Row vector r with r * w = w^(k)(x) for the degree-(N + 2) reconstruction of the nodal
  /// values w = (w_1..w_N), at any point xi in [0, l] (on or off the grid), k = 0..4.
  /// Exact for every polynomial of degree <= N + 2 that satisfies the boundary conditions.
  /// Evaluated in long double and rounded to Scalar. For sensors at arbitrary positions
  /// (sensors/sensor_model.hpp precomputes the rows once).
  /// Not real-time: allocates. Throws std::invalid_argument for xi outside [0, l] or k outside 0..4.
  Eigen::Matrix<Scalar, 1, Eigen::Dynamic> evaluation_row(double x, int k) const {
    return detail::chebyshev_evaluation_row(coeff_, static_cast<double>(this->length), x, k).template cast<Scalar>();
  }

 private:
  detail::MatLD coeff_;  ///< Chebyshev coefficients (T_0..T_{N+2}) from the nodal values w_1..w_N
  typename Base::NodeVector cc_weights_;
};

}  // namespace flexarm
