// The model extensions of issue 9 (docs/model.md): distributed gravity, Kelvin-Voigt and air
// damping, geometric stiffening (with the Kane-Ryan-Banerjee spin-up), against conservation laws,
// analytic formulas and a second method.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "flexarm/beam/reduced_model.hpp"
#include "flexarm/beam/shapes.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/numerics/eigen_decomposition.hpp"
#include "flexarm/plant/plant.hpp"
#include "test_support.hpp"

using namespace flexarm;

namespace {
SimulationConfig arm(const char* method) {
  SimulationConfig cfg;
  set_config_value(cfg, "discretization.method", method);
  cfg.discretization.nodes = std::string(method) == "fd" ? 32 : 20;
  return cfg;
}

using test_support::tight;

// Integrates (t, P(t)) samples with the composite Simpson rule (uniform h, even count of intervals).
struct Simpson {
  double h, sum = 0;
  long k = 0;
  explicit Simpson(double h_) : h(h_) {}
  void add(double p, bool last) {
    sum += (k == 0 || last ? 1.0 : (k % 2 ? 4.0 : 2.0)) * p;
    ++k;
  }
  double value() const { return sum * h / 3.0; }
};

// Both inputs starting with zero value and rate (tau = 3 sin^2(7 t), F_b = 2 sin^2(11 t)): a step at
// t = 0 would excite the stiff, overdamped high modes, whose dissipation happens faster than the
// sampled quadrature of P_d can resolve.
struct SoftStartInputs : ContinuousFeedback {
  void inputs(double t, const Eigen::Ref<const Eigen::VectorXd>&, double& tau, double& F, double*, double*) override {
    tau = 3.0 * std::pow(std::sin(7.0 * t), 2);
    F = 2.0 * std::pow(std::sin(11.0 * t), 2);
  }
};

// Power of the extension terms that do work on their own: E(t1) - E(t0) = Int (P_in - P_d) dt.
struct BalanceResult {
  double dE, work, dissipated;
};
BalanceResult power_balance(Plant& plant, double h, int K) {
  const double E0 = plant.energy();
  Simpson in(h), diss(h);
  in.add(plant.input_power(), false);
  diss.add(plant.dissipation_power(), false);
  for (int k = 1; k <= K; ++k) {
    plant.advance(h);
    in.add(plant.input_power(), k == K);
    diss.add(plant.dissipation_power(), k == K);
  }
  return {plant.energy() - E0, in.value(), diss.value()};
}
}  // namespace

// --- 1. distributed gravity -------------------------------------------------------------------

// Free fall from rest with rho A g cos(theta) in (12): E = T + V (with g cos(theta) int rho A w)
// is conserved, as for the paper's model (Plant.EnergyConservedInFreeMotionWithGravity).
TEST(DistributedGravity, EnergyConservedInFreeFall) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg = arm(method);
    cfg.plant.distributed_gravity = true;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg), tight());
    const auto [max_dev, max_kin] = test_support::free_motion_energy_drift(plant, 500, 1e-3);
    std::printf("[%s] |E - E0|max = %.3e J, max kinetic %.3f J, ratio %.2e\n", method, max_dev, max_kin, max_dev / max_kin);
    EXPECT_GT(max_kin, 1.0);
    EXPECT_LE(max_dev, 1e-6 * max_kin) << method;
  }
}

