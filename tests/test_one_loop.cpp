// One loop (docs/architecture.md): the sampled simulation runs the same RealTimePath against the
// same SimulatedArm that flexarm-rt and an embedding run. Here the simulation (run_closed_loop:
// command_sample, its record, observe_sample) and flexarm-rt's loop (control_sample over the
// config's SimulatedArm) are run side by side: the commands must be identical sample by sample,
// with actuator saturation, rate limits and internal models that differ from the plant all
// switched on.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/arm_loop.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/plant_sensing.hpp"

using namespace flexarm;

namespace {

// flexarm-rt's demo arm (I_h = 1 kg m^2: the sampled MPOC is stable at 1 ms), with Kelvin-Voigt
// damping in the plant, the observer on the paper's model, the controller on its own model.
const char* kScenario =
    "plant: {hub_inertia: 1.0, kelvin_voigt: 1.0e-4}\n"
    "discretization: {method: chebyshev, nodes: 10}\n"
    "controller: {type: mpoc, internal_model: own, mpoc: {adaptation: {enabled: true}}}\n"
    "internal_model: {kelvin_voigt: 2.0e-4}\n"
    "observer: {type: pde, internal_model: paper}\n"
    "sensors: {type: noisy, w3: strain_gauge, delay: 1}\n"
    "actuators: {tau_max: 40, F_max: 30, tau_rate_max: 2000, F_rate_max: 4000}\n"
    "loop: {mode: sampled}\nsampling: {period: 1.0e-3}\nsimulation: {t_end: 0.15}\n";

struct LoopTrace {
  std::vector<double> tau, F;
  int saturated = 0;
};

LoopTrace simulate(const SimulationConfig& cfg) {
  LoopTrace tr;
  run_closed_loop(cfg, std::function<void(const SampleRecord&, const Plant&)>([&](const SampleRecord& r, const Plant&) {
    tr.tau.push_back(r.tau);
    tr.F.push_back(r.F_b);
    tr.saturated |= r.saturated;
  }));
  return tr;
}

// flexarm-rt's loop (apps/flexarm-rt/main.cpp, run_loop): the config's simulated arm behind the
// arm interface (SimulatedArm), one control_sample per period (read -> RealTimePath::command ->
// write -> observer step), then the period passes (Arm::advance), in lock-step.
LoopTrace embed(const SimulationConfig& cfg) {
  LoopTrace tr;
  const SpatialOperator<double> op = make_operator(cfg);
  RealTimePath<> path = make_realtime_path(cfg, op);
  Plant plant(Model(arm_parameters(cfg)), op, cfg.integrator);
  SimulatedArm<> sim(plant, path, cfg);
  Arm& arm = sim;
  const Reference ref = make_reference(cfg.reference);
  const long steps = std::lround(cfg.t_end / cfg.sampling_period);
  for (long k = 0; k <= steps; ++k) {
    const ArmSample<Eigen::Dynamic> s = control_sample(arm, path, ref);
    EXPECT_TRUE(s.measured);
    EXPECT_EQ(s.t, plant.time());
    tr.tau.push_back(s.u.tau);
    tr.F.push_back(s.u.F_b);
    tr.saturated |= s.u.saturated;
    if (k < steps) arm.advance();
  }
  return tr;
}

}  // namespace

TEST(OneLoop, SimulationAndEmbeddingGiveIdenticalCommandsSampleBySample) {
  const SimulationConfig cfg = load_config_string(kScenario);
  const LoopTrace a = simulate(cfg), b = embed(cfg);
  ASSERT_EQ(a.tau.size(), b.tau.size());
  ASSERT_EQ(a.tau.size(), 151u);
  double max_tau = 0;
  for (std::size_t k = 0; k < a.tau.size(); ++k) {
    ASSERT_EQ(a.tau[k], b.tau[k]) << "sample " << k;
    ASSERT_EQ(a.F[k], b.F[k]) << "sample " << k;
    max_tau = std::max(max_tau, std::abs(a.tau[k]));
  }
  EXPECT_GT(max_tau, 1.0);  // the loop did something
  // the rate limits acted (bits 4, 8) in both
  EXPECT_NE(a.saturated & 12, 0);
  EXPECT_EQ(a.saturated, b.saturated);
}

