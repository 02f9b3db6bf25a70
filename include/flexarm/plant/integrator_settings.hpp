#pragma once
/// @file integrator_settings.hpp
/// The plant's solver settings (integrator.*, plant.model, plant.modes) and their declared
/// ranges, apart from the Plant (plant/plant.hpp): what the configuration needs. No Eigen.
#include "flexarm/numerics/ranges.hpp"

namespace flexarm {

/// integrator.type: ida (variable-step BDF, the reference) | generalized_alpha (fixed step) |
/// exponential (the linear arm at rest propagated exactly, the remainder by ETD-RK4 with an
/// embedded error estimate; docs/fast-plant.md "Exponential stepping") | auto (the default:
/// exponential, and ida where exponential does not apply: a feedback law with its own states,
/// forward sensitivities).
enum class IntegratorType { Ida, GeneralizedAlpha, Exponential, Auto };
/// plant.model: full (N nodal unknowns) | modal (the first plant.modes clamped modes).
enum class PlantModel { Full, Modal };

/// Solver settings (config keys integrator.*, and plant.model / plant.modes).
struct IntegratorSettings {
  IntegratorType type = IntegratorType::Auto;  ///< integrator.type
  /// integrator.step [s]: generalised-alpha step; advance(dt) takes ceil(dt / step) equal steps
  /// (the loader requires a divisor of sampling.period). docs/fast-plant.md for the default.
  double step = 1e-5;
  /// integrator.rho_inf: generalised-alpha spectral radius at infinite frequency, in [0, 1]
  double rho_inf = 0.8;
  PlantModel model = PlantModel::Full;  ///< plant.model
  int modes = 8;  ///< plant.modes: mode count of plant.model modal, in [1, N]
  double rtol = 1e-8;
  double atol = 1e-10;
  int max_order = 2;  // BDF <= 2 is A-stable: undamped high modes stay bounded (docs/model-interpretation.md R6)
  long max_steps = 200000;  ///< per advance() call
  /// absolute tolerance of the nodal velocities = atol * velocity_atol_scale [1/s]
  double velocity_atol_scale = 1.0;
  /// integrator.type exponential: the finest sub-step level tried is dt / 2^max_level
  int exp_max_level = 14;
  /// integrator.exp_max_substep [s]: the longest sub-step of integrator.type exponential (sub-steps
  /// are dt / 2^j). 0.5 ms keeps free fall within 1e-7 rad of the converged plant over 1 s; 1 ms
  /// steps leave 1.2e-6 rad (docs/fast-plant.md "Exponential stepping").
  double exp_max_substep = 5e-4;
  /// Local error test on the positions (theta, w) only ("positions"), or on every state
  /// ("all"). Position-only control, as in multibody DAE codes, lets BDF take steps longer
  /// than the period of unresolved, undamped high beam modes and damp them numerically,
  /// while the positions (and through them the velocities) stay accurate.
  bool error_test_positions_only = true;
};

/// The declared range of each numeric integrator.* key every integrator uses (plant.modes
/// depends on the grid: the Plant checks it): f(range, value) for every one.
template <class F>
void visit_ranges(const IntegratorSettings& s, F&& f) {
  f(Range{"integrator.rtol", 1e-14, 1, false, true, "IDA cannot meet a tolerance below round-off"}, s.rtol);
  f(Range{"integrator.atol", 0, 1, true, true, "an absolute error below 1 m or 1 rad"}, s.atol);
  f(closed("integrator.max_order", 1, 5), s.max_order);
  f(at_least("integrator.max_steps", 1), double(s.max_steps));
  f(above("integrator.velocity_atol_scale", 0), s.velocity_atol_scale);
}

/// plant.modes (plant.model modal): 1 to the grid's unknown nodes.
inline Range plant_modes_range(int nodes) { return closed("plant.modes", 1, nodes, "the unknown nodes"); }

/// The declared range of the keys of integrator.type exponential (and auto).
template <class F>
void visit_exponential_ranges(const IntegratorSettings& s, F&& f) {
  f(closed("integrator.exp_max_level", 0, 24), s.exp_max_level);
  f(above("integrator.exp_max_substep", 0), s.exp_max_substep);
}

/// The declared range of the keys of integrator.type generalized_alpha.
template <class F>
void visit_generalized_alpha_ranges(const IntegratorSettings& s, F&& f) {
  f(above("integrator.step", 0), s.step);
  f(closed("integrator.rho_inf", 0, 1), s.rho_inf);
}

}  // namespace flexarm