// Static sag of the clamped beam (theta = 0, gravity perpendicular to the beam): the linear static
// solve of the discrete node equations against the cantilever formula
// w(l) = -(q l^4 / (8 EI) + M g l^3 / (3 EI)), q = rho A g. The quartic is in the Chebyshev basis
// (exact to round-off); FD converges at second order.
TEST(DistributedGravity, StaticSagMatchesTheCantileverFormula) {
  const Parameters p = [] {
    Parameters q;
    q.distributed_gravity = true;
    return q;
  }();
  const double l = p.length, EI = p.EI, q = p.rho_A * p.gravity;
  const double analytic = -(q * std::pow(l, 4) / (8 * EI) + p.tip_mass * p.gravity * std::pow(l, 3) / (3 * EI));
  auto sag = [&](const char* method, int nodes) {
    SimulationConfig cfg;
    cfg.plant = p;
    set_config_value(cfg, "discretization.method", method);
    cfg.discretization.nodes = nodes;
    const SpatialOperator<double> op = make_operator(cfg);
    BeamDynamics<double> beam(Model(p), op);
    const int n = op.dofs();
    // r_w(w) = A w + b at rest (thd = thdd = vd = 0): columns of A from unit deflections
    const Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd b(n), r(n);
    double rth = 0;
    beam.residual(0.0, 0.0, z, z, 0.0, z, {}, rth, b);
    Eigen::MatrixXd A(n, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd e = z;
      e(j) = 1;
      beam.residual(0.0, 0.0, e, z, 0.0, z, {}, rth, r);
      A.col(j) = r - b;
    }
    const Eigen::VectorXd w = A.fullPivLu().solve(-b);
    return w(n - 1);
  };
  const double cheb = sag("chebyshev", 20);
  std::printf("analytic %.12e, chebyshev %.12e (rel %.2e)\n", analytic, cheb, std::abs(cheb / analytic - 1));
  EXPECT_NEAR(cheb, analytic, 1e-8 * std::abs(analytic));
  double err_prev = 0;
  for (int nodes : {16, 32, 64}) {
    const double fd = sag("fd", nodes);
    const double err = std::abs(fd / analytic - 1);
    std::printf("fd N = %d: %.12e (rel %.2e)\n", nodes, fd, err);
    if (err_prev > 0) {
      EXPECT_NEAR(err_prev / err, 4.0, 0.4) << "second order";
    }
    err_prev = err;
  }
  EXPECT_LT(err_prev, 1e-3);
  // without the switch only the tip mass sags
  SimulationConfig off;
  const Model m0(off.plant);
  EXPECT_FALSE(m0.distributed_gravity());
}

// The same sag reached dynamically: hub held at theta = 0 (plant.hub prescribed, reference
// constant 0), Kelvin-Voigt damping lets the released beam settle onto the static deflection.
TEST(DistributedGravity, DampedBeamSettlesOntoTheStaticSag) {
  const SimulationConfig cfg = load_config_string(
      "plant: {distributed_gravity: true, kelvin_voigt: 0.01, hub: prescribed}\n"
      "controller: {type: none}\nobserver: {type: none}\nreference: {type: constant, value: 0}\n"
      "simulation: {t_end: 0.5}\nsampling: {period: 0.01}\n");
  double w_end = 0, theta_max = 0;
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
                    w_end = r.w_tip;
                    theta_max = std::max(theta_max, std::abs(r.theta));
                  }));
  const Parameters& p = cfg.plant;
  const double analytic = -(p.rho_A * p.gravity * std::pow(p.length, 4) / (8 * p.EI) +
                            p.tip_mass * p.gravity * std::pow(p.length, 3) / (3 * p.EI));
  std::printf("w(l, 0.5 s) = %.9e m, analytic %.9e m, rel %.2e; max |theta| = %.2e\n", w_end, analytic,
              std::abs(w_end / analytic - 1), theta_max);
  EXPECT_NEAR(w_end, analytic, 1e-5 * std::abs(analytic));
  EXPECT_LT(theta_max, 1e-9);  // the hub stays where it is held
}

// --- 2. Kelvin-Voigt and air damping ------------------------------------------------------------