// With anti-alias filters (sensors.filter.*: the plant sub-stepped, the filters fed after each
// sub-step, the additive noise drawn before them) the simulation and the embedding still run the
// same sample (advance_sample, loop/plant_sensing.hpp): identical commands, and not those of the
// unfiltered loop.
TEST(OneLoop, SimulationAndEmbeddingAgreeWithAntiAliasFilters) {
  const SimulationConfig cfg =
      load_config_string(kScenario, {"sensors.filter.w_tip.type=butterworth", "sensors.filter.w3.type=bessel",
                                     "sensors.filter.w3.order=4", "sensors.noise.enabled=true"});
  const LoopTrace a = simulate(cfg), b = embed(cfg), plain = simulate(load_config_string(kScenario, {"sensors.noise.enabled=true"}));
  ASSERT_EQ(a.tau.size(), b.tau.size());
  double diff = 0;
  for (std::size_t k = 0; k < a.tau.size(); ++k) {
    ASSERT_EQ(a.tau[k], b.tau[k]) << "sample " << k;
    ASSERT_EQ(a.F[k], b.F[k]) << "sample " << k;
    diff = std::max(diff, std::abs(a.tau[k] - plain.tau[k]));
  }
  EXPECT_GT(diff, 1e-3);
}

// flexarm-rt used to ignore the rate limits; the path applies them for every caller: the command
// never moves by more than rate * T per sample, from rest.
TEST(OneLoop, RealTimePathAppliesTheRateLimits) {
  SimulationConfig cfg = load_config_string(kScenario);
  cfg.actuators.tau_rate_max = 1.0;  // 1 N m/s: 1 mN m per sample
  cfg.actuators.F_rate_max = 2.0;
  const LoopTrace b = embed(cfg);
  double last_tau = 0, last_F = 0;
  for (std::size_t k = 0; k < b.tau.size(); ++k) {
    EXPECT_LE(std::abs(b.tau[k] - last_tau), 1.0e-3 * (1 + 1e-12)) << k;
    EXPECT_LE(std::abs(b.F[k] - last_F), 2.0e-3 * (1 + 1e-12)) << k;
    last_tau = b.tau[k];
    last_F = b.F[k];
  }
  EXPECT_NE(b.saturated & 4, 0);  // the torque rate limit acted
}

// uncertainty.arm.* scale the simulated arm only: factors 2 on the arm equal an arm of twice the
// plant's rho_A, EI, tip_mass and hub_inertia whose controller and observer are told
// uncertainty.percent = -50 (the same design model, exactly: powers of two), sample by sample.
TEST(OneLoop, ArmFactorsScaleOnlyTheSimulatedArm) {
  const SimulationConfig base = load_config_string(kScenario);
  SimulationConfig a = base;
  a.uncertainty.arm_rho_A = a.uncertainty.arm_EI = a.uncertainty.arm_tip_mass = a.uncertainty.arm_hub_inertia = 2.0;
  validate_config(a);
  SimulationConfig b = base;
  b.plant.rho_A *= 2;
  b.plant.EI *= 2;
  b.plant.tip_mass *= 2;
  b.plant.hub_inertia *= 2;
  b.uncertainty.percent = -50;
  validate_config(b);
  const LoopTrace ta = simulate(a), tb = simulate(b), t0 = simulate(base);
  ASSERT_EQ(ta.tau.size(), tb.tau.size());
  for (std::size_t k = 0; k < ta.tau.size(); ++k) {
    ASSERT_EQ(ta.tau[k], tb.tau[k]) << "sample " << k;
    ASSERT_EQ(ta.F[k], tb.F[k]) << "sample " << k;
  }
  double diff = 0;  // and the arm did change
  for (std::size_t k = 0; k < ta.tau.size(); ++k) diff = std::max(diff, std::abs(ta.tau[k] - t0.tau[k]));
  EXPECT_GT(diff, 1e-3);
  const SimulationConfig arm = a;
  EXPECT_EQ(arm_parameters(arm).EI, 2 * base.plant.EI);
  EXPECT_EQ(nominal_parameters(arm).EI, base.plant.EI);
}
