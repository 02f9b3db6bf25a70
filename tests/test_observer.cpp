// The PDE observer against the plant it estimates (the truth is known in simulation).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/pds.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "test_support.hpp"

using namespace flexarm;

namespace {

struct ObserverTrace {
  std::vector<double> t, z_l2, w_l2, V, coupling_bound;
};

Eigen::VectorXd tip_load_shape(const SpatialOperator<double>& op, double w_tip) { return flexarm::tip_load_shape(op, w_tip); }

// The PDS loop (continuous, paper gains and reference, started on the reference) with the
// observer sampling at T. The observer starts at t_start: at the true state, or at the faulty
// tip-load profile with w_hat(l) = w_tip_hat0.
ObserverTrace run_pds(double T, const ObserverSettings& os, double t_start, double duration, bool at_truth, double w_tip_hat0) {
  test_support::PdsRig rig;
  const Model& model = rig.model;
  const auto& op = rig.op;
  Plant& plant = rig.plant;
  if (t_start > 0) plant.advance(t_start);
  PdeObserver<double> obs(model, op);
  obs.configure(os, T);
  if (at_truth)
    obs.reset(plant.w(), plant.w_t());
  else
    obs.reset(tip_load_shape(op, w_tip_hat0), Eigen::VectorXd::Zero(op.dofs()));
  ObserverTrace tr;
  const long K = std::lround(duration / T);
  for (long k = 0; k <= K; ++k) {
    const ArmInputs<double> u = plant.current_inputs();
    const Measurement m = ExactSensor::measure(plant);
    const Eigen::VectorXd z = plant.w() - obs.w_hat(), zt = plant.w_t() - obs.v_hat();
    tr.t.push_back(plant.time());
    tr.z_l2.push_back(l2_norm(op, z));
    tr.w_l2.push_back(l2_norm(op, plant.w()));
    tr.V.push_back(observer_error_energy(plant.beam(), os.kp, plant.w(), plant.w_t(), obs.w_hat(), obs.v_hat()));
    // the only term of dV/dt that can be positive: thd^2 (rho A int z z_t + M z(l) z_t(l))
    tr.coupling_bound.push_back(m.theta_d * m.theta_d * std::abs(plant.beam().node_masses().dot(z.cwiseProduct(zt))));
    if (k == K) break;
    EXPECT_EQ(obs.step(m, u.tau, u.F_b), ObserverStatus::Ok);
    plant.advance(T);
  }
  return tr;
}

}  // namespace

TEST(PdeObserver, StartedAtTheTruthTracksThePlant) {
  // After the loop's start-up (0.5 s), 5 s of the nominal motion. The remaining error comes
  // from holding the measurements and inputs over the sample: it is first order in T.
  ObserverSettings os;
  double ratio_prev = 0;
  for (double T : {1e-3, 5e-4}) {
    const ObserverTrace tr = run_pds(T, os, 0.5, 5.0, true, 0.0);
    double zmax = 0, wmax = 0;
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      zmax = std::max(zmax, tr.z_l2[i]);
      wmax = std::max(wmax, tr.w_l2[i]);
    }
    std::printf("observer consistency (PDS loop, 5 s, T = %.1e s): max z_l2 = %.3e m, max |w|_L2 = %.3e m, ratio %.2e\n", T,
                zmax, wmax, zmax / wmax);
    EXPECT_GT(wmax, 1e-4);
    if (T == 5e-4) {
      EXPECT_LE(zmax, 1e-3 * wmax);
      EXPECT_NEAR(ratio_prev / (zmax / wmax), 2.0, 0.4);  // first order in T
    }
    ratio_prev = zmax / wmax;
  }
}

TEST(PdeObserver, ConvergesFromTheFaultyInitialEstimate) {
  // Section 5: the plant starts undeformed, the estimate at w_hat(l) = 0.10 m (tip-load shape).
  ObserverSettings os;
  const ObserverTrace tr = run_pds(1e-3, os, 0.0, 10.0, false, 0.10);
  const double z0 = tr.z_l2.front();
  double t_first = -1, t_last_above = 0, worst_late = 0;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    if (t_first < 0 && tr.z_l2[i] < 0.01 * z0) t_first = tr.t[i];
    if (tr.z_l2[i] >= 0.01 * z0) t_last_above = tr.t[i];
    if (tr.t[i] >= 1.0) worst_late = std::max(worst_late, tr.z_l2[i] / z0);
  }
  std::printf("observer convergence: z_l2(0) = %.4e m; below 1%% first at %.3f s, for good after %.3f s; max z/z0 on [1, 10] s = %.2e\n",
              z0, t_first, t_last_above, worst_late);
  EXPECT_GT(z0, 0.01);
  EXPECT_LE(t_last_above, 1.0);
  EXPECT_LT(worst_late, 0.01);
}

