// The fast plant paths (issue 16, docs/fast-plant.md): the fixed-step generalised-alpha
// integrator (integrator.type: generalized_alpha) and the modal plant (plant.model: modal),
// each against the independent reference IDA at rtol 1e-10 on the same scenario, sampled at the
// 1 ms samples: observed order of convergence, the published error bounds, energy conservation.
// Short horizons here (tens of ms); the 1 s / 0.5 s figures of the issue are measured by
// flexarm-bench-sim --accuracy (docs/performance.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/metrics.hpp"
#include "test_support.hpp"

using namespace flexarm;

namespace {

using test_support::open_loop;

SimulationConfig ida_reference_of(const SimulationConfig& c) { return test_support::ida_reference(c); }

SimulationConfig ga(SimulationConfig c, double step, double rho_inf) {
  c.integrator.type = IntegratorType::GeneralizedAlpha;
  c.integrator.step = step;
  c.integrator.rho_inf = rho_inf;
  return c;
}

}  // namespace

// Free fall under gravity, 50 ms: generalised-alpha converges to IDA with order 2 once the step
// resolves the hub's rattle against the beam root (454-4844 rad/s, docs/fast-plant.md), and
// stays within the published bounds (measured: 1.08e-6 rad at 10 us, 2.7e-7 at 5 us).
TEST(FastPlant, GeneralizedAlphaIsSecondOrderInFreeFall) {
  const SimulationConfig base = open_loop(0, 0, 0.05);
  const auto ref = record_run(ida_reference_of(base));
  const TrajectoryError e1 = trajectory_error(record_run(ga(base, 1e-5, 0.5)), ref);
  const TrajectoryError e2 = trajectory_error(record_run(ga(base, 5e-6, 0.5)), ref);
  test_support::print_error("free fall, h = 10 us", e1);
  test_support::print_error("free fall, h = 5 us", e2);
  ASSERT_EQ(e1.samples, 51);
  const double order_theta = std::log2(e1.theta / e2.theta), order_w = std::log2(e1.w_tip / e2.w_tip);
  std::printf("observed order: theta %.2f, w(l) %.2f\n", order_theta, order_w);
  EXPECT_GT(order_theta, 1.7);
  EXPECT_LT(order_theta, 2.4);
  EXPECT_GT(order_w, 1.7);
  EXPECT_LT(order_w, 2.4);
  EXPECT_LT(e1.theta, 2e-6);
  EXPECT_LT(e2.theta, 5e-7);
  EXPECT_LT(e2.w_tip, 1e-3 * e2.w_tip_peak);
}

// The driven arm (tau = 40 N m, F_b = 5 N from rest), 50 ms, at the same steps.
TEST(FastPlant, GeneralizedAlphaDrivenArmAgainstIda) {
  const SimulationConfig base = open_loop(40, 5, 0.05);
  const auto ref = record_run(ida_reference_of(base));
  const TrajectoryError e1 = trajectory_error(record_run(ga(base, 1e-5, 1.0)), ref);
  const TrajectoryError e2 = trajectory_error(record_run(ga(base, 5e-6, 1.0)), ref);
  test_support::print_error("driven, h = 10 us", e1);
  test_support::print_error("driven, h = 5 us", e2);
  const double order = std::log2(e1.theta / e2.theta);
  std::printf("observed order: theta %.2f\n", order);
  EXPECT_GT(order, 1.7);
  EXPECT_LT(order, 2.6);
  EXPECT_LT(e2.theta, 1e-6);
  EXPECT_LT(e2.w_tip, 1e-3 * e2.w_tip_peak);
  EXPECT_EQ(e2.tau, 0.0);  // the held inputs are the same
}

