#include "flexarm/numerics/eigen_decomposition.hpp"

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

namespace flexarm {

namespace {
template <typename Real>
EigenDecomposition<Real> decompose(const Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>& A, bool vectors) {
  const Eigen::EigenSolver<Eigen::Matrix<Real, Eigen::Dynamic, Eigen::Dynamic>> es(A, vectors);
  EigenDecomposition<Real> d;
  d.ok = es.info() == Eigen::Success;
  d.values = es.eigenvalues();
  if (vectors && d.ok) d.vectors = es.eigenvectors();
  return d;
}
}  // namespace

EigenDecomposition<double> eigen_decompose(const Eigen::MatrixXd& A, bool vectors) { return decompose(A, vectors); }

EigenDecomposition<long double> eigen_decompose(const Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>& A,
                                                bool vectors) {
  return decompose(A, vectors);
}

Eigen::VectorXcd eigenvalues(const Eigen::MatrixXd& A) { return decompose(A, false).values; }

Eigen::MatrixXd matrix_exponential(const Eigen::MatrixXd& A) { return A.exp(); }

}  // namespace flexarm