TEST(PdeObserver, ErrorEnergyDecreasesExceptThroughTheRotationCoupling) {
  // dV_ob/dt = thd^2 (rho A int z z_t + M z(l) z_t(l)) - M kd z_t(l)^2 + (sampling error):
  // V may grow only by the thd^2 coupling. Checked on the convergence phase, where V is far
  // above the floor set by holding the measurements over a sample. The theory's error
  // dynamics (27)-(28) assume the observer uses the true thdd (the xi thdd terms of (12) and
  // (22) cancel), so this is the `measured` joint-acceleration option with an exact sensor.
  ObserverSettings os;
  os.thdd_from_model = false;
  const ObserverTrace tr = run_pds(1e-3, os, 0.5, 0.3, false, 0.10);  // after the loop's start-up
  const double T = 1e-3;
  double worst = 0;
  int violations = 0;
  for (std::size_t i = 0; i + 1 < tr.t.size(); ++i) {
    const double allowed = T * std::max(tr.coupling_bound[i], tr.coupling_bound[i + 1]);
    const double excess = (tr.V[i + 1] - tr.V[i]) - allowed;
    if (tr.V[i] < 1e-6 * tr.V.front()) break;  // reached the floor
    worst = std::max(worst, excess / tr.V.front());
    if (excess > 1e-6 * tr.V.front()) ++violations;
  }
  std::printf("V_ob: V(0) = %.4e J, V(0.3 s) = %.4e J, worst unexplained increase per sample = %.2e V(0)\n", tr.V.front(),
              tr.V.back(), worst);
  EXPECT_LT(tr.V.back(), 1e-3 * tr.V.front());
  EXPECT_EQ(violations, 0);
}

TEST(PdeObserver, RejectsNonFiniteMeasurementsWithoutCorruptingTheState) {
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  PdeObserver<double> obs(model, op);
  obs.configure(ObserverSettings{}, 1e-3);
  const Eigen::VectorXd w0 = tip_load_shape(op, 0.01);
  obs.reset(w0, Eigen::VectorXd::Zero(op.dofs()));
  Measurement m;
  m.theta = 0.1;
  m.w_tip = std::nan("");
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::RejectedMeasurement);
  EXPECT_EQ((obs.w_hat() - w0).norm(), 0.0);
  m.w_tip = 0.0;
  EXPECT_EQ(obs.step(m, std::numeric_limits<double>::infinity(), 0.0), ObserverStatus::RejectedMeasurement);
  EXPECT_EQ((obs.w_hat() - w0).norm(), 0.0);
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::Ok);
  EXPECT_TRUE(obs.w_hat().allFinite());
  ObserverSettings measured;
  measured.thdd_from_model = false;  // needs theta_dd in the measurement
  obs.configure(measured, 1e-3);
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::RejectedMeasurement);
  m.theta_dd = 0.0;
  EXPECT_EQ(obs.step(m, 0.0, 0.0), ObserverStatus::Ok);
  EXPECT_THROW(obs.configure(ObserverSettings{-1.0}, 1e-3), std::invalid_argument);
  EXPECT_THROW(obs.configure(ObserverSettings{}, 0.0), std::invalid_argument);
  static_assert(noexcept(obs.step(m, 0.0, 0.0)), "step() must be noexcept");
}

TEST(PdeObserver, ContinuousRightHandSideIsThePlantsBeamEquation) {
  // rhs() with zero injection error equals the plant's accelerations (same BeamDynamics).
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  PdeObserver<double> obs(model, op);
  obs.configure(ObserverSettings{}, 1e-3);
  BeamDynamics<double> beam(model, op);
  Eigen::VectorXd w = tip_load_shape(op, 0.02), v = 0.3 * tip_load_shape(op, 1.0), vd1(op.dofs()), vd2(op.dofs());
  Measurement m;
  m.theta = 0.4;
  m.theta_d = 1.2;
  m.w_tip = w(op.dofs() - 1);
  m.w_tip_d = v(op.dofs() - 1);
  const double thdd1 = obs.rhs(m, 5.0, -2.0, w, v, vd1);
  ArmInputs<double> u;
  u.tau = 5.0;
  u.F_b = -2.0;
  double thdd2 = 0;
  beam.accelerations(0.4, 1.2, w, v, u, thdd2, vd2);
  EXPECT_NEAR(thdd1, thdd2, 1e-12 * std::abs(thdd2));
  EXPECT_LE((vd1 - vd2).cwiseAbs().maxCoeff(), 1e-12 * vd2.cwiseAbs().maxCoeff());
}

TEST(PdeObserver, NoisySensorsKeepTheEstimateBoundedOverTwentySeconds) {
  // Section 5's noise model on every measured channel: q_hat = (0.95 + 0.1 N(0,1)) q. The
  // observer alone: the arm driven open loop by a known multisine (a closed loop would feed the
  // noise back into the plant's inputs: the continuous PDS sees the noise too).
  SimulationConfig cfg;
  cfg.controller = ControllerKind::None;
  cfg.inputs.type = InputsType::Multisine;
  cfg.inputs.multisine.amplitude_tau = 2.0;
  cfg.inputs.multisine.amplitude_F_b = 0.5;
  cfg.t_end = 20.0;
  cfg.output_every = 10;
  cfg.sensors.type = SensorType::Noisy;
  cfg.sensors.seed = 7;
  double max_z_late = 0, max_hat = 0;
  bool finite = true;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
    finite = finite && std::isfinite(r.w_tip_hat) && std::isfinite(r.z_l2) && r.observer_status == 0;
    if (r.t > 1.0) max_z_late = std::max(max_z_late, r.z_l2);
    max_hat = std::max(max_hat, std::abs(r.w_tip_hat));
  });
  std::printf("noisy sensors, 20 s: max z_l2 on [1, 20] s = %.3e m, max |w_hat(l)| = %.3e m\n", max_z_late, max_hat);
  EXPECT_TRUE(finite);
  EXPECT_LT(max_z_late, 2e-4);
  EXPECT_LE(max_hat, 0.1 + 1e-12);  // never beyond the faulty initial value
}

