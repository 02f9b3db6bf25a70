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
/// Not real-time: construction allocates and costs O(N^3) in long double.
#include <cmath>
#include <stdexcept>
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {
namespace detail {

using LD = long double;
using MatLD = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using VecLD = Eigen::Matrix<LD, Eigen::Dynamic, 1>;

inline LD pi_ld() { return 3.141592653589793238462643383279502884L; }

/// Row vector of d-th derivatives (in t in [-1,1]) of T_0..T_deg at t.
inline VecLD chebyshev_derivatives(int deg, LD t, int d) {
  // table[k][m] = T_k^{(m)}(t), recurrence T_{k+1}^{(m)} = 2t T_k^{(m)} + 2m T_k^{(m-1)} - T_{k-1}^{(m)}
  MatLD T = MatLD::Zero(deg + 1, d + 1);
  T(0, 0) = 1;
  if (deg >= 1) {
    T(1, 0) = t;
    if (d >= 1) T(1, 1) = 1;
  }
  for (int k = 1; k < deg; ++k)
    for (int m = 0; m <= d; ++m)
      T(k + 1, m) = 2 * t * T(k, m) + (m > 0 ? 2 * m * T(k, m - 1) : 0) - T(k - 1, m);
  return T.col(d);
}

/// Standard Clenshaw-Curtis weights on [-1, 1] at t_j = -cos(j pi / N).
inline VecLD clenshaw_curtis_unit(int N) {
  VecLD w = VecLD::Zero(N + 1);
  const LD pi = pi_ld();
  for (int j = 0; j <= N; ++j) {
    const LD th = pi * j / N;
    LD s = 0;
    for (int k = 0; k <= N / 2; ++k) {
      const LD bk = (k == 0 || 2 * k == N) ? 1 : 2;
      s += bk / (1 - 4 * (LD)k * k) * std::cos(2 * k * th);
    }
    const LD cj = (j == 0 || j == N) ? 1 : 2;
    w(j) = cj / N * s;
  }
  return w;
}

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
    check_range(nodes_range(SpatialMethod::Chebyshev), n);
    if (!(beam_length > 0) || !std::isfinite(beam_length)) throw std::invalid_argument("beam length must be > 0");
    static_cast<Base&>(*this) = build(static_cast<detail::LD>(beam_length), n).template cast<Scalar, N>();
    cc_weights_ = cc_.template cast<Scalar>();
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
    using namespace detail;
    const double l = static_cast<double>(this->length);
    if (!(x >= 0.0 && x <= l))
      throw std::invalid_argument("ChebyshevOperator::evaluation_row: xi must be in [0, l] (got " + std::to_string(x) + ")");
    if (k < 0 || k > 4)
      throw std::invalid_argument("ChebyshevOperator::evaluation_row: derivative order k must be in 0..4 (got " + std::to_string(k) + ")");
    const int deg = static_cast<int>(coeff_.rows()) - 1;
    const LD ll = static_cast<LD>(l);
    LD t = 2 * static_cast<LD>(x) / ll - 1;
    t = t < -1 ? LD(-1) : (t > 1 ? LD(1) : t);
    const LD sk = std::pow(2 / ll, static_cast<LD>(k));
    const Eigen::Matrix<LD, 1, Eigen::Dynamic> r = chebyshev_derivatives(deg, t, k).transpose() * coeff_ * sk;
    return r.template cast<Scalar>();
  }

 private:
  SpatialOperator<detail::LD, Eigen::Dynamic> build(detail::LD l, int n) {
    using namespace detail;
    SpatialOperator<LD, Eigen::Dynamic> o;
    o.method = SpatialMethod::Chebyshev;
    o.length = l;
    const LD pi = pi_ld();
    VecLD t(n + 1);
    for (int j = 0; j <= n; ++j) t(j) = -std::cos(pi * j / n);
    t(0) = -1;
    t(n) = 1;
    o.xi_all = (t.array() + 1) * (l / 2);
    o.xi = o.xi_all.tail(n);
    const int deg = n + 2;
    const LD sc = 2 / l;  // d/dxi = (2/l) d/dt
    // Conditions: values at nodes 1..n, w(0), w'(0), w''(l).
    MatLD A(deg + 1, deg + 1);
    for (int j = 1; j <= n; ++j) A.row(j - 1) = chebyshev_derivatives(deg, t(j), 0).transpose();
    A.row(n) = chebyshev_derivatives(deg, -1, 0).transpose();
    A.row(n + 1) = chebyshev_derivatives(deg, -1, 1).transpose() * sc;
    A.row(n + 2) = chebyshev_derivatives(deg, 1, 2).transpose() * (sc * sc);
    const MatLD Ainv = A.fullPivLu().inverse();
    const MatLD C = Ainv.leftCols(n);  // coefficients from nodal values
    coeff_ = C;
    for (int k = 0; k <= 4; ++k) {
      MatLD E(n + 1, deg + 1);
      for (int j = 0; j <= n; ++j) E.row(j) = chebyshev_derivatives(deg, t(j), k).transpose() * std::pow(sc, (LD)k);
      o.D[k] = E * C;
    }
    // Model quadrature: interpolatory rule on nodes 0..n-1 (tip excluded).
    MatLD V(n, n);
    VecLD mom(n);
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j) V(k, j) = chebyshev_derivatives(k, t(j), 0)(k);
      mom(k) = (k % 2 == 1) ? 0 : 2 / (1 - (LD)k * k);
    }
    VecLD q = V.fullPivLu().solve(mom) * (l / 2);
    o.weights = VecLD::Zero(n + 1);
    o.weights.head(n) = q;
    o.mass_weights = o.weights.tail(n);
    o.stiffness.resize(n, n);
    for (int j = 0; j < n - 1; ++j) o.stiffness.row(j) = o.mass_weights(j) * o.D[4].row(j + 1);
    o.stiffness.row(n - 1) = -o.D[3].row(n);
    cc_ = clenshaw_curtis_unit(n) * (l / 2);
    return o;
  }
  detail::VecLD cc_;
  detail::MatLD coeff_;  ///< Chebyshev coefficients (T_0..T_{N+2}) from the nodal values w_1..w_N
  typename Base::NodeVector cc_weights_;
};

}  // namespace flexarm