// Both inputs driven, damping on: E(t1) - E(t0) = Int (tau thd + F_b (l thd + w_t(l)) - P_d) dt with
// the measured dissipation P_d = c_kv EI v^T S v + c_a sum q v^2.
TEST(BeamDamping, PowerBalanceWithTheMeasuredDissipation) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg = arm(method);
    cfg.plant.kelvin_voigt = 1e-3;  // zeta_1 = 3.6 %
    cfg.plant.air_damping = 20.0;
    cfg.plant.distributed_gravity = true;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg), tight(1e-10));
    SoftStartInputs law;
    plant.set_feedback(&law);
    const SpatialOperator<double>& op = plant.beam().op();
    plant.set_state(0.0, 0.1, 0.0, tip_load_shape(op, 0.005), Eigen::VectorXd::Zero(op.dofs()));  // released from a 5 mm bend
    const BalanceResult b = power_balance(plant, 2.5e-5, 8000);
    const double rhs = b.work - b.dissipated;
    std::printf("[%s] dE = %.9e J, work = %.9e J, dissipated = %.9e J, rel %.2e\n", method, b.dE, b.work, b.dissipated,
                std::abs(b.dE - rhs) / std::abs(b.work));
    // The residual is the Simpson rule on the sampled P_d (the released bend's fast, overdamped
    // content): 8.1e-6 |work| at h = 5e-5 s, 2.2e-6 at h = 2.5e-5 s (it falls with h; measured).
    EXPECT_GT(b.dissipated, 0.1 * std::abs(b.work));  // the damping really acts
    EXPECT_NEAR(b.dE, rhs, 5e-6 * std::abs(b.work)) << method;
    EXPECT_NEAR(b.dE, rhs, 2e-5 * b.dissipated) << method;  // the dissipation itself to 2e-5
  }
}

// Kelvin-Voigt damping is stiffness-proportional: with the hub held, every clamped mode decays
// with the damping ratio zeta_k = c_kv omega_k / 2. Measured on the first mode (released from
// the static tip-load shape) against the frequency from `modes`.
TEST(BeamDamping, KelvinVoigtGivesStiffnessProportionalModalDamping) {
  SimulationConfig cfg;
  cfg.plant.kelvin_voigt = 1e-4;
  cfg.plant.gravity = 0;
  const double omega1 = compute_modes(cfg, 1)[0].clamped;
  const double zeta = cfg.plant.kelvin_voigt * omega1 / 2;
  const Model model(cfg.plant);
  const SpatialOperator<double> op = make_operator(cfg);
  Plant plant(model, op, tight(1e-9));
  plant.set_prescribed_hub([](double, double& th, double& thd, double& thdd) { th = thd = thdd = 0; });
  // first clamped mode shape: eigenvector of M^-1 EI S
  Eigen::VectorXd mu = op.mass_weights * model.rho_A();
  mu(op.dofs() - 1) += model.tip_mass();
  const EigenDecomposition<double> es = eigen_decompose(Eigen::MatrixXd(mu.cwiseInverse().asDiagonal() * (model.EI() * op.stiffness)), true);
  int k1 = 0;
  for (int i = 0; i < op.dofs(); ++i)
    if (es.values(i).real() < es.values(k1).real()) k1 = i;
  Eigen::VectorXd phi = es.vectors.col(k1).real();
  phi *= 1e-3 / phi(op.dofs() - 1);
  plant.set_state(0.0, 0.0, 0.0, phi, Eigen::VectorXd::Zero(op.dofs()));
  // successive positive peaks of w(l): amplitude ratio exp(-zeta omega_1 T_d)
  const double T = 2 * M_PI / omega1, h = T / 400;
  std::vector<double> peaks;
  double w_prev2 = plant.w_tip(), w_prev = w_prev2;
  for (int k = 0; k < 400 * 6; ++k) {
    plant.advance(h);
    const double w = plant.w_tip();
    if (k > 1 && w_prev > w_prev2 && w_prev >= w && w_prev > 0) peaks.push_back(w_prev);
    w_prev2 = w_prev;
    w_prev = w;
  }
  ASSERT_GE(peaks.size(), 4u);
  const double delta = std::log(peaks[0] / peaks[3]) / 3;  // logarithmic decrement = 2 pi zeta / sqrt(1 - zeta^2)
  const double measured = delta / std::sqrt(4 * M_PI * M_PI + delta * delta);
  std::printf("omega_1 = %.4f rad/s, zeta expected %.6f, measured %.6f\n", omega1, zeta, measured);
  EXPECT_NEAR(measured, zeta, 0.02 * zeta);
}

