// Exponential stepping of the plant (integrator.type: exponential, docs/fast-plant.md
// "Exponential stepping"): the arm linearised at rest propagated exactly, the remainder by
// ETD-RK4. Each test compares against an independent truth: IDA at rtol 1e-10, atol 1e-12 on the
// same scenario (compared at every 1 ms sample), the conservation of energy, the convergence
// order of the fixed-step scheme; the exact discretisation of a linear problem is checked against
// scipy in python/tests/test_flexarm.py.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/metrics.hpp"
#include "test_support.hpp"

using namespace flexarm;

namespace {

using test_support::open_loop;
constexpr auto print = test_support::print_error;

// The converged plant: IDA at rtol 1e-10, atol 1e-12 with BDF orders up to 5. The plant's default
// order cap of 2 (A-stable) is not converged to the bounds here: over 1 s of free fall it is
// 1.4e-6 rad from the order-5 run, which agrees with the exponential plant at 62.5-us steps to
// 6e-9 rad (docs/fast-plant.md "Exponential stepping").
SimulationConfig reference_of(const SimulationConfig& c) { return test_support::ida_reference(c, 5); }

SimulationConfig exponential(SimulationConfig c) {
  c.integrator.type = IntegratorType::Exponential;
  return c;
}

// fixed sub-steps: the error test never rejects (order studies)
SimulationConfig exponential_fixed(SimulationConfig c, int level) {
  c.integrator.type = IntegratorType::Exponential;
  c.integrator.rtol = 0.5;
  c.integrator.atol = 0.5;
  c.integrator.exp_max_level = level;
  c.integrator.exp_max_substep = 1.0;
  return c;
}


}  // namespace

// The bounds, at the default tolerances, against the converged IDA: max |dtheta| <= 1e-6
// rad and max |dw(l)| <= 0.05 % of peak |w(l)|. Free fall (gravity, from rest) and the driven arm
// (tau = 40 N m, F_b = 5 N). Unit: 0.2 s and 0.1 s; long: the 1 s and 0.5 s (measured there
// 8.7e-8 rad, 0.0063 % and 2.6e-7 rad, 0.0066 %).
static void check_bounds(const SimulationConfig& base, const char* what) {
  const auto ref = record_run(reference_of(base));
  const TrajectoryError e = trajectory_error(record_run(exponential(base)), ref);
  print(what, e);
  ASSERT_EQ(e.samples, std::lround(base.t_end / base.sampling_period) + 1);
  EXPECT_GT(e.w_tip_peak, 1e-4);  // the arm moves
  EXPECT_LT(e.theta, 1e-6);
  EXPECT_LT(e.w_tip, 5e-4 * e.w_tip_peak);
  EXPECT_EQ(e.tau, 0.0);  // the held inputs are the same
}
TEST(ExponentialPlant, FreeFallAndDrivenArmMeetTheBoundsAgainstConvergedIda) {
  check_bounds(open_loop(0, 0, 0.2), "free fall 0.2 s");
  check_bounds(open_loop(40, 5, 0.1), "driven arm 0.1 s");
}
TEST(LongExponentialPlant, FreeFallAndDrivenArmMeetTheBoundsAgainstConvergedIda) {
  check_bounds(open_loop(0, 0, 1.0), "free fall 1 s");
  check_bounds(open_loop(40, 5, 0.5), "driven arm 0.5 s");
}

// Fixed sub-steps h = 1, 0.5, 0.25 ms over 0.3 s of free fall, against the same scheme at h/32 of
// the finest (the converged IDA itself is only ~6e-9 rad accurate here, the size of the 0.25-ms
// error): the error falls with order about 4 (Cox-Matthews ETD-RK4 in its classical regime: the
// remainder is not stiff). Measured 3.65 and 3.6.
TEST(ExponentialPlant, FixedStepConvergesWithOrderFour) {
  const SimulationConfig base = open_loop(0, 0, 0.3);
  auto fixed = [&](int j) {
    SimulationConfig c = exponential_fixed(base, 0);
    c.sampling_period = 1e-3 / (1 << j);
    c.output_every = 1 << j;  // the records stay at the 1 ms samples
    return record_run(c);
  };
  const auto ref = fixed(7);
  double err[3];
  for (int j = 0; j < 3; ++j) {
    const TrajectoryError e = trajectory_error(fixed(j), ref);
    char what[64];
    std::snprintf(what, sizeof what, "fixed h = %.3g ms", 1.0 / (1 << j));
    print(what, e);
    err[j] = e.theta;
  }
  const double p1 = std::log2(err[0] / err[1]), p2 = std::log2(err[1] / err[2]);
  std::printf("observed order: %.2f, %.2f\n", p1, p2);
  EXPECT_GT(p1, 3.3);
  EXPECT_LT(p1, 4.7);
  EXPECT_GT(p2, 3.3);
  EXPECT_LT(p2, 4.7);
}

