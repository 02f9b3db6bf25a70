#include "flexarm/loop/linear_analysis.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexarm/control/riccati.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/realtime_path.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"

namespace flexarm {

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
  const Eigen::VectorXcd ev = eigenvalues(Acl);
  return ev.real().maxCoeff();
}

double pds_sampled_spectral_radius(const LinearArm& lin, const PdsSettings& g, double T) {
  Eigen::MatrixXd Phi, Gamma;
  zoh_discretize(lin.A, lin.B, T, Phi, Gamma);
  const Eigen::MatrixXd Acl = Phi - Gamma * pds_output_gain(g) * lin.C;
  const Eigen::VectorXcd ev = eigenvalues(Acl);
  return ev.cwiseAbs().maxCoeff();
}

// ---- sampled-loop analysis (flexarm-sim analyze; docs/lqg.md) --------------------------------

LinearController lqg_linear_controller(const LqgDesign& d) {
  const int nz = d.nz, ni = d.ni, nc = nz + 2 + ni;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(d.ny, 5);
  for (int k = 0; k < d.ny; ++k) S(k, d.out_index(k)) = 1;
  Eigen::MatrixXd Sint = Eigen::MatrixXd::Zero(ni, 5);
  for (int k = 0; k < ni; ++k) Sint(k, d.int_output[k]) = 1;
  const Eigen::MatrixXd M = Eigen::MatrixXd::Identity(nz, nz) - d.L * d.Cm;
  const Eigen::MatrixXd Kz = d.K.leftCols(nz), Ku = d.K.middleCols(nz, 2), Ki = d.K.rightCols(ni);
  // u_new = Nz zp + Nu ua + Ni i + Ny y (LqgController::step without feed-forward)
  const Eigen::MatrixXd Nz = -Kz * M, Nu = Eigen::MatrixXd::Identity(2, 2) - Ku, Ni = -Ki, Ny = -Kz * d.L * S;
  LinearController c;
  c.Cc = Eigen::MatrixXd::Zero(2, nc);
  c.Dc = Eigen::MatrixXd::Zero(2, 5);
  if (d.delay == 1) {
    c.Cc.middleCols(nz, 2).setIdentity();
  } else {
    c.Cc << Nz, Nu, Ni;
    c.Dc = Ny;
  }
  c.Ac = Eigen::MatrixXd::Zero(nc, nc);
  c.Bc = Eigen::MatrixXd::Zero(nc, 5);
  // zp+ = Ad (M zp + L S y) + Bd u_out
  c.Ac.topRows(nz) = d.Bd * c.Cc;
  c.Ac.topLeftCorner(nz, nz) += d.Ad * M;
  c.Bc.topRows(nz) = d.Ad * d.L * S + d.Bd * c.Dc;
  c.Ac.middleRows(nz, 2) << Nz, Nu, Ni;
  c.Bc.middleRows(nz, 2) = Ny;
  if (ni) {
    c.Ac.bottomRightCorner(ni, ni).setIdentity();
    c.Bc.bottomRows(ni) = d.T * Sint;
  }
  return c;
}

LinearController pds_linear_controller(const PdsSettings& g, double T) {
  LinearController c;
  if (g.ki == 0) {  // no integrator: a state at z = 1 that nothing reads would read as a marginal loop
    c.Ac = c.Bc = c.Cc = Eigen::MatrixXd();
    c.Ac.resize(0, 0);
    c.Bc.resize(0, 5);
    c.Cc.resize(2, 0);
    c.Dc = -pds_output_gain(g);
    return c;
  }
  c.Ac = Eigen::MatrixXd::Identity(1, 1);
  c.Bc = Eigen::MatrixXd::Zero(1, 5);
  c.Bc(0, 0) = T;
  c.Cc = Eigen::MatrixXd::Zero(2, 1);
  c.Cc(0, 0) = -g.ki;
  c.Dc = -pds_output_gain(g);
  return c;
}