// --- 3. geometric stiffening --------------------------------------------------------------------

// Free spin with stiffening (hub coupling included): E = T + V with the foreshortening term
// -thd^2 Phi of the kinetic energy is conserved.
TEST(GeometricStiffening, EnergyConservedInFreeSpin) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg = arm(method);
    cfg.plant.geometric_stiffening = true;
    cfg.plant.gravity = 0;
    const Model model(cfg.plant);
    const SpatialOperator<double> op = make_operator(cfg);
    Plant plant(model, op, tight(1e-10));
    const Eigen::VectorXd w0 = tip_load_shape(op, 0.01);
    plant.set_state(0.0, 0.0, 20.0, w0, Eigen::VectorXd::Zero(op.dofs()));
    plant.set_inputs({});
    const double E0 = plant.energy(), phi0 = plant.beam().foreshortening(plant.w());
    double max_dev = 0;
    for (int k = 0; k < 200; ++k) {
      plant.advance(1e-3);
      max_dev = std::max(max_dev, std::abs(plant.energy() - E0));
    }
    const double ts = 20.0 * 20.0 * phi0;  // size of the stiffening term in E
    std::printf("[%s] E0 = %.6f J, |E - E0|max = %.3e J, thd^2 Phi(0) = %.3e J\n", method, E0, max_dev, ts);
    EXPECT_GT(ts, 1e-3);
    EXPECT_LE(max_dev, 1e-6 * E0) << method;
    EXPECT_LE(max_dev, 1e-3 * ts) << method;  // small against the stiffening term itself
  }
}

// Prescribed spin-up: the power balance holds with the hub's work, E(t1) - E(t0) = Int tau_hub thd dt,
// tau_hub being the torque the hub equation takes (Plant::hub_torque()).
TEST(GeometricStiffening, PowerBalanceWithPrescribedHub) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg = arm(method);
    cfg.plant.geometric_stiffening = true;
    cfg.plant.distributed_gravity = true;
    const Model model(cfg.plant);
    Plant plant(model, make_operator(cfg), tight(1e-10));
    const Reference ref = Reference::spin_up(20.0, 0.2);
    plant.set_prescribed_hub([&](double t, double& th, double& thd, double& thdd) {
      const ReferenceSample r = ref.evaluate(t);
      th = r.r;
      thd = r.rd;
      thdd = r.rdd;
    });
    plant.set_state(0.0, 0.0, 0.0);
    plant.set_inputs({});
    const BalanceResult b = power_balance(plant, 1e-4, 2500);
    std::printf("[%s] dE = %.9e J, hub work = %.9e J, rel %.2e, thd(end) = %.3f\n", method, b.dE, b.work,
                std::abs(b.dE - b.work) / std::abs(b.work), plant.theta_d());
    EXPECT_NEAR(plant.theta_d(), 20.0, 1e-6);
    EXPECT_GT(b.work, 100.0);
    EXPECT_NEAR(b.dE, b.work, 1e-6 * std::abs(b.work)) << method;
  }
}