TEST(PdeObserver, SameSeedSameRun) {
  SimulationConfig cfg;
  cfg.t_end = 0.3;
  cfg.sensors.type = SensorType::Noisy;
  std::vector<double> a, b, c;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) { a.push_back(r.w_tip_hat); });
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) { b.push_back(r.w_tip_hat); });
  cfg.sensors.seed = 2;
  run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) { c.push_back(r.w_tip_hat); });
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(PdeObserver, PaperInjectionVariantAgainstThePdInjection) {
  // Our reading of (31)-(32) (docs/observer.md). With the default boundary layer (0.1 m/s) it
  // converges like the PD injection; with a sharp one (1e-3 m/s) its 1/z_t(l) term (gain
  // delta alpha beta s1 ~ 1e3) destabilises the estimate: both are measured here and reported.
  auto last_above = [](const std::string& injection, double eps, double* worst) {
    SimulationConfig cfg;
    cfg.t_end = 3.0;
    cfg.theta0 = cfg.reference.amplitude;
    set_config_value(cfg, "observer.injection", injection);
    cfg.observer.settings.epsilon = eps;
    double z0 = -1, t_last = 0;
    *worst = 0;
    run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
      if (z0 < 0) z0 = r.z_l2;
      if (!(r.z_l2 < 0.01 * z0)) t_last = r.t;
      if (r.t >= 1.0) *worst = std::max(*worst, r.z_l2 / z0);
    });
    return t_last;
  };
  double w_pd = 0, w_paper = 0, w_sharp = 0;
  const double t_pd = last_above("pd", 0.1, &w_pd);
  const double t_paper = last_above("paper", 0.1, &w_paper);
  const double t_sharp = last_above("paper", 1e-3, &w_sharp);
  std::printf("injection pd: 1%% for good after %.3f s (max z/z0 on [1,3] s %.2e); paper eps=0.1: %.3f s (%.2e); paper eps=1e-3: %.3f s (%.2e)\n",
              t_pd, w_pd, t_paper, w_paper, t_sharp, w_sharp);
  EXPECT_LE(t_pd, 1.0);
  EXPECT_LE(t_paper, 1.0);
  EXPECT_LT(w_paper, 0.01);
  EXPECT_GT(w_sharp, 1.0);  // the sharp boundary layer does not converge
}

TEST(PdeObserver, ModalVariantRunsInTheLoopNextToThePdeObserver) {
  // observer.type: modal (Remark 7) through the config and the loop; both converge from the
  // faulty estimate, the modal one with 4 modes to the same floor (docs/observer-modal.md).
  auto final_error = [](const std::string& type) {
    SimulationConfig cfg;
    cfg.t_end = 2.0;
    set_config_value(cfg, "observer.type", type);
    double z0 = -1, zend = 0;
    run_closed_loop(cfg, [&](const SampleRecord& r, const Plant&) {
      if (z0 < 0) z0 = r.z_l2;
      zend = r.z_l2;
    });
    return zend / z0;
  };
  const double pde = final_error("pde"), modal = final_error("modal");
  std::printf("loop, 2 s: z_l2(end)/z_l2(0): pde %.2e, modal (4 modes) %.2e\n", pde, modal);
  EXPECT_LT(pde, 1e-3);
  EXPECT_LT(modal, 1e-3);
}

TEST(PdeObserver, SubstepsEqualStepsOfTheSubstepLength) {
  // observer.substeps = k over T must be k steps of T/k with the same held measurement.
  SimulationConfig cfg;
  const Model model(cfg.plant);
  const auto op = make_operator(cfg);
  ObserverSettings s2;
  s2.substeps = 2;
  PdeObserver<double> a(model, op), b(model, op);
  a.configure(s2, 1e-3);
  b.configure(ObserverSettings{}, 5e-4);
  const Eigen::VectorXd w0 = tip_load_shape(op, 0.05), v0 = Eigen::VectorXd::Zero(op.dofs());
  a.reset(w0, v0);
  b.reset(w0, v0);
  Measurement m;
  m.theta = 0.2;
  m.theta_d = 0.5;
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(a.step(m, 3.0, 1.0), ObserverStatus::Ok);
    ASSERT_EQ(b.step(m, 3.0, 1.0), ObserverStatus::Ok);
    ASSERT_EQ(b.step(m, 3.0, 1.0), ObserverStatus::Ok);
  }
  EXPECT_LE((a.w_hat() - b.w_hat()).cwiseAbs().maxCoeff(), 1e-12);
}