// The paper's PDS loop (continuous PDS: the law evaluated at the generalised-alpha stage, its
// gradient in the Newton matrix), from theta = 0 with the 31 kN m start-up kick, 50 ms.
TEST(FastPlant, GeneralizedAlphaContinuousPdsAgainstIda) {
  SimulationConfig base;
  base.observer.type = ObserverKind::None;
  base.t_end = 0.05;
  const auto ref = record_run(ida_reference_of(base));
  const TrajectoryError e1 = trajectory_error(record_run(ga(base, 1e-5, 0.8)), ref);
  const TrajectoryError e2 = trajectory_error(record_run(ga(base, 5e-6, 0.8)), ref);
  test_support::print_error("PDS loop, h = 10 us", e1);
  test_support::print_error("PDS loop, h = 5 us", e2);
  // measured: order 1.0 in theta, 1.6 in w(l) between 10 and 5 us: the hub's derivative pole
  // -kd / I_h = -2e5 1/s is not resolved (h lambda = 1-2), generalised-alpha's order reduction on
  // a stiff decaying mode; the errors still fall with h
  const double order = std::log2(e1.theta / e2.theta), order_w = std::log2(e1.w_tip / e2.w_tip);
  std::printf("observed order: theta %.2f, w(l) %.2f\n", order, order_w);
  EXPECT_GT(order, 0.8);
  EXPECT_GT(order_w, 1.3);
  EXPECT_LT(e1.theta, 5e-6);
  EXPECT_LT(e2.theta, 2e-6);
  EXPECT_LT(e2.w_tip, 1e-3 * e2.w_tip_peak);
  EXPECT_LT(e2.tau, 2e-3 * e2.tau_peak);
}

// A sampled loop (the sampled PDS on the hub only, kp = 200, kd = 5, tip gains 0, so that the
// zero-order hold at T = 1 ms is stable; the paper's gains need T of a few us,
// docs/pds-sampling.md): the held inputs restart the generalised-alpha history at every sample.
TEST(FastPlant, GeneralizedAlphaSampledLoopAgainstIda) {
  const SimulationConfig base = test_support::sampled_hub_pds(0.05);
  const auto ref = record_run(ida_reference_of(base));
  const TrajectoryError e1 = trajectory_error(record_run(ga(base, 1e-5, 0.8)), ref);
  const TrajectoryError e2 = trajectory_error(record_run(ga(base, 5e-6, 0.8)), ref);
  test_support::print_error("sampled PDS, h = 10 us", e1);
  test_support::print_error("sampled PDS, h = 5 us", e2);
  const double order = std::log2(e1.theta / e2.theta);
  std::printf("observed order: theta %.2f\n", order);
  EXPECT_GT(order, 1.5);
  EXPECT_LT(e2.theta, 4e-6);
  EXPECT_LT(e2.w_tip, 1e-3 * e2.w_tip_peak);
  EXPECT_LT(e2.tau, 1e-3 * e2.tau_peak);
}

// Free motion under gravity conserves E = T + V. rho_inf = 1 (no numerical dissipation): the
// drift is a small fraction of the kinetic energy; rho_inf < 1 only removes energy.
TEST(FastPlant, GeneralizedAlphaEnergyInFreeMotion) {
  SimulationConfig c = ga(open_loop(0, 0, 0.1), 1e-5, 1.0);
  const Model model(c.plant);
  const auto op = make_operator(c);
  Plant conservative(model, op, c.integrator);
  const test_support::EnergyDrift d1 = test_support::free_motion_energy_drift(conservative, 100, 1e-3);
  c.integrator.rho_inf = 0.5;
  Plant damped(model, op, c.integrator);
  damped.set_state(0.0, 0.0, 0.0);
  damped.set_inputs({});
  const double E0 = damped.energy();
  double rise = 0;
  for (int k = 0; k < 100; ++k) {
    damped.advance(1e-3);
    rise = std::max(rise, damped.energy() - E0);
  }
  std::printf("energy drift rho_inf 1: %.3e J (max kinetic %.3e J); rho_inf 0.5: largest rise %.3e J, final loss %.3e J\n",
              d1.max_dev, d1.max_kin, rise, E0 - damped.energy());
  EXPECT_GT(d1.max_kin, 1e-3);
  EXPECT_LT(d1.max_dev, 1e-3 * d1.max_kin);
  EXPECT_LT(rise, 1e-3 * d1.max_kin);
}