// No numerical damping: free motion under gravity for 1 s keeps E = T + V to 1e-6 of the swing
// (largest kinetic) energy.
TEST(ExponentialPlant, EnergyOfFreeMotionIsConserved) {
  const SimulationConfig c = exponential(open_loop(0, 0, 1.0));
  Plant plant(Model(c.plant), make_operator(c), c.integrator);
  const test_support::EnergyDrift d = test_support::free_motion_energy_drift(plant, 1000, 1e-3);
  std::printf("energy drift %.3e J of a swing energy %.3e J (%.2e)\n", d.max_dev, d.max_kin, d.max_dev / d.max_kin);
  EXPECT_GT(d.max_kin, 1.0);
  EXPECT_LT(d.max_dev, 1e-6 * d.max_kin);
}

// The purely linear case (gravity off, small motion) against the exact ZOH discretisation is
// python/tests/test_flexarm.py (scipy's cont2discrete and balanced expm: an independent truth).

// The sampled PDS on the hub (held inputs jump at every 1 ms sample), the paper's continuous PDS
// (a stiff linear law folded into A), the modal plant and the extensions with a prescribed hub.
TEST(ExponentialPlant, LoopsModalPlantAndExtensionsAgainstIda) {
  const SimulationConfig sampled = test_support::sampled_hub_pds(0.3);
  TrajectoryError e = trajectory_error(record_run(exponential(sampled)), record_run(reference_of(sampled)));
  print("sampled PDS 0.3 s", e);
  // measured 2.8e-6 rad: the sub-steps pass the local error test (rtol 1e-8); their sum over 600
  // sub-steps is larger than in free fall (2.5e-7 rad at exp_max_substep 0.25 ms)
  EXPECT_LT(e.theta, 1e-5);
  EXPECT_LT(e.w_tip, 5e-4 * e.w_tip_peak);

  SimulationConfig pds;  // the default config: continuous PDS with the paper's gains and the start-up kick
  pds.observer.type = ObserverKind::None;
  pds.t_end = 0.1;
  e = trajectory_error(record_run(exponential(pds)), record_run(reference_of(pds)));
  print("continuous PDS 0.1 s", e);
  EXPECT_LT(e.theta, 1e-6);
  EXPECT_LT(e.w_tip, 5e-4 * e.w_tip_peak);
  EXPECT_LT(e.tau, 1e-3 * e.tau_peak);

  SimulationConfig modal = open_loop(40, 5, 0.3);
  modal.integrator.model = PlantModel::Modal;
  modal.integrator.modes = 8;
  e = trajectory_error(record_run(exponential(modal)), record_run(reference_of(modal)));
  print("modal m = 8, driven 0.3 s", e);
  EXPECT_LT(e.theta, 1e-6);
  EXPECT_LT(e.w_tip, 5e-4 * e.w_tip_peak);

  SimulationConfig ext = open_loop(40, 5, 0.1);
  ext.plant.kelvin_voigt = 2e-4;
  ext.plant.air_damping = 0.5;
  ext.plant.distributed_gravity = true;
  ext.plant.geometric_stiffening = true;
  e = trajectory_error(record_run(exponential(ext)), record_run(reference_of(ext)));
  print("all extensions 0.1 s", e);
  EXPECT_LT(e.theta, 1e-6);
  EXPECT_LT(e.w_tip, 5e-4 * e.w_tip_peak);

  SimulationConfig spin = test_support::spin_up(0.1);
  spin.plant.geometric_stiffening = true;
  e = trajectory_error(record_run(exponential(spin)), record_run(reference_of(spin)));
  print("prescribed spin-up 0.1 s", e);
  EXPECT_LT(e.theta, 1e-8);
  EXPECT_LT(e.w_tip, 5e-4 * e.w_tip_peak);
  EXPECT_LT(e.tau, 1e-3 * e.tau_peak);
}

// A law with its own states (the continuous MPOC) is not for the exponential plant: the loader
// names integrator.type, and the plant refuses it.
TEST(ExponentialPlant, ContinuousMpocIsRejectedNamingTheKey) {
  try {
    load_config_string("controller: {type: mpoc}\nloop: {mode: continuous}\nintegrator: {type: exponential}\n");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("integrator.type"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("exponential"), std::string::npos) << e.what();
  }
}

// prepare(dt) only builds ahead what the first advance(dt) would build: the same states, bit
// for bit, and nothing to do for IDA.
TEST(ExponentialPlant, PrepareBuildsAheadWithoutChangingTheResult) {
  const SimulationConfig c = exponential(open_loop(0, 0, 1.0));
  const Model model(c.plant);
  const auto op = make_operator(c);
  Plant a(model, op, c.integrator), b(model, op, c.integrator);
  for (Plant* p : {&a, &b}) {
    p->set_state(0.0, 0.0, 0.0);
    p->set_inputs({});
  }
  b.prepare(1e-3);
  for (int k = 0; k < 20; ++k) {
    a.advance(1e-3);
    b.advance(1e-3);
  }
  EXPECT_EQ((a.state() - b.state()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(a.state().cwiseAbs().maxCoeff(), 1e-4);  // it moved
  EXPECT_THROW(b.prepare(0.0), std::invalid_argument);
}
