#include "flexarm/control/lqg.hpp"

#include <sstream>
#include <stdexcept>
#include <vector>

#include "flexarm/beam/linear_arm.hpp"
#include "flexarm/control/riccati.hpp"
#include "flexarm/numerics/dense_factorizations.hpp"

namespace flexarm {

unsigned parse_lqg_outputs(const std::string& list) {
  static const char* names[5] = {"theta", "theta_d", "w_tip", "w_tip_d", "w3_tip"};
  unsigned mask = 0;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b == std::string::npos) continue;
    const std::string name = item.substr(b, e - b + 1);
    int k = -1;
    for (int i = 0; i < 5; ++i)
      if (name == names[i]) k = i;
    if (k < 0)
      throw std::invalid_argument("controller.lqg.outputs: unknown output '" + name +
                                  "' (expected a comma-separated subset of theta, theta_d, w_tip, w_tip_d, w3_tip)");
    mask |= 1u << k;
  }
  if (!(mask & LqgTheta)) throw std::invalid_argument("controller.lqg.outputs must include theta (the rigid mode is unobservable otherwise)");
  return mask;
}

namespace {
void require(bool ok, const char* key, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string(key) + " " + what);
}
}  // namespace

LqgDesign design_lqg(const Model& model, const SpatialOperator<double>& op, const LqgSettings& s, double T) {
  const int n = op.dofs();
  check_range(lqg_modes_range(n), s.modes);
  visit_ranges(s, CheckRange{});
  require((s.outputs & LqgTheta) && s.outputs < 32u, "controller.lqg.outputs", "must include theta");

  const LinearArm lin = linearize_at_rest(model, op);
  const ArmModes md = free_hub_modes(lin);
  const int r = 1 + s.modes, nm = 2 * r;
  LqgDesign d;
  d.r = r;
  d.T = T;
  d.delay = s.delay;
  d.g = model.gravity();
  d.omega = md.omega.head(r);
  d.Tq = md.Phi.leftCols(r);
  const Eigen::MatrixXd Phi_inv = md.Phi.fullPivLu().inverse();
  d.Tq_inv = Phi_inv.topRows(r);
  const Eigen::FullPivLU<Eigen::MatrixXd> Mlu(lin.Mm);
  const Eigen::VectorXd G = gravity_load(model, op);
  // reduced continuous model: eta'' = -Lambda eta + Tq_inv Mm^{-1} (Bq u - g cos(theta) G)
  Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(nm, nm), Bc = Eigen::MatrixXd::Zero(nm, 3);
  Ac.topRightCorner(r, r).setIdentity();
  Ac.bottomLeftCorner(r, r) = -(d.Tq_inv * Mlu.solve(lin.K) * d.Tq);  // = -diag(omega^2) up to round-off
  Ac.bottomRightCorner(r, r) = -(d.Tq_inv * Mlu.solve(lin.D) * d.Tq);  // modelled structural damping (0 by default)
  Bc.block(r, 0, r, 2) = d.Tq_inv * Mlu.solve(lin.Bq);
  Bc.block(r, 2, r, 1) = -(d.Tq_inv * Mlu.solve(G));
  // outputs on the reduced state: y = C [Tq eta; Tq eta']
  Eigen::MatrixXd Tz = Eigen::MatrixXd::Zero(2 * (n + 1), nm);
  Tz.topLeftCorner(n + 1, r) = d.Tq;
  Tz.bottomRightCorner(n + 1, r) = d.Tq;
  const Eigen::MatrixXd Cphys = lin.C * Tz;
  // the modelled anti-alias filters: their states follow [eta, eta'], driven by the physical
  // outputs; Cmeas reads a filtered channel from its filter (docs/lqg.md, "Anti-alias filters")
  Eigen::MatrixXd Cmeas = Cphys;
  d.nf = append_analog_filters(s.filter, Ac, Bc, Cmeas, &d.F_rest);
  const int nz = nm + d.nf;
  d.nz = nz;
  Eigen::MatrixXd Phi, Gam;
  zoh_discretize(Ac, Bc, T, Phi, Gam);
  d.Ad = Phi;
  d.Bd = Gam.leftCols(2);
  d.Bg = Gam.col(2);
  d.Cy = Eigen::MatrixXd::Zero(5, nz);
  d.Cy.leftCols(nm) = Cphys;
  std::vector<int> rows;
  for (int k = 0; k < 5; ++k)
    if (s.outputs & (1u << k)) rows.push_back(k);
  const double sg[] = {s.sigma_theta, s.sigma_theta_d, s.sigma_w_tip, s.sigma_w_tip_d, s.sigma_w3_tip};  // per output
  d.ny = static_cast<int>(rows.size());
  d.out_index.resize(d.ny, 1);
  d.Cm.resize(d.ny, nz);
  Eigen::VectorXd V(d.ny);
  for (int k = 0; k < d.ny; ++k) {
    d.out_index(k) = rows[static_cast<std::size_t>(k)];
    d.Cm.row(k) = Cmeas.row(rows[static_cast<std::size_t>(k)]);
    V(k) = sg[rows[static_cast<std::size_t>(k)]] * sg[rows[static_cast<std::size_t>(k)]];
  }
  // a reduced state z of the modes, completed with its filters at rest (f = F_rest y)
  auto with_filters_at_rest = [&](Eigen::VectorXd zm) {
    Eigen::VectorXd z = Eigen::VectorXd::Zero(nz);
    z.head(nm) = zm.head(nm);
    if (d.nf > 0) z.tail(d.nf) = d.F_rest * (Cphys * zm.head(nm));
    return z;
  };
  // reference states: theta = 1 and thd = 1 on the rigid mode
  Eigen::VectorXd e0 = Eigen::VectorXd::Zero(n + 1);
  e0(0) = 1;
  d.z_angle = Eigen::VectorXd::Zero(nm);
  d.z_angle.head(r) = d.Tq_inv * e0;
  d.z_angle = with_filters_at_rest(d.z_angle);
  d.z_rate = Eigen::VectorXd::Zero(nm);
  d.z_rate.tail(r) = d.Tq_inv * e0;
  d.z_rate = with_filters_at_rest(d.z_rate);
  // quasi-static feed-forward: with the hub accelerating at rdd (and gravity g cos(theta_r)), the
  // node rows give EI S w = e_N F_b - mu xi rdd - G_w g cos; F_b chosen so that w(l) = 0; the hub
  // row then gives tau = Mm_00 rdd + G_0 g cos - l F_b (docs/lqg.md).
  const Eigen::MatrixXd Ks = lin.K.block(1, 1, n, n);
  const Eigen::FullPivLU<Eigen::MatrixXd> Klu(Ks);
  Eigen::VectorXd eN = Eigen::VectorXd::Zero(n);
  eN(n - 1) = 1;
  const Eigen::VectorXd sN = Klu.solve(eN);
  auto quasi_static = [&](const Eigen::VectorXd& load_w, double load_hub, Eigen::VectorXd& z, Eigen::Vector2d& u) {
    const Eigen::VectorXd a = Klu.solve(load_w);
    const double F = a(n - 1) / sN(n - 1);
    const Eigen::VectorXd wq = F * sN - a;
    u << load_hub - model.length() * F, F;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n + 1);
    q.tail(n) = wq;
    z = Eigen::VectorXd::Zero(nm);
    z.head(r) = d.Tq_inv * q;
    z = with_filters_at_rest(z);
  };
  quasi_static(lin.Mm.block(1, 0, n, 1), lin.Mm(0, 0), d.zff_acc, d.uff_acc);
  quasi_static(G.tail(n), G(0), d.zff_grav, d.uff_grav);

  // augmented LQR problem X = [z; u_a; integrators], input du; continuous-time weights
  // integrated over the sample (Q T, R / T: r penalises the command rate du / T).
  std::vector<int> ints;
  if (s.q_int_theta > 0) ints.push_back(0);
  if (s.q_int_w_tip > 0) ints.push_back(2);
  d.ni = static_cast<int>(ints.size());
  for (int k = 0; k < d.ni; ++k) d.int_output[k] = ints[static_cast<std::size_t>(k)];
  const int nx = nz + 2 + d.ni;
  d.Ax = Eigen::MatrixXd::Zero(nx, nx);
  d.Bx = Eigen::MatrixXd::Zero(nx, 2);
  d.Ax.topLeftCorner(nz, nz) = d.Ad;
  d.Ax.block(0, nz, nz, 2) = d.Bd;
  d.Ax.block(nz, nz, 2, 2).setIdentity();
  for (int k = 0; k < d.ni; ++k) {
    d.Ax.block(nz + 2 + k, 0, 1, nz) = T * Cmeas.row(ints[static_cast<std::size_t>(k)]);  // step() integrates the measured value
    d.Ax(nz + 2 + k, nz + 2 + k) = 1;
  }
  if (s.delay == 0) d.Bx.topRows(nz) = d.Bd;
  d.Bx.block(nz, 0, 2, 2).setIdentity();
  d.Qx = Eigen::MatrixXd::Zero(nx, nx);
  const double qy[4] = {s.q_theta, s.q_theta_d, s.q_w_tip, s.q_w_tip_d};
  for (int k = 0; k < 4; ++k) d.Qx.topLeftCorner(nz, nz) += qy[k] * d.Cy.row(k).transpose() * d.Cy.row(k);
  for (int i = 1; i < r; ++i) {
    d.Qx(i, i) += 0.5 * s.q_energy * d.omega(i) * d.omega(i);
    d.Qx(r + i, r + i) += 0.5 * s.q_energy;
  }
  for (int k = 0; k < d.ni; ++k) d.Qx(nz + 2 + k, nz + 2 + k) = ints[static_cast<std::size_t>(k)] == 0 ? s.q_int_theta : s.q_int_w_tip;
  d.Qx *= T;
  d.Rx = Eigen::Vector2d(s.r_tau / T, s.r_F / T).asDiagonal();
  DareSolution lq;
  d.K = dlqr(d.Ax, d.Bx, d.Qx, d.Rx, Eigen::MatrixXd(), &lq);
  d.dare_residual = lq.residual;
  // Kalman filter: input disturbance held over a sample (std process_tau, process_F) plus a
  // small floor on every state so that the filter equation is well posed.
  Eigen::MatrixXd W = d.Bd * Eigen::Vector2d(s.process_tau * s.process_tau, s.process_F * s.process_F).asDiagonal() *
                      d.Bd.transpose();
  // (on the modes only: a filter's states are driven by the arm, and noise of their own would
  // let the filter explain the arm's outputs away)
  W.topLeftCorner(nm, nm) += 1e-9 * W.diagonal().maxCoeff() * Eigen::MatrixXd::Identity(nm, nm);
  W = 0.5 * (W + W.transpose());
  const KalmanGain kg = kalman_gain(d.Ad, d.Cm, W, V.asDiagonal());
  d.L = kg.L;
  d.kalman_residual = dare_residual(d.Ad.transpose(), d.Cm.transpose(), W, V.asDiagonal(), Eigen::MatrixXd(), kg.P).norm() /
                      std::max(1.0, kg.P.norm());
  return d;
}

}  // namespace flexarm
