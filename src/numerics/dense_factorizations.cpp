// The one copy of Eigen's MatrixXd LU and LDLT routines that the other units declare extern
// (numerics/dense_factorizations.hpp).
#include "flexarm/numerics/dense_factorizations.hpp"

template void Eigen::FullPivLU<Eigen::MatrixXd>::computeInPlace();
template void Eigen::FullPivLU<Eigen::MatrixXd>::_solve_impl<Eigen::MatrixXd, Eigen::MatrixXd>(const Eigen::MatrixXd&,
                                                                                                Eigen::MatrixXd&) const;
template void Eigen::PartialPivLU<Eigen::MatrixXd>::compute();
template Eigen::LDLT<Eigen::MatrixXd>& Eigen::LDLT<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(
    const Eigen::EigenBase<Eigen::MatrixXd>&);