Eigen::MatrixXd sampled_closed_loop(const LinearArm& plant, const LinearController& c, double T, double delay,
                                    int sensor_delay) {
  if (!(delay >= 0) || sensor_delay < 0) throw std::invalid_argument("sampled_closed_loop: negative delay");
  const int np = static_cast<int>(plant.A.rows()), nc = static_cast<int>(c.Ac.rows());
  const int m = static_cast<int>(std::floor(delay / T + 1e-12));
  const double f = std::max(0.0, delay - m * T);
  const int nu = m + 1, ds = sensor_delay;
  const int dim = np + nc + 2 * nu + 5 * ds;
  const int oU = np + nc, oY = oU + 2 * nu;
  Eigen::MatrixXd Phi, Gam, PhiA, GamA, PhiB, GamB;
  zoh_discretize(plant.A, plant.B, T, Phi, Gam);
  zoh_discretize(plant.A, plant.B, T - f, PhiA, GamA);  // u_{k-m} over [kT + f, (k+1)T)
  Eigen::MatrixXd Gam1 = Eigen::MatrixXd::Zero(np, 2);
  if (f > 0) {
    zoh_discretize(plant.A, plant.B, f, PhiB, GamB);
    Gam1 = PhiA * GamB;                                 // u_{k-m-1} over [kT, kT + f)
  }
  // selection rows: raw y_k, the seen y, the command u_k, the delay-line entries
  Eigen::MatrixXd Ey = Eigen::MatrixXd::Zero(5, dim);
  Ey.leftCols(np) = plant.C;
  Eigen::MatrixXd Eys = ds == 0 ? Ey : Eigen::MatrixXd(Eigen::MatrixXd::Zero(5, dim));
  if (ds > 0) Eys.block(0, oY + 5 * (ds - 1), 5, 5).setIdentity();
  Eigen::MatrixXd Eu = c.Dc * Eys;
  Eu.block(0, np, 2, nc) += c.Cc;
  auto U = [&](int j) -> Eigen::MatrixXd {  // u_{k-j}
    if (j == 0) return Eu;
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(2, dim);
    E.block(0, oU + 2 * (j - 1), 2, 2).setIdentity();
    return E;
  };
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(dim, dim);
  A.topLeftCorner(np, np) = Phi;
  A.topRows(np) += GamA * U(m);
  if (f > 0) A.topRows(np) += Gam1 * U(m + 1);
  A.block(np, np, nc, nc) = c.Ac;
  A.middleRows(np, nc) += c.Bc * Eys;
  A.middleRows(oU, 2) = Eu;
  for (int j = 2; j <= nu; ++j) A.middleRows(oU + 2 * (j - 1), 2) = U(j - 1);
  if (ds > 0) {
    A.middleRows(oY, 5) = Ey;
    for (int j = 2; j <= ds; ++j) A.block(oY + 5 * (j - 1), oY + 5 * (j - 2), 5, 5).setIdentity();
  }
  return A;
}

// ---- finite-difference linearisation of the real-time path (docs/lqg.md) --------------------