namespace {
// Kane, Ryan and Banerjee (1987): l = 10 m, rho A = 1.2 kg/m, EI = 14000 N m^2, no payload (a
// 1 g tip mass here: the time-domain plant needs M > 0), spin-up to Omega_s in T_s = 15 s.
SimulationConfig kane(double omega_s, bool stiffening, double t_end) {
  SimulationConfig c = load_config_string(
      "plant: {rho_A: 1.2, EI: 14000, length: 10, tip_mass: 0.001, hub_inertia: 1, gravity: 0, hub: prescribed}\n"
      "discretization: {method: chebyshev, nodes: 10}\n"
      "integrator: {rtol: 1.0e-7, atol: 1.0e-9}\n"
      "controller: {type: none}\nobserver: {type: none}\n"
      "reference: {type: spin_up, spin_time: 15}\nsampling: {period: 0.01}\n");
  c.reference.spin_rate = omega_s;
  c.plant.geometric_stiffening = stiffening;
  c.t_end = t_end;
  return c;
}
struct SpinUpResult {
  double min_w = 0, max_abs_w = 0, max_abs_w_late = 0;
  bool failed = false;
};
SpinUpResult spin_up(const SimulationConfig& c, double late_from) {
  SpinUpResult r;
  try {
    run_closed_loop(c, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& s, const Plant&) {
                      r.min_w = std::min(r.min_w, s.w_tip);
                      r.max_abs_w = std::max(r.max_abs_w, std::abs(s.w_tip));
                      if (s.t >= late_from) r.max_abs_w_late = std::max(r.max_abs_w_late, std::abs(s.w_tip));
                      if (std::abs(s.w_tip) > 20) throw std::runtime_error("diverged");  // twice the beam length
                    }));
  } catch (const std::exception&) {
    r.failed = true;
  }
  return r;
}
}  // namespace

// The benchmark: Omega_s = 4 rad/s is above the first bending frequency 1.875^2 sqrt(EI / (rho A l^4))
// = 3.80 rad/s. Without stiffening the "dynamic softening" of the paper's model makes the tip
// deflection diverge once the spin rate passes it; with stiffening it stays bounded and returns
// towards zero at constant spin.
TEST(GeometricStiffening, KaneSpinUpStaysBoundedOnlyWithStiffening) {
  const double omega1 = 1.875104 * 1.875104 * std::sqrt(14000 / (1.2 * 1e4));
  EXPECT_LT(omega1, 4.0);
  const SpinUpResult on = spin_up(kane(4.0, true, 20.0), 15.0);
  const SpinUpResult off = spin_up(kane(4.0, false, 20.0), 15.0);
  std::printf("omega_1 = %.4f rad/s; stiffening on: min w(l) = %.4f m, max |w(l)| after T_s = %.4f m; off: max |w(l)| = %.3f m%s\n",
              omega1, on.min_w, on.max_abs_w_late, off.max_abs_w, off.failed ? " (diverged)" : "");
  EXPECT_FALSE(on.failed);
  EXPECT_LT(on.max_abs_w, 0.5);
  EXPECT_LT(on.min_w, -0.01);  // the spin-up does bend the beam backwards
  EXPECT_TRUE(off.failed || off.max_abs_w > 5.0);
}

// The reduced form with the extension terms (what MPOC's internal model evaluates) equals the
// plant's accelerations on the plant's own state, as for the paper's terms.
TEST(ModelExtensions, ReducedFormEqualsPlantAccelerationsWithEveryExtension) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg = arm(method);
    cfg.plant.distributed_gravity = true;
    cfg.plant.kelvin_voigt = 1e-3;
    cfg.plant.air_damping = 2.0;
    cfg.plant.geometric_stiffening = true;
    const Model model(cfg.plant);
    const SpatialOperator<double> op = make_operator(cfg);
    BeamDynamics<double> beam(model, op);
    const int n = op.dofs();
    Eigen::VectorXd w(n), v(n), vd(n);
    for (int j = 0; j < n; ++j) {
      const double x = op.xi(j);
      w(j) = 0.01 * x * x + 0.003 * x * x * x;
      v(j) = -0.2 * x * x + 0.05 * x * x * x * x;
    }
    ArmInputs<double> u;
    u.tau = 3.0;
    u.F_b = -1.5;
    const double theta = 0.4, thd = 6.0;
    double thdd = 0;
    beam.accelerations(theta, thd, w, v, u, thdd, vd);
    const ReducedForm<double> rf = reduced_form(beam, theta, thd, w, v);
    const Eigen::Vector2d acc = rf.accelerations(u.tau, u.F_b);
    std::printf("[%s] thdd %.12e vs %.12e, w_tt(l) %.12e vs %.12e\n", method, thdd, acc(0), vd(n - 1), acc(1));
    EXPECT_NEAR(acc(0), thdd, 1e-9 * std::abs(thdd));
    EXPECT_NEAR(acc(1), vd(n - 1), 1e-9 * std::abs(vd(n - 1)));
  }
}

