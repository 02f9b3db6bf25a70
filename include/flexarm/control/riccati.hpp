#pragma once
/// @file riccati.hpp
/// Discrete algebraic Riccati equation (DARE) and the gains built on it: the discrete LQR gain
/// and the discrete (steady-state) Kalman filter gain. Eigen has no DARE; this is the structured
/// doubling algorithm (SDA) of Chu, Fan and Lin ("A structure-preserving doubling algorithm for
/// discrete-time algebraic Riccati equations", Linear Algebra Appl. 396, 2005), derived in
/// docs/lqg.md. Design-time code (used by configure()): allocates, may throw. Not real-time.
#include <Eigen/Dense>

namespace flexarm {

/// The stabilising solution X = X^T >= 0 of
///   X = A^T X A - (A^T X B + S) (R + B^T X B)^{-1} (B^T X A + S^T) + Q
/// (cost sum x^T Q x + 2 x^T S u + u^T R u), with R > 0 and (A, B) stabilisable.
struct DareSolution {
  Eigen::MatrixXd X;    ///< the solution
  int iterations = 0;   ///< doubling steps taken
  double residual = 0;  ///< ||DARE(X)||_F / max(1, ||X||_F)
};

/// Solves the DARE by structured doubling. Throws std::runtime_error if R is not positive
/// definite, a doubling step is singular, or the iteration does not converge (no stabilising
/// solution: (A, B) not stabilisable or (Q, A) has an unobservable mode on the unit circle).
DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const Eigen::MatrixXd& S = Eigen::MatrixXd());

/// The residual matrix of the DARE at X (zero at a solution).
Eigen::MatrixXd dare_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                              const Eigen::MatrixXd& R, const Eigen::MatrixXd& S, const Eigen::MatrixXd& X);

/// Discrete LQR: u = -K x minimising sum x^T Q x + 2 x^T S u + u^T R u for x+ = A x + B u.
/// K = (R + B^T X B)^{-1} (B^T X A + S^T). Not RT.
Eigen::MatrixXd dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& S = Eigen::MatrixXd(), DareSolution* sol = nullptr);

/// Steady-state Kalman filter for x+ = A x + w, y = C x + v, E[w w^T] = W, E[v v^T] = V (V > 0).
struct KalmanGain {
  Eigen::MatrixXd P;  ///< a-priori (predicted) error covariance, the DARE solution of the dual problem
  Eigen::MatrixXd L;  ///< measurement-update gain: x_{k|k} = x_{k|k-1} + L (y_k - C x_{k|k-1}); L = P C^T (C P C^T + V)^{-1}
};
KalmanGain kalman_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, const Eigen::MatrixXd& W, const Eigen::MatrixXd& V);

/// Spectral radius max |eig(M)|. Not RT.
double spectral_radius(const Eigen::MatrixXd& M);

/// Zero-order-hold discretisation of x' = A x + B u over T: Phi = e^{A T},
/// Gamma = int_0^T e^{A s} ds B (one matrix exponential of the block [[A, B], [0, 0]] T). Not RT.
void zoh_discretize(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double T, Eigen::MatrixXd& Phi,
                    Eigen::MatrixXd& Gamma);

}  // namespace flexarm
