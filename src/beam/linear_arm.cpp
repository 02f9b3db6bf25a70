#include "flexarm/beam/linear_arm.hpp"

#include "flexarm/numerics/dense_factorizations.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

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
  // structural damping on the node velocities (beam_dynamics.hpp: C = c_kv EI S + c_a diag(q))
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n + 1, n + 1);
  D.block(1, 1, n, n) = model.kelvin_voigt() * model.EI() * op.stiffness;
  D.diagonal().tail(n) += model.air_damping() * op.mass_weights;
  Eigen::MatrixXd Bq = Eigen::MatrixXd::Zero(n + 1, 2);
  Bq(0, 0) = 1;
  Bq(0, 1) = model.length();
  Bq(n, 1) = 1;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(Mm);
  LinearArm lin;
  lin.Mm = Mm;
  lin.D = D;
  lin.K = K;
  lin.Bq = Bq;
  const int s = 2 * n + 2;
  lin.A = Eigen::MatrixXd::Zero(s, s);
  lin.A.block(0, n + 1, n + 1, n + 1).setIdentity();
  lin.A.block(n + 1, 0, n + 1, n + 1) = -lu.solve(K);
  lin.A.block(n + 1, n + 1, n + 1, n + 1) = -lu.solve(D);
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

Eigen::VectorXd gravity_load(const Model& model, const SpatialOperator<double>& op) {
  const int n = op.dofs();
  Eigen::VectorXd G = Eigen::VectorXd::Zero(n + 1);
  G(0) = (0.5 * model.beam_mass() + model.tip_mass()) * model.length();
  G(n) = model.tip_mass();
  if (model.distributed_gravity()) G.tail(n) += model.rho_A() * op.mass_weights;
  return G;
}

ArmModes free_hub_modes(const LinearArm& lin) {
  const Eigen::Index r = lin.Mm.rows();
  // Mm^{-1} K: the Chebyshev stiffness is not exactly symmetric, so the general eigensolver is
  // used and the (real) eigenvalues kept.
  const Eigen::MatrixXd MK = Eigen::FullPivLU<Eigen::MatrixXd>(lin.Mm).solve(lin.K);
  const EigenDecomposition<double> es = eigen_decompose(MK, true);
  std::vector<int> idx(static_cast<std::size_t>(r));
  std::iota(idx.begin(), idx.end(), 0);
  const Eigen::VectorXd lam = es.values.real();
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return lam(a) < lam(b); });
  ArmModes md;
  md.omega.resize(r);
  md.Phi.resize(r, r);
  for (Eigen::Index j = 0; j < r; ++j) {
    const int i = idx[static_cast<std::size_t>(j)];
    md.omega(j) = std::sqrt(std::max(0.0, lam(i)));
    Eigen::VectorXd phi = es.vectors.col(i).real();
    if (j == 0) {  // the rigid mode: exactly [1, 0, ..., 0] (K has no theta column)
      phi.setZero();
      phi(0) = 1;
      md.omega(0) = 0;
    }
    const double m2 = phi.dot(lin.Mm * phi);
    if (!(m2 > 0)) throw std::runtime_error("free_hub_modes: degenerate mode shape");
    phi /= std::sqrt(m2);
    if (phi(r - 1) < 0) phi = -phi;  // sign: positive tip value
    md.Phi.col(j) = phi;
  }
  return md;
}

}  // namespace flexarm
