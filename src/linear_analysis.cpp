#include "flexarm/loop/linear_analysis.hpp"

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

namespace flexarm {

LinearArm linearize_at_rest(const Model& model, const SpatialOperator<double>& op) {
  const int n = op.dofs();
  Eigen::VectorXd mu = op.mass_weights * model.rho_A();
  mu(n - 1) += model.tip_mass();
  const Eigen::VectorXd muxi = mu.cwiseProduct(op.xi);
  // mass matrix over [theta, w]
  Eigen::MatrixXd Mm = Eigen::MatrixXd::Zero(n + 1, n + 1);
  Mm(0, 0) = model.hub_inertia() + muxi.dot(op.xi);
  Mm.block(0, 1, 1, n) = muxi.transpose();
  Mm.block(1, 0, n, 1) = muxi;
  Mm.block(1, 1, n, n) = mu.asDiagonal();
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + 1, n + 1);
  K.block(1, 1, n, n) = model.EI() * op.stiffness;
  Eigen::MatrixXd Bq = Eigen::MatrixXd::Zero(n + 1, 2);
  Bq(0, 0) = 1;
  Bq(0, 1) = model.length();
  Bq(n, 1) = 1;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(Mm);
  LinearArm lin;
  const int s = 2 * n + 2;
  lin.A = Eigen::MatrixXd::Zero(s, s);
  lin.A.block(0, n + 1, n + 1, n + 1).setIdentity();
  lin.A.block(n + 1, 0, n + 1, n + 1) = -lu.solve(K);
  lin.B = Eigen::MatrixXd::Zero(s, 2);
  lin.B.block(n + 1, 0, n + 1, 2) = lu.solve(Bq);
  lin.C = Eigen::MatrixXd::Zero(5, s);
  lin.C(0, 0) = 1;
  lin.C(1, n + 1) = 1;
  lin.C(2, n) = 1;
  lin.C(3, 2 * n + 1) = 1;
  lin.C.block(4, 1, 1, n) = -op.stiffness.row(n - 1);
  return lin;
}

Eigen::MatrixXd pds_output_gain(const PdsSettings& g) {
  Eigen::MatrixXd Kc = Eigen::MatrixXd::Zero(2, 5);
  Kc(0, 0) = g.kp;
  Kc(0, 1) = g.kd;
  Kc(1, 2) = g.kpw;
  Kc(1, 3) = g.kdw;
  Kc(1, 4) = g.ksw;
  return Kc;
}

double pds_continuous_abscissa(const LinearArm& lin, const PdsSettings& g) {
  const Eigen::MatrixXd Acl = lin.A - lin.B * pds_output_gain(g) * lin.C;
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues();
  return ev.real().maxCoeff();
}

double pds_sampled_spectral_radius(const LinearArm& lin, const PdsSettings& g, double T) {
  const int s = static_cast<int>(lin.A.rows());
  // exp([[A, B], [0, 0]] T) = [[Phi, Gamma], [0, I]]
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(s + 2, s + 2);
  Z.topLeftCorner(s, s) = lin.A * T;
  Z.topRightCorner(s, 2) = lin.B * T;
  const Eigen::MatrixXd E = Z.exp();
  const Eigen::MatrixXd Phi = E.topLeftCorner(s, s), Gamma = E.topRightCorner(s, 2);
  const Eigen::MatrixXd Acl = Phi - Gamma * pds_output_gain(g) * lin.C;
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(Acl, false).eigenvalues();
  return ev.cwiseAbs().maxCoeff();
}

}  // namespace flexarm