// Analytic Jacobian of the extension terms against central differences of the residual.
TEST(ModelExtensions, ResidualJacobianMatchesFiniteDifferences) {
  for (const char* method : {"chebyshev", "fd"}) {
    SimulationConfig cfg = arm(method);
    cfg.discretization.nodes = 8;
    cfg.plant.distributed_gravity = true;
    cfg.plant.kelvin_voigt = 1e-3;
    cfg.plant.air_damping = 2.0;
    cfg.plant.geometric_stiffening = true;
    const Model model(cfg.plant);
    BeamDynamics<double> beam(model, make_operator(cfg));
    const int n = beam.dofs();
    Eigen::VectorXd y(2 * n + 2), yp(2 * n + 2);
    for (int i = 0; i < 2 * n + 2; ++i) {
      y(i) = 0.01 * std::sin(1.3 * i + 0.2);
      yp(i) = 0.3 * std::cos(0.7 * i);
    }
    y(0) = 0.4;
    y(n + 1) = 5.0;
    const double cj = 1234.5;
    auto res = [&](const Eigen::VectorXd& yy, const Eigen::VectorXd& yyp) {
      Eigen::VectorXd r(n + 1), rw(n);
      double rth = 0;
      beam.residual(yy(0), yy(n + 1), yy.segment(1, n), yy.segment(n + 2, n), yyp(n + 1), yyp.segment(n + 2, n), {}, rth, rw);
      r(0) = rth;
      r.tail(n) = rw;
      return r;
    };
    Eigen::MatrixXd J(n + 1, 2 * n + 2);
    beam.residual_jacobian(y(0), y(n + 1), y.segment(1, n), y.segment(n + 2, n), yp(n + 1), yp.segment(n + 2, n), cj, J);
    Eigen::MatrixXd Jfd(n + 1, 2 * n + 2);
    for (int c = 0; c < 2 * n + 2; ++c) {
      const double h = 1e-6;
      Eigen::VectorXd a = y, b = y, ap = yp, bp = yp;
      a(c) += h;
      b(c) -= h;
      Jfd.col(c) = (res(a, yp) - res(b, yp)) / (2 * h);
      if (c >= n + 1) {  // rates: + cj d/dy'
        ap(c) += h;
        bp(c) -= h;
        Jfd.col(c) += cj * (res(y, ap) - res(y, bp)) / (2 * h);
      }
    }
    const double err = (J - Jfd).cwiseAbs().maxCoeff(), scale = Jfd.cwiseAbs().maxCoeff();
    std::printf("[%s] max |J - J_fd| = %.3e (scale %.3e)\n", method, err, scale);
    EXPECT_LE(err, 1e-6 * scale) << method;
  }
}

// --- 5. internal models -------------------------------------------------------------------------

// A plant with distributed gravity and damping, observed by the PDE observer with the paper's model
// (observer.internal_model: paper) and with the plant's (plant, or the same switches as own): the
// estimate error that the injection at the tip cannot remove (the sag along the beam) is there
// only with the mismatched model.
TEST(InternalModel, ObserverWithThePlantsExtensionsRemovesTheMismatch) {
  auto z_end = [](const std::string& which, const std::string& own) {
    const SimulationConfig cfg = load_config_string(
        "plant: {distributed_gravity: true, kelvin_voigt: 2.0e-3}\n"
        "reference: {type: constant, value: 0}\nsimulation: {t_end: 0.3}\n"
        "observer: {internal_model: " + which + "}\ninternal_model: {" + own + "}\n");
    double z = 0;
    run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>(
                             [&](const SampleRecord& r, const Plant&) { z = r.z_l2; }));
    return z;
  };
  const double paper = z_end("paper", ""), plant = z_end("plant", "");
  const double own = z_end("own", "distributed_gravity: true, kelvin_voigt: 2.0e-3");
  std::printf("||w - w_hat|| at 0.3 s: internal model paper %.3e, plant %.3e, own (= plant's) %.3e\n", paper, plant, own);
  EXPECT_GT(paper, 1e-5);
  EXPECT_LT(plant, 0.1 * paper);
  EXPECT_EQ(own, plant);
}

