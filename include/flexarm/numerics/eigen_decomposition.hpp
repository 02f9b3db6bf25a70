#pragma once
/// @file eigen_decomposition.hpp
/// Dense eigenvalue problems and the matrix exponential, compiled once, in the library
/// (src/numerics/eigen_decomposition.cpp). Eigen's EigenSolver costs 10-20 s of compile time in
/// every translation unit that instantiates it, and it was instantiated in a dozen of them
/// (docs/performance.md, "Build time"); callers include this header instead of
/// <Eigen/Eigenvalues>. The results are those of Eigen::EigenSolver and Eigen's
/// MatrixFunctions, bit for bit. Allocate; not real-time safe.
#include <Eigen/Core>
#include <complex>

namespace flexarm {

/// The eigenvalues (and on request the eigenvectors) of a real square matrix.
template <typename Real>
struct EigenDecomposition {
  Eigen::Matrix<std::complex<Real>, Eigen::Dynamic, 1> values;
  Eigen::Matrix<std::complex<Real>, Eigen::Dynamic, Eigen::Dynamic> vectors;  ///< empty unless asked for
  bool ok = false;  ///< Eigen::Success (the QR iteration converged); values are filled either way
};

/// Eigen::EigenSolver(A, vectors) on a real square matrix.
EigenDecomposition<double> eigen_decompose(const Eigen::MatrixXd& A, bool vectors = false);
/// The same in long double (the clamped modes of the modal observer and plant).
EigenDecomposition<long double> eigen_decompose(const Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>& A,
                                                bool vectors = false);

/// Eigenvalues of a real square matrix (eigen_decompose(A).values).
Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& A);

/// exp(A) (Eigen's MatrixFunctions: scaling and squaring with a Pade approximant).
Eigen::MatrixXd matrix_exponential(const Eigen::MatrixXd& A);

}  // namespace flexarm
