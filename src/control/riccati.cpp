#include "flexarm/control/riccati.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "flexarm/numerics/eigen_decomposition.hpp"
#include "flexarm/numerics/dense_factorizations.hpp"

namespace flexarm {

namespace {
Eigen::MatrixXd sym(const Eigen::MatrixXd& M) { return 0.5 * (M + M.transpose()); }
}  // namespace

Eigen::MatrixXd dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                              const Eigen::MatrixXd& R, const Eigen::MatrixXd& S, const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd Sx = S.size() ? S : Eigen::MatrixXd::Zero(A.rows(), B.cols());
  const Eigen::MatrixXd AXB = A.transpose() * X * B + Sx;
  const Eigen::MatrixXd G = R + B.transpose() * X * B;
  return A.transpose() * X * A - X - AXB * G.ldlt().solve(AXB.transpose()) + Q;
}

DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const Eigen::MatrixXd& S) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m || R.cols() != m ||
      (S.size() && (S.rows() != n || S.cols() != m)))
    throw std::invalid_argument("solve_dare: inconsistent matrix sizes");
  const Eigen::LLT<Eigen::MatrixXd> llt(sym(R));
  if (llt.info() != Eigen::Success) throw std::runtime_error("solve_dare: R is not positive definite");
  // Cross term removed: A0 = A - B R^{-1} S^T, Q0 = Q - S R^{-1} S^T (docs/lqg.md).
  Eigen::MatrixXd Ak = A, Hk = sym(Q);
  if (S.size()) {
    Ak -= B * llt.solve(S.transpose());
    Hk = sym(Q - S * llt.solve(S.transpose()));
  }
  Eigen::MatrixXd Gk = sym(B * llt.solve(B.transpose()));
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  // SDA: W = I + G_k H_k,
  //   A_{k+1} = A_k W^{-1} A_k,  G_{k+1} = G_k + A_k W^{-1} G_k A_k^T,  H_{k+1} = H_k + A_k^T H_k W^{-1} A_k.
  // H_k -> X quadratically (the error ~ rho(A_cl)^{2^k}).
  DareSolution sol;
  for (int k = 1; k <= 200; ++k) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(I + Gk * Hk);
    const Eigen::MatrixXd WA = lu.solve(Ak), WG = lu.solve(Gk);
    if (!WA.allFinite() || !WG.allFinite()) throw std::runtime_error("solve_dare: singular doubling step");
    const Eigen::MatrixXd Hn = sym(Hk + Ak.transpose() * Hk * WA);
    Gk = sym(Gk + Ak * WG * Ak.transpose());
    Ak = Ak * WA;
    const double dH = (Hn - Hk).norm(), nH = std::max(1.0, Hn.norm());
    Hk = Hn;
    sol.iterations = k;
    if (!Hk.allFinite()) break;
    if (dH <= 1e-14 * nH && Ak.norm() <= 1e-8 * std::max(1.0, A.norm())) break;
    if (dH <= 1e-15 * nH) break;
  }
  if (!Hk.allFinite()) throw std::runtime_error("solve_dare: no stabilising solution (the doubling diverged)");
  sol.X = Hk;
  sol.residual = dare_residual(A, B, Q, R, S, Hk).norm() / std::max(1.0, Hk.norm());
  // (A, B) not stabilisable or an unobservable unit-circle mode: the iterates stall or the
  // closed loop is not stable.
  const Eigen::MatrixXd Sx = S.size() ? S : Eigen::MatrixXd::Zero(n, m);
  const Eigen::MatrixXd K =
      (R + B.transpose() * Hk * B).ldlt().solve(B.transpose() * Hk * A + Sx.transpose());
  const double rho = spectral_radius(A - B * K);
  if (!(sol.residual < 1e-6) || !(rho < 1.0))
    throw std::runtime_error("solve_dare: no stabilising solution (residual " + std::to_string(sol.residual) +
                             ", closed-loop spectral radius " + std::to_string(rho) + ")");
  return sol;
}

Eigen::MatrixXd dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& S, DareSolution* out) {
  const DareSolution sol = solve_dare(A, B, Q, R, S);
  const Eigen::MatrixXd Sx = S.size() ? S : Eigen::MatrixXd::Zero(A.rows(), B.cols());
  const Eigen::MatrixXd K = (R + B.transpose() * sol.X * B).ldlt().solve(B.transpose() * sol.X * A + Sx.transpose());
  if (out) *out = sol;
  return K;
}

KalmanGain kalman_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, const Eigen::MatrixXd& W,
                       const Eigen::MatrixXd& V) {
  // the dual LQR problem: P = A P A^T - A P C^T (C P C^T + V)^{-1} C P A^T + W
  const DareSolution sol = solve_dare(A.transpose(), C.transpose(), W, V);
  KalmanGain g;
  g.P = sol.X;
  const Eigen::MatrixXd Sy = C * g.P * C.transpose() + V;
  g.L = Sy.ldlt().solve(C * g.P).transpose();  // P C^T Sy^{-1} (Sy symmetric)
  return g;
}

double spectral_radius(const Eigen::MatrixXd& M) {
  if (M.size() == 0) return 0.0;
  return eigenvalues(M).cwiseAbs().maxCoeff();
}

void zoh_discretize(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T, Eigen::MatrixXd& Phi,
                    Eigen::MatrixXd& Gamma) {
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(n + m, n + m);
  Z.topLeftCorner(n, n) = A * T;
  Z.topRightCorner(n, m) = B * T;
  const Eigen::MatrixXd E = matrix_exponential(Z);
  Phi = E.topLeftCorner(n, n);
  Gamma = E.topRightCorner(n, m);
}

}  // namespace flexarm
