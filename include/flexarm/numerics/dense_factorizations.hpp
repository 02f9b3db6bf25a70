#pragma once
/// @file dense_factorizations.hpp
/// Eigen's dense LU and LDLT factorizations of Eigen::MatrixXd, compiled once: flexarm_rt_core
/// instantiates their factorization and solve routines (src/numerics/dense_factorizations.cpp)
/// and every other unit that includes this header calls that copy instead of compiling its own.
/// These are the roots of the largest Eigen code that the plant, the closed loop and the LQG design
/// share (the blocked LU with its GEMM and triangular-solve kernels): the simulation library's unit
/// compiled them a second time, about 4 CPU s (docs/architecture.md, "Build cost").
/// The same templates, explicitly instantiated: the results are bit for bit those of Eigen's
/// implicit instantiations. Any file that factorises a MatrixXd includes it (it includes
/// <Eigen/Cholesky> and <Eigen/LU>); one that does not compiles its own copy, which is correct but
/// slower to build. Not a real-time API (the factorizations allocate).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

extern template void Eigen::FullPivLU<Eigen::MatrixXd>::computeInPlace();
extern template void Eigen::FullPivLU<Eigen::MatrixXd>::_solve_impl<Eigen::MatrixXd, Eigen::MatrixXd>(
    const Eigen::MatrixXd&, Eigen::MatrixXd&) const;
extern template void Eigen::PartialPivLU<Eigen::MatrixXd>::compute();
extern template Eigen::LDLT<Eigen::MatrixXd>& Eigen::LDLT<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(
    const Eigen::EigenBase<Eigen::MatrixXd>&);
