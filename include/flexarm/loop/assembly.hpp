#pragma once
/// @file assembly.hpp
/// The one place that turns a validated configuration into blocks: the plant's and the
/// internal models, the operator, the reference, the sensor, observer, controller and actuator
/// settings of the real-time path. The sampled simulation (src/loop/closed_loop.cpp), flexarm-rt,
/// the benchmarks and the fuzz target all build their RealTimePath from here
/// (docs/architecture.md, "One assembly"). Not real-time.
#include <Eigen/Dense>

#include "flexarm/control/reference.hpp"
#include "flexarm/loop/actuator_path.hpp"
#include "flexarm/loop/realtime_path.hpp"
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

/// Build the spatial operator named by the config (throws std::invalid_argument naming the key).
SpatialOperator<double> make_operator(const SimulationConfig& cfg, bool allow_zero_tip_mass = false);
/// Build the reference of the config.
Reference make_reference(const ReferenceConfig& cfg);
/// The simulated arm's parameters: the plant's with rho_A, EI, tip_mass and hub_inertia scaled
/// by uncertainty.arm.* (1 by default: the plant's).
Parameters arm_parameters(const SimulationConfig& cfg);
/// The controller's and observer's nominal parameters: the plant's with rho_A, EI, tip_mass and
/// hub_inertia scaled by (1 + uncertainty.percent / 100).
Parameters nominal_parameters(const SimulationConfig& cfg);
/// The observer's model: nominal parameters with observer.internal_model's extension switches.
Model observer_model(const SimulationConfig& cfg);
/// The controller's model: nominal parameters with controller.internal_model's switches.
Model controller_model(const SimulationConfig& cfg);
/// MPOC settings of the config with the string options resolved.
MpocSettings mpoc_settings(const SimulationConfig& cfg);
/// Observer settings of the config (observer.*, faults.*).
ObserverSettings observer_settings(const SimulationConfig& cfg);
/// Every block setting of the real-time path (reads inputs.file for controller.type none).
RealTimePathSettings realtime_settings(const SimulationConfig& cfg);
/// The initial estimate of the config (initial.w_tip_hat in the tip-load shape, at rest).
Eigen::VectorXd initial_estimate(const SimulationConfig& cfg, const SpatialOperator<double>& op);
/// Saturation then the input disturbance (disturbance.*): what the plant receives.
ActuatorPath actuator_path(const SimulationConfig& cfg);
/// The input disturbance alone (disturbance.input_ratio, tau, F_b).
InputDisturbance input_disturbance(const SimulationConfig& cfg);

/// The real-time path of a config on an operator of compile-time size N (the simulation uses
/// N = Eigen::Dynamic): built, configured for sampling.period and reset to the initial estimate.
template <int N>
RealTimePath<N> make_realtime_path(const SimulationConfig& cfg, const SpatialOperator<double, N>& op) {
  RealTimePath<N> path(observer_model(cfg), controller_model(cfg), op);
  path.configure(realtime_settings(cfg), cfg.sampling_period);
  const Eigen::VectorXd w0 = initial_estimate(cfg, op.template cast<double, Eigen::Dynamic>());
  const typename RealTimePath<N>::DofVector w_hat0 = w0, v_hat0 = RealTimePath<N>::DofVector::Zero(op.dofs());
  path.reset(w_hat0, v_hat0);
  // the LQG's own Kalman filter starts from the scenario's initial estimate (docs/lqg.md)
  if (auto* lqg = path.template controller_if<LqgController<double, N>>())
    lqg->set_initial_estimate(cfg.theta0, cfg.theta_d0, w_hat0, v_hat0);
  return path;
}

// compiled once for the run-time size (src/loop/assembly.cpp); other sizes (flexarm-rt's 20) where used
#ifndef FLEXARM_COMPILE_BLOCKS_LOCALLY
extern template RealTimePath<Eigen::Dynamic> make_realtime_path(const SimulationConfig&,
                                                                const SpatialOperator<double, Eigen::Dynamic>&);
#endif

}  // namespace flexarm
