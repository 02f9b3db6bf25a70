#include "flexarm/numerics/phi_functions.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "flexarm/numerics/eigen_decomposition.hpp"  // matrix_exponential: MatrixFunctions compiled once

namespace flexarm {

namespace {
// Diagonal similarity D (powers of 2) that balances the row and column norms of X (the scaling
// step of LAPACK's xGEBAL, Parlett and Reinsch 1969). The plant's A mixes positions and rates of
// stiff collocation modes (||A||_1 ~ 1e12 against a spectral radius ~ 1e6 1/s): unbalanced,
// scaling and squaring takes ~30 squarings and loses ~1e-7 relative accuracy; balanced, about 10.
Eigen::VectorXd balancing(const Eigen::MatrixXd& X) {
  const int n = static_cast<int>(X.rows());
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd B = X;
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const double c = B.col(i).norm(), r = B.row(i).norm();
      const double cc = std::sqrt(std::max(0.0, c * c - B(i, i) * B(i, i)));
      const double rr = std::sqrt(std::max(0.0, r * r - B(i, i) * B(i, i)));
      if (!(cc > 0) || !(rr > 0)) continue;
      const double f = std::exp2(std::round(0.5 * std::log2(rr / cc)));  // cc f = rr / f
      if (f == 1.0) continue;
      if (cc * f + rr / f >= 0.95 * (cc + rr)) continue;
      B.col(i) *= f;
      B.row(i) /= f;
      d(i) *= f;
      changed = true;
    }
    if (!changed) break;
  }
  return d;
}
}  // namespace

PhiSet phi_functions(const Eigen::MatrixXd& X, int first, int p) {
  const int n = static_cast<int>(X.rows());
  if (X.cols() != n || n < 1 || p < 1 || first < 0 || first + p > n)
    throw std::invalid_argument("phi_functions: X must be square and the column block [" + std::to_string(first) + ", " +
                                std::to_string(first + p) + ") inside it");
  if (!X.allFinite()) throw std::invalid_argument("phi_functions: X is not finite");
  // balanced: Xb = D^-1 X D, phi_k(X) S = D phi_k(Xb) D^-1 S
  const Eigen::VectorXd d = balancing(X);
  const int m = n + 3 * p;
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m, m);
  W.topLeftCorner(n, n) = d.cwiseInverse().asDiagonal() * X * d.asDiagonal();
  for (int i = 0; i < p; ++i) {
    W(first + i, n + i) = 1.0 / d(first + i);  // D^-1 S
    W(n + i, n + p + i) = 1.0;                 // I
    W(n + p + i, n + 2 * p + i) = 1.0;         // I
  }
  const Eigen::MatrixXd eW = matrix_exponential(W);
  PhiSet s;
  s.E = d.asDiagonal() * eW.topLeftCorner(n, n) * d.cwiseInverse().asDiagonal();
  s.P1 = d.asDiagonal() * eW.block(0, n, n, p);
  s.P2 = d.asDiagonal() * eW.block(0, n + p, n, p);
  s.P3 = d.asDiagonal() * eW.block(0, n + 2 * p, n, p);
  return s;
}

PhiSet doubled(const PhiSet& s) {
  PhiSet d;
  d.E = s.E * s.E;
  d.P1 = 0.5 * (s.E * s.P1 + s.P1);
  d.P2 = 0.25 * (s.E * s.P2 + s.P1 + s.P2);
  d.P3 = 0.125 * (s.E * s.P3 + 0.5 * s.P1 + s.P2 + s.P3);
  return d;
}

}  // namespace flexarm