namespace {
// one sample of the path from its linear state x and the five outputs y: the next state and the
// command. Throws std::runtime_error when the sample is not a smooth, fault-free one.
void path_sample(RealTimePath<Eigen::Dynamic>& path, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                 Eigen::VectorXd& x_next, Eigen::Vector2d& u) {
  path.set_linear_state(x);
  Measurement m;
  m.theta = y(0);
  m.theta_d = y(1);
  m.w_tip = y(2);
  m.w_tip_d = y(3);
  m.w3_tip = y(4);
  const auto c = path.command(0.0, m, ReferenceSample{});
  const ObserverStatus st = path.advance_observer(m, c.tau, c.F_b);
  if (c.fault != ControllerFault::Ok || c.saturated != 0 || st != ObserverStatus::Ok)
    throw std::runtime_error("linearize_realtime_path: a step from rest left the smooth region (controller fault " +
                             std::to_string(int(c.fault)) + ", saturated " + std::to_string(c.saturated) +
                             ", observer status " + std::to_string(int(st)) + ")");
  x_next = path.linear_state();
  u << c.tau, c.F_b;
}

// [x+; u] = [Ac Bc; Cc Dc] [x; y] about (x0, y = 0): one central difference per column, the step
// hs max(1, abs(x0_j)) for a state, hs for an output
Eigen::MatrixXd central_jacobian(RealTimePath<Eigen::Dynamic>& path, const Eigen::VectorXd& x0, double hs) {
  const int nx = static_cast<int>(x0.size());
  Eigen::MatrixXd J(nx + 2, nx + 5);
  Eigen::VectorXd xp(nx), xm(nx);
  Eigen::Vector2d up, um;
  for (int j = 0; j < nx + 5; ++j) {
    Eigen::VectorXd x = x0, y = Eigen::VectorXd::Zero(5);
    double& z = j < nx ? x(j) : y(j - nx);
    const double h = hs * (j < nx ? std::max(1.0, std::abs(x0(j))) : 1.0);
    z += h;
    path_sample(path, x, y, xp, up);
    z -= 2 * h;
    path_sample(path, x, y, xm, um);
    J.col(j) << (xp - xm) / (2 * h), (up - um) / (2 * h);
  }
  return J;
}
}  // namespace

LinearController linearize_realtime_path(const SimulationConfig& cfg_in, double step) {
  if (cfg_in.loop_mode != LoopMode::Sampled) throw std::invalid_argument("loop.mode: the linearisation needs a sampled loop");
  if (cfg_in.controller == ControllerKind::None || (cfg_in.controller == ControllerKind::Pds && cfg_in.pds.continuous))
    throw std::invalid_argument("controller.type: the linearisation needs a sampled feedback law (mpoc, lqg, sampled pds)");
  if (cfg_in.controller == ControllerKind::Mpoc && cfg_in.observer.type != ObserverKind::None &&
      !cfg_in.observer.settings.thdd_from_model)
    throw std::invalid_argument("observer.joint_acceleration: the linearisation from the five outputs needs 'model'");
  if (!(step > 0)) throw std::invalid_argument("linearize_realtime_path: step must be > 0");
  SimulationConfig cfg = cfg_in;
  cfg.plant.gravity = 0;  // rest is an equilibrium without gravity (as linearize_at_rest)
  cfg.theta0 = cfg.theta_d0 = cfg.w_tip_hat0 = 0;
  // the small-signal loop: the actuator limits are a nonlinearity that does not act about rest,
  // but a difference step of an estimate state can command beyond them (the MPOC cancels the
  // estimate's elastic moment), so they are left out of the linearised path
  cfg.actuators = ActuatorLimitSettings{};
  const SpatialOperator<double> op = make_operator(cfg);
  RealTimePath<Eigen::Dynamic> path = make_realtime_path(cfg, op);
  const Eigen::VectorXd x0 = path.linear_state();
  const int nx = static_cast<int>(x0.size());
  Eigen::VectorXd xn(nx);
  Eigen::Vector2d u0;
  path_sample(path, x0, Eigen::VectorXd::Zero(5), xn, u0);
  const double drift = std::max(nx ? (xn - x0).cwiseAbs().maxCoeff() : 0.0, u0.cwiseAbs().maxCoeff());
  if (!(drift <= 1e-12 * std::max(1.0, nx ? x0.cwiseAbs().maxCoeff() : 0.0)))
    throw std::runtime_error("linearize_realtime_path: rest is not an equilibrium of the real-time path (drift " +
                             std::to_string(drift) + ")");
  const Eigen::MatrixXd J = central_jacobian(path, x0, step);
  // a kink within the step (a switch of the law, a command limit) shows as a step dependence
  const double dev = (central_jacobian(path, x0, 10 * step) - J).norm() / std::max(J.norm(), 1e-300);
  if (!(dev <= 1e-4))
    throw std::runtime_error("linearize_realtime_path: the one-sample map is not smooth at rest on the scale of the step (" +
                             std::to_string(dev) + " relative change with a 10x larger step)");
  LinearController c;
  c.Ac = J.topLeftCorner(nx, nx);
  c.Bc = J.topRightCorner(nx, 5);
  c.Cc = J.bottomLeftCorner(2, nx);
  c.Dc = J.bottomRightCorner(2, 5);
  return c;
}

