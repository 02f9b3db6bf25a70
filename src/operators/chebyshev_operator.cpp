// The Chebyshev operator's construction in long double, compiled once for every Scalar and size
// of ChebyshevOperator (operators/chebyshev_operator.hpp; docs/discretisation.md).
#include "flexarm/operators/chebyshev_operator.hpp"

#include <cmath>
#include <string>

namespace flexarm {
namespace detail {

namespace {

LD pi_ld() { return 3.141592653589793238462643383279502884L; }

/// Row vector of d-th derivatives (in t in [-1,1]) of T_0..T_deg at t.
VecLD chebyshev_derivatives(int deg, LD t, int d) {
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
VecLD clenshaw_curtis_unit(int N) {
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

}  // namespace

ChebyshevConstruction build_chebyshev(double beam_length, int n) {
  check_range(nodes_range(SpatialMethod::Chebyshev), n);
  if (!(beam_length > 0) || !std::isfinite(beam_length)) throw std::invalid_argument("beam length must be > 0");
  const LD l = static_cast<LD>(beam_length);
  ChebyshevConstruction c;
  SpatialOperator<LD, Eigen::Dynamic>& o = c.op;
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
  c.coefficients = C;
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
  c.clenshaw_curtis = clenshaw_curtis_unit(n) * (l / 2);
  return c;
}

Eigen::Matrix<LD, 1, Eigen::Dynamic> chebyshev_evaluation_row(const MatLD& coefficients, double l, double x, int k) {
  if (!(x >= 0.0 && x <= l))
    throw std::invalid_argument("ChebyshevOperator::evaluation_row: xi must be in [0, l] (got " + std::to_string(x) + ")");
  if (k < 0 || k > 4)
    throw std::invalid_argument("ChebyshevOperator::evaluation_row: derivative order k must be in 0..4 (got " + std::to_string(k) + ")");
  const int deg = static_cast<int>(coefficients.rows()) - 1;
  const LD ll = static_cast<LD>(l);
  LD t = 2 * static_cast<LD>(x) / ll - 1;
  t = t < -1 ? LD(-1) : (t > 1 ? LD(1) : t);
  const LD sk = std::pow(2 / ll, static_cast<LD>(k));
  return chebyshev_derivatives(deg, t, k).transpose() * coefficients * sk;
}

}  // namespace detail
}  // namespace flexarm
