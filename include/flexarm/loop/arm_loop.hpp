#pragma once
/// @file arm_loop.hpp
/// One sample of the sampled loop against an Arm (loop/arm.hpp): read -> RealTimePath::command
/// -> write -> RealTimePath::advance_observer, and SimulatedArm, the arm of a configuration
/// (its Plant and the path's SensorModel, advanced by advance_sample, loop/plant_sensing.hpp).
/// The sampled simulation (run_closed_loop), flexarm-rt's run_loop, flexarm-sim serve-arm, the
/// Python module (through run_closed_loop) and tests/test_one_loop.cpp run these
/// (docs/embedding.md, "The arm interface").
#include <stdexcept>

#include "flexarm/control/reference.hpp"
#include "flexarm/loop/arm.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/loop/realtime_path.hpp"
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/plant/plant.hpp"

namespace flexarm {

/// The configurations an Arm runs: loop.mode sampled, plant.hub free, and for the PDS
/// controller.pds.continuous false. The others are not a sampled arm: a continuous law lives
/// inside the plant residual, a prescribed hub takes its torque from the reference's motion
/// (src/loop/closed_loop.cpp runs them). RT.
inline bool is_sampled_arm_config(const SimulationConfig& cfg) noexcept {
  return cfg.loop_mode == LoopMode::Sampled && !(cfg.controller == ControllerKind::Pds && cfg.pds.continuous) &&
         cfg.hub == HubMode::Free;
}
/// Throws std::invalid_argument naming the keys unless is_sampled_arm_config(cfg). Not RT.
inline void check_sampled_arm_config(const SimulationConfig& cfg) {
  if (!is_sampled_arm_config(cfg))
    throw std::invalid_argument(
        "an arm runs a sampled loop: loop.mode sampled, plant.hub free, and for the PDS controller.pds.continuous false");
}

/// The simulated arm: the Plant, measured by the real-time path's own sensor stage
/// (RealTimePath::measure: SensorModel, and the exact state for observer none) and advanced by
/// advance_sample() with the sensors' anti-alias filters; the command reaches the plant through
/// the actuators' input disturbance (loop/assembly.hpp) with the config's d1, d2. The plant and
/// the path are the caller's and must outlive the arm. The constructor puts the plant at the
/// config's initial state. Not RT.
template <int N = Eigen::Dynamic>
class SimulatedArm final : public Arm {
 public:
  SimulatedArm(Plant& plant, RealTimePath<N>& path, const SimulationConfig& cfg)
      : plant_(plant), path_(path), T_(cfg.sampling_period), theta0_(cfg.theta0), theta_d0_(cfg.theta_d0),
        disturbance_(input_disturbance(cfg)) {
    check_sampled_arm_config(cfg);
    inputs_.d1 = cfg.disturbance.d1;
    inputs_.d2 = cfg.disturbance.d2;
    plant_.set_state(0.0, theta0_, theta_d0_);
  }

  bool read(Measurement& m, double& t) noexcept override {
    t = plant_.time();
    m = path_.measure(plant_.theta(), plant_.theta_d(), plant_.w(), plant_.w_t(), plant_.theta_dd());
    return true;
  }
  /// The plant holds the command (with the actuators' disturbance) from here on, so that what
  /// is recorded at the sample (input power, the applied tau and F_b) sees it.
  void write(double tau, double F_b) noexcept override {
    disturbance_.apply(tau, F_b, inputs_.tau, inputs_.F_b);
    plant_.set_inputs(inputs_);
  }
  /// The plant over one sample with the last command. On the first sample the initial state is
  /// set again after the command, for accelerations consistent with it, and the plant builds
  /// what its sample needs (Plant::prepare: the exponential plant's linearisation, ~5 ms) at
  /// that state and command, where the plant would build it by itself on its first advance (the
  /// residual-law runs of src/loop/closed_loop.cpp): a linearisation built before the first
  /// command rounds differently.
  void advance() override {
    if (first_) {
      plant_.set_state(0.0, theta0_, theta_d0_);
      plant_.prepare(plant_substep(path_.sensor(), T_));
      first_ = false;
    }
    advance_sample(plant_, path_.sensor(), T_);
  }

  const Plant& plant() const noexcept { return plant_; }

 private:
  Plant& plant_;
  RealTimePath<N>& path_;
  const double T_, theta0_, theta_d0_;
  const InputDisturbance disturbance_;
  ArmInputs<double> inputs_;
  bool first_ = true;
};

/// What one sample against an arm gave.
template <int N>
struct ArmSample {
  double t = 0;                              ///< the sample time (the arm's)
  bool measured = false;                     ///< Arm::read succeeded (else the safe command went out)
  Measurement m;                             ///< the processed measurement (all NaN when not measured)
  typename RealTimePath<N>::Command u;       ///< the command written (finite, within the actuator limits)
  ObserverStatus observer = ObserverStatus::Ok;
};

/// The first half of a sample (Table 2 at t = nT) against an arm: read, the path's command (its
/// safe command when the read failed), write. RT: noexcept, no allocation.
template <int N>
ArmSample<N> command_sample(Arm& arm, RealTimePath<N>& path, const Reference& ref) noexcept {
  ArmSample<N> s;
  s.measured = arm.read(s.m, s.t);
  s.u = path.command(s.t, s.m, ref.evaluate(s.t));
  arm.write(s.u.tau, s.u.F_b);
  return s;
}
/// The second half: the observer step over [nT, (n+1)T] with the sample's measurement and
/// command, its status into s.observer. RT: noexcept, no allocation.
template <int N>
void observe_sample(RealTimePath<N>& path, ArmSample<N>& s) noexcept {
  s.observer = path.advance_observer(s.m, s.u);
}

/// One sample: command_sample, on_command() (e.g. a time stamp), observe_sample. The caller lets
/// the period pass (Arm::advance) afterwards. The simulation (src/loop/closed_loop.cpp) calls
/// the two halves itself, to record the sample between them. RT: noexcept, no allocation.
template <int N, typename OnCommand>
ArmSample<N> control_sample(Arm& arm, RealTimePath<N>& path, const Reference& ref, OnCommand&& on_command) noexcept {
  ArmSample<N> s = command_sample(arm, path, ref);
  on_command();
  observe_sample(path, s);
  return s;
}
template <int N>
ArmSample<N> control_sample(Arm& arm, RealTimePath<N>& path, const Reference& ref) noexcept {
  return control_sample(arm, path, ref, [] {});
}

}  // namespace flexarm