namespace {
// Diagonal balancing of Parlett and Reinsch (Numer. Math. 13, 1969; LAPACK xGEBAL without the
// permutations): D^-1 A D with D a diagonal of powers of 2 (exact in floating point) that makes
// the off-diagonal row and column norms of every index comparable. The eigenvalues are those of
// A; computed on the balanced matrix they keep their accuracy when the states have very different
// scales (the observer's accelerations against its deflections: without it the spectral radius of
// the 0.1-ms MPOC loop moved between 1.00005 and 1.28 with the difference step, docs/lqg.md).
Eigen::MatrixXd balanced(Eigen::MatrixXd A) {
  const double radix = 2, sqrdx = radix * radix;
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool done = true;
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      double c = A.col(i).cwiseAbs().sum() - std::abs(A(i, i)), r = A.row(i).cwiseAbs().sum() - std::abs(A(i, i));
      if (c == 0 || r == 0) continue;
      const double s = c + r;
      double f = 1;
      while (c < r / radix) f *= radix, c *= sqrdx;
      while (c > r * radix) f /= radix, c /= sqrdx;
      if ((c + r) / f < 0.95 * s) {
        done = false;
        A.row(i) /= f;
        A.col(i) *= f;
      }
    }
    if (done) break;
  }
  return A;
}
// the eigenvalues and the spectral radius of a closed loop, on its balanced form
Eigen::VectorXcd loop_eigenvalues(const Eigen::MatrixXd& A) { return eigenvalues(balanced(A)); }
double loop_spectral_radius(const Eigen::MatrixXd& A) { return A.size() ? loop_eigenvalues(A).cwiseAbs().maxCoeff() : 0.0; }
// the oscillating modes (Im z >= 0, f > 0) of the eigenvalues z of a loop sampled at T, by frequency
std::vector<ClosedLoopMode> closed_loop_modes(const Eigen::VectorXcd& ev, double T) {
  std::vector<ClosedLoopMode> modes;
  for (int k = 0; k < ev.size(); ++k) {
    if (ev(k).imag() < 0 || std::abs(ev(k)) < 1e-9) continue;
    const std::complex<double> s = std::log(ev(k)) / T;
    ClosedLoopMode md;
    md.freq_hz = std::abs(s) / (2 * 3.14159265358979);
    md.damping = -s.real() / std::abs(s);
    md.abs_z = std::abs(ev(k));
    if (md.freq_hz > 0) modes.push_back(md);
  }
  std::sort(modes.begin(), modes.end(), [](const ClosedLoopMode& x, const ClosedLoopMode& y) { return x.freq_hz < y.freq_hz; });
  return modes;
}
ClosedLoopMode largest_mode(const std::vector<ClosedLoopMode>& modes) {
  ClosedLoopMode worst;
  for (const ClosedLoopMode& md : modes)
    if (md.abs_z > worst.abs_z) worst = md;
  return worst;
}
// e-folding time of a spectral radius rho at period T (inf if rho <= 1)
double e_fold_time(double rho, double T) { return rho > 1 ? T / std::log(rho) : INFINITY; }
// the open-loop arm's oscillating free-hub modes (LoopAnalysis::arm_modes)
std::vector<LoopAnalysis::ArmMode> arm_modes_of(const LinearArm& lin) {
  const Eigen::VectorXcd ev = loop_eigenvalues(lin.A);
  const bool undamped = lin.D.size() == 0 || lin.D.cwiseAbs().maxCoeff() == 0;
  std::vector<LoopAnalysis::ArmMode> modes;
  for (int k = 0; k < ev.size(); ++k) {
    const double mag = std::abs(ev(k));
    if (!(ev(k).imag() > 1e-9 * std::max(1.0, mag))) continue;
    LoopAnalysis::ArmMode md;
    md.freq_hz = mag / (2 * 3.14159265358979);
    md.damping = undamped ? 0.0 : -ev(k).real() / mag;  // an undamped A: purely imaginary up to rounding
    modes.push_back(md);
  }
  std::sort(modes.begin(), modes.end(),
            [](const LoopAnalysis::ArmMode& x, const LoopAnalysis::ArmMode& y) { return x.freq_hz < y.freq_hz; });
  return modes;
}
// the index of the arm mode below the sampling rate fs = 1/T nearest to f [Hz], a mode above
// Nyquist by its alias fs - f_k (the modes above fs, the grid's highest, would alias anywhere); -1 if none
int nearest_arm_mode(const std::vector<LoopAnalysis::ArmMode>& modes, double f, double T) {
  int best = -1;
  double best_d = INFINITY;
  const double fs = 1.0 / T;
  for (std::size_t k = 0; k < modes.size(); ++k) {
    if (!(modes[k].freq_hz < fs)) continue;
    const double alias = modes[k].freq_hz > 0.5 * fs ? fs - modes[k].freq_hz : modes[k].freq_hz;
    const double d = std::abs(alias - f);
    if (d < best_d) best_d = d, best = static_cast<int>(k);
  }
  return best;
}
}  // namespace

