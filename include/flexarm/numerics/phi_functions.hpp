#pragma once
/// @file phi_functions.hpp
/// The matrix exponential and the phi-functions of exponential integrators,
///   phi_0(X) = e^X,  phi_k(X) = int_0^1 e^{(1-s) X} s^{k-1} / (k-1)! ds   (k >= 1),
/// for X = h A, applied to a block of columns S of the identity (the rows a remainder acts on:
/// the plant's rate rows, docs/fast-plant.md "Exponential stepping"). Built at configure time
/// (allocates; not real-time safe); the products with them are the integrator's hot path.
///
/// phi_functions(): one scaling-and-squaring Pade exponential (matrix_exponential, Eigen's
/// MatrixFunctions) of the balanced
/// augmented matrix [[X, S, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]], whose first block
/// row is [e^X, phi_1(X) S, phi_2(X) S, phi_3(X) S] (Al-Mohy and Higham 2011, Theorem 2.1).
/// doubled(): the same set at 2X from the set at X (no new exponential),
///   phi_k(2X) = 2^-k [e^X phi_k(X) + sum_{j=1..k} phi_j(X) / (k - j)!],
/// so one exponential at the finest step serves every coarser one.
#include <Eigen/Core>

namespace flexarm {

/// e^X and phi_1..phi_3(X) S for one step (S: columns first..first+p-1 of the identity).
struct PhiSet {
  Eigen::MatrixXd E;           ///< e^X (n x n)
  Eigen::MatrixXd P1, P2, P3;  ///< phi_k(X) S (n x p)
};

/// The set for X (n x n) and the column block [first, first + p). Throws std::invalid_argument
/// on bad sizes or a non-finite X. Not real-time safe.
PhiSet phi_functions(const Eigen::MatrixXd& X, int first, int p);

/// The set at 2X from the set at X (same column block). Not real-time safe.
PhiSet doubled(const PhiSet& s);

}  // namespace flexarm
