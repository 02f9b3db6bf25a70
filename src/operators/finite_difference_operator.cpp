// The finite-difference operator's construction in long double, compiled once for every Scalar
// and size of FiniteDifferenceOperator (operators/finite_difference_operator.hpp).
#include "flexarm/operators/finite_difference_operator.hpp"

namespace flexarm {
namespace detail {

SpatialOperator<LD, Eigen::Dynamic> build_finite_difference(double beam_length, int n) {
  check_range(nodes_range(SpatialMethod::FiniteDifference), n);
  if (!(beam_length > 0) || !std::isfinite(beam_length)) throw std::invalid_argument("beam length must be > 0");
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
  return o;
}

}  // namespace detail
}  // namespace flexarm