namespace {
using cd = std::complex<double>;

// input disk margins (Seiler, Packard and Gahinet, "An introduction to disk margins", IEEE
// Control Systems 40(5), 2020; balanced sigma = 0): with L = -K(z) P(z) broken at the plant input
// and M = (I - L)(I + L)^{-1} = S - T, the simultaneous full-block margin is 2 / max_w sigma_max(M)
// (a lower bound of the diagonal, independent-channel one) and the loop-at-a-time margin of input
// i is 2 / max_w |M_ii| (the other loop closed). The multiloop margin of Seiler et al. (independent
// complex perturbations of both channels at once, Delta = diag(d1, d2)) is 2 / max_w mu(M), with
// mu for two scalar blocks equal to its D-scaled upper bound min_d sigma_max(D M D^-1),
// D = diag(d, 1) (exact for up to three blocks), found by golden section on log d.
// Logarithmic grid of 4000 frequencies up to Nyquist.
double mu_diag2(const Eigen::Matrix2cd& M) {
  auto sig = [&](double ld) {
    const double dd = std::exp(ld);
    Eigen::Matrix2cd X = M;
    X(0, 1) *= dd;
    X(1, 0) /= dd;
    return Eigen::JacobiSVD<Eigen::Matrix2cd>(X).singularValues()(0);
  };
  double a = -20, b = 20;
  const double gr = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = b - gr * (b - a), x2 = a + gr * (b - a), f1 = sig(x1), f2 = sig(x2);
  for (int it = 0; it < 80; ++it) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - gr * (b - a), f1 = sig(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + gr * (b - a), f2 = sig(x2);
    }
  }
  return std::min(f1, f2);
}
struct DiskMargins {
  double multi = 0, multi_hz = 0;
  double diag = 0, diag_hz = 0;
  double loop[2] = {0, 0}, loop_hz[2] = {0, 0};
};
DiskMargins input_disk_margins(const LinearArm& plant, const LinearController& c, double T, int ds) {
  Eigen::MatrixXd Phi, Gam;
  zoh_discretize(plant.A, plant.B, T, Phi, Gam);
  const int np = static_cast<int>(Phi.rows()), nc = static_cast<int>(c.Ac.rows());
  const Eigen::MatrixXcd Phic = Phi.cast<cd>(), Gamc = Gam.cast<cd>(), Cp = plant.C.cast<cd>();
  const Eigen::MatrixXcd Ac = c.Ac.cast<cd>(), Bc = c.Bc.cast<cd>(), Cc = c.Cc.cast<cd>(), Dc = c.Dc.cast<cd>();
  const int nw = 4000;
  const double wmin = 0.05, wmax = 3.14159265358979 / T;
  double worst = 0, worst_i[2] = {0, 0}, worst_d = 0;
  DiskMargins dm;
  for (int k = 0; k < nw; ++k) {
    const double w = wmin * std::pow(wmax / wmin, k / double(nw - 1));
    const cd z = std::exp(cd(0, w * T));
    const Eigen::MatrixXcd P =
        Cp * (z * Eigen::MatrixXcd::Identity(np, np) - Phic).partialPivLu().solve(Gamc) * std::pow(z, -double(ds));
    Eigen::MatrixXcd K = Dc;
    if (nc) K += Cc * (z * Eigen::MatrixXcd::Identity(nc, nc) - Ac).partialPivLu().solve(Bc);
    const Eigen::MatrixXcd L = -K * P, I = Eigen::MatrixXcd::Identity(2, 2);
    // M is 2 x 2 (two inputs): the fixed-size SVD that mu_diag2 uses, not a second, dynamic one
    const Eigen::Matrix2cd Mm = (I - L) * (I + L).inverse();
    const double s = Eigen::JacobiSVD<Eigen::Matrix2cd>(Mm).singularValues()(0);
    if (std::isfinite(s) && s > worst) {
      worst = s;
      dm.multi_hz = w / (2 * 3.14159265358979);
    }
    const double sd = mu_diag2(Mm);
    if (std::isfinite(sd) && sd > worst_d) {
      worst_d = sd;
      dm.diag_hz = w / (2 * 3.14159265358979);
    }
    for (int i = 0; i < 2; ++i) {
      const double si = std::abs(Mm(i, i));
      if (std::isfinite(si) && si > worst_i[i]) {
        worst_i[i] = si;
        dm.loop_hz[i] = w / (2 * 3.14159265358979);
      }
    }
  }
  dm.multi = worst > 0 ? 2.0 / worst : 0.0;
  dm.diag = worst_d > 0 ? 2.0 / worst_d : 0.0;
  for (int i = 0; i < 2; ++i) dm.loop[i] = worst_i[i] > 0 ? 2.0 / worst_i[i] : 0.0;
  return dm;
}