// The extension terms go through the same residual and Jacobian: damping, stiffening and
// distributed gravity switched on, and the prescribed hub (a spin-up), against IDA.
TEST(FastPlant, GeneralizedAlphaWithExtensionsAndPrescribedHub) {
  SimulationConfig ext = open_loop(40, 5, 0.03);
  ext.plant.kelvin_voigt = 2e-4;
  ext.plant.air_damping = 0.5;
  ext.plant.distributed_gravity = true;
  ext.plant.geometric_stiffening = true;
  const TrajectoryError e = trajectory_error(record_run(ga(ext, 5e-6, 1.0)), record_run(ida_reference_of(ext)));
  test_support::print_error("all extensions, h = 5 us", e);
  EXPECT_LT(e.theta, 1e-6);
  EXPECT_LT(e.w_tip, 1e-3 * e.w_tip_peak);

  SimulationConfig spin = test_support::spin_up(0.05);
  const TrajectoryError s = trajectory_error(record_run(ga(spin, 5e-6, 1.0)), record_run(ida_reference_of(spin)));
  test_support::print_error("prescribed spin-up, h = 5 us", s);
  EXPECT_LT(s.theta, 1e-8);  // theta follows the prescribed motion
  EXPECT_LT(s.w_tip, 1e-3 * s.w_tip_peak);
  EXPECT_LT(s.tau, 1e-3 * s.tau_peak);  // the hub torque (an output)
}

// The modal plant: with every mode (m = N) it is the full model in other coordinates; with
// fewer modes the truncation error against the full model (both IDA, rtol 1e-10) falls as m grows.
TEST(FastPlant, ModalPlantTruncationAgainstTheFullModel) {
  const SimulationConfig base = open_loop(40, 5, 0.03);
  const auto full = record_run(ida_reference_of(base));
  double last = 1e9;
  for (int m : {2, 4, 8}) {
    SimulationConfig c = ida_reference_of(base);
    c.integrator.model = PlantModel::Modal;
    c.integrator.modes = m;
    const TrajectoryError e = trajectory_error(record_run(c), full);
    char what[64];
    std::snprintf(what, sizeof what, "modal m = %d (IDA)", m);
    test_support::print_error(what, e);
    EXPECT_LT(e.w_tip, last) << m;
    last = e.w_tip;
  }
  // m = N with generalised-alpha against the full model with the same steps: the same scheme in
  // other coordinates, equal up to the Newton tolerance and round-off
  SimulationConfig g = ga(base, 1e-5, 0.8), gm = g;
  gm.integrator.model = PlantModel::Modal;
  gm.integrator.modes = base.discretization.nodes;
  const TrajectoryError e = trajectory_error(record_run(gm), record_run(g));
  test_support::print_error("modal m = N vs full (GA, 10 us)", e);
  EXPECT_LT(e.theta, 1e-9);
  EXPECT_LT(e.w_tip, 1e-9);
}

// Bad settings: a clear message naming the key.
TEST(FastPlantConfig, RejectsBadSettingsNamingTheKey) {
  const std::pair<const char*, const char*> bad[] = {
      {"integrator: {type: newmark}\n", "integrator.type"},
      {"integrator: {type: generalized_alpha, step: 3.0e-4}\n", "integrator.step"},
      {"integrator: {type: generalized_alpha, step: 0}\n", "integrator.step"},
      {"integrator: {type: generalized_alpha, rho_inf: 1.5}\n", "integrator.rho_inf"},
      {"integrator: {type: generalized_alpha}\nloop: {mode: continuous}\ncontroller: {type: mpoc}\n", "integrator.type"},
      {"integrator: {type: generalized_alpha}\ncontroller: {pds: {ki: 10}}\n", "integrator.type"},
      {"plant: {model: reduced}\n", "plant.model"},
      {"plant: {model: modal, modes: 0}\n", "plant.modes"},
      {"plant: {model: modal, modes: 21}\n", "plant.modes"},
  };
  for (const auto& [yaml, key] : bad) {
    try {
      (void)load_config_string(yaml);
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  // accepted: a divisor of the period, the modal plant with either integrator
  EXPECT_NO_THROW(load_config_string("integrator: {type: generalized_alpha, step: 2.5e-4}\n"));
  EXPECT_NO_THROW(load_config_string("integrator: {type: generalized_alpha}\nplant: {model: modal, modes: 4}\n"));
  EXPECT_NO_THROW(load_config_string("plant: {model: modal, modes: 20}\n"));
  // the plant itself refuses a law with its own states under generalised-alpha
  SimulationConfig c;
  c.integrator.type = IntegratorType::GeneralizedAlpha;
  c.pds.ki = 10;
  const Model model(c.plant);
  const auto op = make_operator(c);
  Plant plant(model, op, c.integrator);
  ContinuousPds law(c.pds, make_reference(c.reference), plant);
  EXPECT_THROW(plant.set_feedback(&law), std::invalid_argument);
}