// Config: the new keys are read, defaults are off, and bad values name their key.
TEST(ModelExtensionsConfig, KeysDefaultsAndErrors) {
  const SimulationConfig d = load_config_string("");
  EXPECT_FALSE(d.plant.has_extensions());
  EXPECT_EQ(d.hub, HubMode::Free);
  EXPECT_EQ(d.observer.internal_model, InternalModel::Plant);
  EXPECT_EQ(d.controller_internal_model, InternalModel::Plant);
  EXPECT_EQ(d.sensors.delay, 0);
  const SimulationConfig c = load_config_string(
      "plant: {distributed_gravity: true, kelvin_voigt: 0.001, air_damping: 3, geometric_stiffening: true}\n"
      "sensors: {delay: 4, quantisation: {theta: 0.001, w3: 0.5}}\n"
      "actuators: {tau_rate_max: 100, F_rate_max: 10}\ncontroller: {pds: {continuous: false}}\n");
  EXPECT_TRUE(c.plant.distributed_gravity);
  EXPECT_EQ(c.plant.kelvin_voigt, 0.001);
  EXPECT_EQ(c.plant.air_damping, 3);
  EXPECT_TRUE(c.plant.geometric_stiffening);
  EXPECT_EQ(c.sensors.delay, 4);
  EXPECT_EQ(c.sensors.lsb_theta, 0.001);
  EXPECT_EQ(c.sensors.lsb_w3, 0.5);
  EXPECT_EQ(c.actuators.tau_rate_max, 100);
  const std::pair<const char*, const char*> bad[] = {
      {"plant: {kelvin_voigt: -1}\n", "plant.kelvin_voigt"},
      {"plant: {air_damping: -1}\n", "plant.air_damping"},
      {"plant: {hub: locked}\n", "plant.hub"},
      {"plant: {hub: prescribed}\n", "plant.hub"},  // needs controller.type none
      {"sensors: {delay: -1}\n", "sensors.delay"},
      {"sensors: {quantisation: {w_tip: -1}}\n", "sensors.quantisation.w_tip"},
      {"observer: {internal_model: exact}\n", "observer.internal_model"},
      {"controller: {internal_model: x}\n", "controller.internal_model"},
      {"internal_model: {kelvin_voigt: -2}\n", "internal_model.kelvin_voigt"},
      {"observer: {type: modal}\nplant: {distributed_gravity: true}\n", "observer.internal_model"},
      {"reference: {spin_time: 0}\n", "reference.spin_time"},
      {"loop: {mode: continuous}\ncontroller: {type: mpoc}\nsensors: {delay: 1}\n", "sensors.delay"},
  };
  for (const auto& [yaml, key] : bad) {
    try {
      (void)load_config_string(yaml);
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

// --- all switches off: the paper scenarios as before ---------------------------------------------

// Values of the last CSV row written by flexarm-sim built from main (721addc, before the
// extensions) for configs/paper/nominal.yaml (0.05 s) and configs/paper/pds.yaml (0.3 s) as they
// were then (spelled out here: the files may be edited). The byte-for-byte CSV comparison is in
// docs/model.md; here 1e-13 relative, so that another compiler's rounding does not fail the test
// while any model change would (an extension term switched on changes these numbers at the 1e-3
// level or more).
TEST(ModelExtensions, AllSwitchesOffReproducesThePaperScenarios) {
  struct Case {
    const char* yaml;
    double t_end, theta, theta_d, w_tip, w_tip_d, tau, F_b, energy;
  };
  const Case cases[] = {
      {"loop: {mode: continuous}\n"
       "controller: {type: mpoc, mpoc: {lambda_theta: 5, lambda_omega: 5, c_f: 0.05, c_delta1: 0.95, c_delta2: 0.9,"
       " zeta1: 0.05, zeta2: 0.05, regularization: saturation}}\n",
       // re-recorded 18 Dec 2026 (branch cmpoc-speed): the plant's Newton solver eliminates the
       // observer's rates (numerics/pair_elimination.hpp), which moves this run at the level of its
       // integration error (tau by 0.06 N m, F_b by 0.7 N, theta by 4e-9 rad; docs/performance.md);
       // main 721addc wrote 0.12762227527230718, 2.184985396347229, 0.07717692538856126,
       // -0.22944544478459439, -287.31263614364161, 3780.9910382116577, 75.922111331715115
       0.05, 0.12762227953237545, 2.1849825269698386, 0.077176919695905177, -0.22943626081713517, -287.36855499819831,
       3780.3252392097456, 75.9223016023696},
      // on IDA (the integrator of the recording; integrator.type auto would take the exponential plant)
      {"controller: {type: pds, pds: {kp: 50000, kd: 2000, ki: 0, kpw: 50000, kdw: 2000, ksw: 5, continuous: true}}\n"
       "integrator: {type: ida}\n", 0.3,
       0.40948689389356696, -1.3086326613813952, -9.7112906905491813e-05, 0.0029541180662998327, 13.68599000581705,
       -1.0571615066448334, 14.768870622539268},
  };
  for (const Case& c : cases) {
    SimulationConfig cfg = load_config_string(c.yaml);
    cfg.t_end = c.t_end;
    SampleRecord last;
    run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>(
                             [&](const SampleRecord& r, const Plant&) { last = r; }));
    const double got[7] = {last.theta, last.theta_d, last.w_tip, last.w_tip_d, last.tau, last.F_b, last.energy};
    const double want[7] = {c.theta, c.theta_d, c.w_tip, c.w_tip_d, c.tau, c.F_b, c.energy};
    for (int i = 0; i < 7; ++i) EXPECT_NEAR(got[i], want[i], 1e-13 * std::abs(want[i])) << c.yaml << " column " << i;
  }
}

// The example configurations load and validate (configs/examples/*.yaml).
TEST(ModelExtensionsConfig, ExampleConfigsAreValid) {
  for (const char* f : {"spin_up.yaml", "all_extensions.yaml"}) {
    const SimulationConfig c = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/examples/" + f, {});
    EXPECT_TRUE(c.plant.has_extensions()) << f;
  }
}

// The spin-up with stiffening in the plant, observed by the PDE observer (started from the true
// state, T = 10 ms): with the plant's model the estimate follows the 0.4 m deflection to a few mm;
// with the paper's model (no stiffening) the observer's own beam softens past omega_1 and its
// estimate runs away although the tip is measured.
TEST(InternalModel, ObserverNeedsStiffeningToFollowTheSpinUp) {
  auto max_tip_error = [](const char* which) {
    SimulationConfig c = kane(4.0, true, 20.0);
    c.observer.type = ObserverKind::Pde;
    set_config_value(c, "observer.internal_model", which);
    c.w_tip_hat0 = 0;
    double e = 0;
    run_closed_loop(c, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
                      e = std::max(e, std::abs(r.w_tip - r.w_tip_hat));
                    }));
    return e;
  };
  const double with = max_tip_error("plant"), without = max_tip_error("paper");
  std::printf("max |w(l) - w_hat(l)| over the spin-up: observer model plant %.3e m, paper %.3e m\n", with, without);
  EXPECT_LT(with, 5e-3);
  EXPECT_GT(without, 1.0);
}