// cfg with the implicit MPOC's reaching floors raised so that both layer gains sit at
// layer_gain_max (LoopAnalysis::has_loaded); none for another controller, the explicit law, an
// unbounded layer gain, a zero layer or a reach_max below the floor that needs
std::optional<SimulationConfig> loaded_regime(const SimulationConfig& cfg) {
  if (cfg.controller != ControllerKind::Mpoc) return std::nullopt;
  const MpocSettings ms = mpoc_settings(cfg);
  const double g = ms.layer_gain_max;
  if (ms.discretization != MpocDiscretization::Implicit || g <= 0 || ms.zeta1 <= 0 || ms.zeta2 <= 0) return std::nullopt;
  // any floor with T K / zeta >= g gives g_i = g exactly; 2x keeps the step inside the layer
  const double k1 = 2 * g * ms.zeta1 / cfg.sampling_period, k2 = 2 * g * ms.zeta2 / cfg.sampling_period;
  if ((ms.reach_max1 > 0 && ms.reach_max1 < k1) || (ms.reach_max2 > 0 && ms.reach_max2 < k2)) return std::nullopt;
  SimulationConfig loaded = cfg;
  loaded.mpoc.settings.reach_min1 = std::max(ms.reach_min1, k1);
  loaded.mpoc.settings.reach_min2 = std::max(ms.reach_min2, k2);
  return loaded;
}

LinearController controller_of(const SimulationConfig& cfg, const Model& nominal, const SpatialOperator<double>& op,
                               ControllerLinearization how, int* design_modes) {
  if (design_modes) *design_modes = 0;
  if (cfg.controller == ControllerKind::Pds && cfg.pds.continuous)
    throw std::invalid_argument("controller.pds.continuous: analyze needs the sampled PDS (set it to false)");
  if (how == ControllerLinearization::FiniteDifference || cfg.controller == ControllerKind::Mpoc) {
    if (design_modes && cfg.controller == ControllerKind::Lqg)
      *design_modes = design_lqg(nominal, op, lqg_settings(cfg), cfg.sampling_period).r;
    return linearize_realtime_path(cfg);
  }
  if (cfg.controller == ControllerKind::Lqg) {
    const LqgDesign d = design_lqg(nominal, op, lqg_settings(cfg), cfg.sampling_period);
    if (design_modes) *design_modes = d.r;
    return lqg_linear_controller(d);
  }
  if (cfg.controller == ControllerKind::Pds) return pds_linear_controller(cfg.pds, cfg.sampling_period);
  // the kinds left here (the loop layer does not reach the loader's words)
  throw std::invalid_argument(std::string("controller.type: analyze supports 'mpoc', 'lqg' and the sampled 'pds' (got '") +
                              (cfg.controller == ControllerKind::None ? "none" : "external") + "')");
}
}  // namespace

LoopAnalysis analyze_sampled_loop(const SimulationConfig& cfg, double growth_tolerance_s, ControllerLinearization how) {
  if (cfg.loop_mode != LoopMode::Sampled) throw std::invalid_argument("loop.mode: analyze needs a sampled loop");
  const double T = cfg.sampling_period;
  const SpatialOperator<double> op = make_operator(cfg);
  // the controller's design model: the nominal (uncertainty.percent) with its internal-model switches
  const Model nominal(apply_internal_model(nominal_parameters(cfg), cfg, cfg.controller_internal_model));
  LoopAnalysis a;
  const LinearController c = controller_of(cfg, nominal, op, how, &a.design_modes);
  a.controller_states = static_cast<int>(c.Ac.rows());
  a.finite_difference = how == ControllerLinearization::FiniteDifference || cfg.controller == ControllerKind::Mpoc;
  const int ds = cfg.sensors.delay;
  // the plant the sampler sees: the arm behind the sensors' anti-alias filters (sensors.filter.*)
  auto sensed = [&](LinearArm l) {
    append_analog_filters(cfg.sensors.filter, l.A, l.B, l.C);
    return l;
  };
  auto plant_of = [&](const Parameters& p) { return sensed(linearize_at_rest(Model(p), op)); };
  const Parameters arm = arm_parameters(cfg);  // the simulated arm (uncertainty.arm.*)
  const LinearArm bare = linearize_at_rest(Model(arm), op);
  const LinearArm lin = sensed(bare);
  a.plant_modes = op.dofs() + 1;
  a.kelvin_voigt = arm.kelvin_voigt;
  a.air_damping = arm.air_damping;
  a.arm_modes = arm_modes_of(bare);
  for (int k = 0; k < kSensorChannels; ++k) a.filters[k] = cfg.sensors.filter[k];
  a.filter_states = static_cast<int>(lin.A.rows() - bare.A.rows());
  a.growth_tolerance_s = growth_tolerance_s;
  const double rho_max = growth_tolerance_s > 0 ? std::exp(T / growth_tolerance_s) : 1.0;
  auto rho = [&](const LinearArm& pl, double delay) {
    return loop_spectral_radius(sampled_closed_loop(pl, c, T, delay, ds)) / rho_max;  // < 1: stable by the criterion
  };
  const Eigen::VectorXcd ev = loop_eigenvalues(sampled_closed_loop(lin, c, T, 0.0, ds));
  a.spectral_radius = ev.cwiseAbs().maxCoeff();
  a.modes = closed_loop_modes(ev, T);
  a.worst_mode = largest_mode(a.modes);
  a.e_fold_s = e_fold_time(a.spectral_radius, T);
  if (!a.modes.empty()) a.worst_mode_arm_mode = nearest_arm_mode(a.arm_modes, a.worst_mode.freq_hz, T);
  // the implicit MPOC with both layer gains at their bound (LoopAnalysis::has_loaded)
  if (const std::optional<SimulationConfig> loaded = loaded_regime(cfg)) {
    const LinearController cl = controller_of(*loaded, nominal, op, how, nullptr);
    const Eigen::VectorXcd evl = loop_eigenvalues(sampled_closed_loop(lin, cl, T, 0.0, ds));
    a.has_loaded = true;
    a.loaded_spectral_radius = evl.cwiseAbs().maxCoeff();
    a.loaded_worst_mode = largest_mode(closed_loop_modes(evl, T));
    a.loaded_e_fold_s = e_fold_time(a.loaded_spectral_radius, T);
    a.loaded_arm_mode = nearest_arm_mode(a.arm_modes, a.loaded_worst_mode.freq_hz, T);
  }
  a.margins_defined = a.spectral_radius < 1;
  a.scans_defined = a.spectral_radius < rho_max;
  if (a.margins_defined) {
    const DiskMargins dm = input_disk_margins(lin, c, T, ds);
    a.disk_margin = dm.multi;
    a.disk_freq_hz = dm.multi_hz;
    a.multiloop_disk_margin = dm.diag;
    a.multiloop_disk_freq_hz = dm.diag_hz;
    for (int i = 0; i < 2; ++i) {
      a.loop_disk_margin[i] = dm.loop[i];
      a.loop_disk_freq_hz[i] = dm.loop_hz[i];
    }
    a.disk_arm_mode = nearest_arm_mode(a.arm_modes, a.multiloop_disk_freq_hz, T);
  }
  const double h = a.disk_margin / 2;
  a.disk_gain_low = h < 1 ? (1 - h) / (1 + h) : 0.0;
  a.disk_gain_high = h < 1 ? (1 + h) / (1 - h) : INFINITY;
  a.disk_phase_deg = 2 * std::atan(h) * 180 / 3.14159265358979;
  // extra input delay: scan in T/4 steps up to 20 T, then bisect the first crossing
  a.delay_cap = 20 * T;
  if (a.spectral_radius < rho_max) {
    double lo = 0, hi = -1;
    for (double dl = T / 4; dl <= a.delay_cap + 1e-15; dl += T / 4) {
      if (rho(lin, dl) >= 1) {
        hi = dl;
        break;
      }
      lo = dl;
    }
    if (hi > 0)
      for (int it = 0; it < 12; ++it) {
        const double mid = 0.5 * (lo + hi);
        (rho(lin, mid) < 1 ? lo : hi) = mid;
      }
    a.delay_margin = lo;
  }
  // parameter ranges: multiplicative steps of 5 % out to x0.1 and x10, then bisection
  const std::pair<const char*, double Parameters::*> params[] = {{"plant.tip_mass", &Parameters::tip_mass},
                                                                 {"plant.EI", &Parameters::EI},
                                                                 {"plant.rho_A", &Parameters::rho_A},
                                                                 {"plant.hub_inertia", &Parameters::hub_inertia}};
  for (const auto& [name, member_binding] : params) {
    // a named copy: C++17 does not let a lambda capture a structured binding (clang rejects it)
    double Parameters::*const member = member_binding;
    LoopAnalysis::Range r;
    r.parameter = name;
    r.scan_low = 0.1;
    r.scan_high = 10;
    auto stable_at = [&](double f) {
      Parameters p = arm;
      p.*member *= f;
      return rho(plant_of(p), 0.0) < 1;
    };
    if (!(a.spectral_radius < rho_max)) {
      a.ranges.push_back(r);
      continue;
    }
    for (int dir = -1; dir <= 1; dir += 2) {
      double good = 1, bad = -1;
      for (double f = std::pow(1.05, dir); dir > 0 ? f <= r.scan_high * 1.0001 : f >= r.scan_low * 0.9999; f *= std::pow(1.05, dir)) {
        if (!stable_at(f)) {
          bad = f;
          break;
        }
        good = f;
      }
      if (bad > 0)
        for (int it = 0; it < 8; ++it) {
          const double mid = std::sqrt(good * bad);
          (stable_at(mid) ? good : bad) = mid;
        }
      (dir < 0 ? r.low : r.high) = good;
    }
    a.ranges.push_back(r);
  }
  return a;
}

}  // namespace flexarm
