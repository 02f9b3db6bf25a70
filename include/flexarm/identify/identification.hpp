#pragma once
/// @file identification.hpp
/// Parameter identification (`flexarm-sim identify`, docs/identification.md): output-error
/// least squares with Ceres. The recorded inputs (tau, F_b) are replayed through the Plant and
/// the chosen plant parameters are fitted to the recorded theta, w_tip (and w3_tip).
///
/// Replay: row k's (tau, F_b) is held over [t_k, t_{k+1}] (zero-order hold), exactly as
/// `flexarm-sim run` with controller.type none applies and records them (the CSV row at t_k
/// holds the input applied from t_k on). The initial state is the config's initial.theta,
/// initial.theta_d with the beam at rest; disturbance.d1/d2 are applied as in the run.
///
/// Unknowns: x_i = 10 + ln(p_i / p_i0) (p_i0 the config value): positive parameters, bounds
/// as bounds on x, and Ceres' relative central-difference step is an almost constant step
/// (identify.diff_step) in ln p. Residuals: (model - measured) / scale_c per channel c, scale_c
/// the RMS of the measured channel; row 0 (the initial state) is not a residual.
/// Standard deviations: ceres::Covariance (dense SVD) of x, scaled by the residual variance
/// s^2 = |r|^2 / (m - P), mapped to p by the delta method (std p_i = p_i std x_i).
///
/// This library (target flexarm_identify, needs Ceres) is built for flexarm-sim and the tests;
/// it is not part of the installed flexarm package.
#include <string>
#include <vector>

#include "flexarm/io/input_table.hpp"
#include "flexarm/loop/simulation_config.hpp"

namespace flexarm {

/// A recorded run: the CSV of `flexarm-sim run` (columns t, tau, F_b, theta, w_tip and, with
/// use_w3, w3_tip; other columns are ignored).
struct RunData {
  std::string path;
  std::vector<double> t, tau, F_b, theta, w_tip, w3_tip;  ///< w3_tip empty unless read
};

/// Reads a recorded run; throws DataError naming file, line and column (missing column,
/// non-numeric cell, non-monotonic t, fewer than 2 rows).
RunData read_run_data(const std::string& path, bool with_w3);

/// Outputs of a replay at the data's time points.
struct ReplayOutputs {
  std::vector<double> theta, w_tip, w3_tip;
  /// with sensitivities: d_theta[i][k] = d theta(t_k) / d ln p_i (likewise w_tip, w3_tip)
  std::vector<std::vector<double>> d_theta, d_w_tip, d_w3_tip;
};

/// Replays the inputs (zero-order hold per row) through the plant of cfg (plant,
/// discretization, integrator, initial, disturbance). With `sensitivity_names` (plant.*
/// parameters, identify.gradient sensitivities) the outputs' derivatives with respect to
/// ln p are integrated with the state (Plant::enable_sensitivities; integrator.type ida and
/// plant.model full only, std::invalid_argument otherwise). Throws IntegrationError /
/// ParameterError. Not real-time safe.
ReplayOutputs replay_inputs(const SimulationConfig& cfg, const std::vector<double>& t, const std::vector<double>& tau,
                            const std::vector<double>& F_b, bool with_w3,
                            const std::vector<std::string>& sensitivity_names = {});

/// Reads/writes the plant parameter called name (EI, rho_A, tip_mass, hub_inertia,
/// kelvin_voigt, air_damping); throws std::invalid_argument for another name. Not RT.
double& plant_parameter(Parameters& p, const std::string& name);

struct ParameterEstimate {
  std::string name;          ///< EI, rho_A, tip_mass, hub_inertia, kelvin_voigt, air_damping (key plant.<name>)
  double initial = 0;        ///< start value (the config's)
  double start = 0;          ///< where the best start's time-domain fit began (after the frequency stage)
  double value = 0;          ///< estimate
  double std_dev = 0;        ///< standard deviation of the estimate (NaN if the covariance failed)
  double relative_std = 0;   ///< std_dev / value (= std of ln p)
  double sensitivity = 0;    ///< RMS change of the normalised residuals per unit change of ln p
  double lower = 0, upper = 0;  ///< bounds (0 if none)
  bool identifiable = true;
  std::string note;          ///< why it is not identifiable ("" if it is)
  bool at_bound = false;     ///< the estimate is on (within 1e-6 in ln p of) one of its bounds
};

/// One start of a multi-start fit (identify.starts).
struct StartSummary {
  std::vector<double> start, estimate;  ///< fitted parameters (order of FitResult::parameters)
  double cost = 0;                      ///< Ceres final cost (NaN if the start failed)
  int iterations = 0;
  bool converged = false;
  bool reached_best = false;            ///< ends within 1e-3 in ln p of the best estimate in every parameter
  std::string error;                    ///< why the start failed ("" if it did not)
};

/// Measured and model frequencies (filled from the frequency stage, see frequency_start.hpp).
struct FrequencyStartReport {
  bool used = false;
  std::string note;
  std::vector<int> mode;                 ///< free-hub mode number (1 = first flexible)
  std::vector<double> measured_hz, measured_damping, given_hz, start_hz, fitted_hz;
  std::vector<double> fitted_damping;    ///< damping ratio of the fitted model (c_kv w / 2 + air, approximate)
  double scale = 1;                      ///< common mass/stiffness factor applied at the start
};

struct ChannelFit {
  std::string name;          ///< theta, w_tip, w3_tip
  double scale = 0;          ///< normalisation: RMS of the measured channel
  double rms_initial = 0;    ///< RMS of model - measured at the start [channel unit]
  double rms_final = 0;      ///< ... at the estimate
};

struct FitResult {
  std::vector<ParameterEstimate> parameters;
  std::vector<ChannelFit> channels;
  Parameters fitted;             ///< the config's plant with the estimates
  bool all_identifiable = true;  ///< false: at least one parameter is not identifiable
  bool covariance_ok = true;     ///< false: ceres::Covariance failed (rank-deficient Jacobian)
  double rms_initial = 0, rms_final = 0;  ///< RMS of the normalised residuals
  double residual_variance = 0;  ///< s^2 = |r|^2 / (m - P) (normalised units)
  double condition = 0;          ///< smallest / largest singular value of the Jacobian in x
  std::size_t residuals = 0;     ///< m
  int iterations = 0;
  bool converged = false;        ///< Ceres CONVERGENCE, or stopped at the integrator's noise floor (USER_SUCCESS)
  double cost_floor = 0;         ///< the cost the integrator's error alone gives (identify.floor_factor)
  std::string brief_report, full_report;  ///< Ceres summary
  long simulations = 0;          ///< plant simulations (cost function evaluations)
  double wall_seconds = 0;
  FrequencyStartReport frequency;      ///< the frequency stage of the best start (identify.init frequency)
  std::vector<StartSummary> starts;    ///< every start (identify.starts), the config's first
  int best_start = 0;                  ///< index of the kept start
  int reached_best = 0;                ///< starts that ended at the kept minimum
  std::vector<std::string> warnings;   ///< another minimum of similar cost, an estimate at a bound (exit code 4)
};

/// Fits the parameters named by cfg.identify.fit (settings cfg.identify) to data. Throws
/// std::invalid_argument (bad settings, start outside the bounds, a zero channel),
/// std::runtime_error if the simulation fails at the start.
FitResult fit_parameters(const SimulationConfig& cfg, const RunData& data);

/// The config with plant.* replaced by the estimates, as YAML (dump_config), preceded by
/// comment lines with the estimates, their standard deviations and identifiability flags.
std::string fitted_config_yaml(const SimulationConfig& cfg, const FitResult& r, const std::string& data_path);

/// Human-readable table of the estimates (the stdout report of flexarm-sim identify), with the
/// frequency table, the starts and the warnings. Not RT (none of this header is).
std::string format_fit_report(const FitResult& r);
/// Measured vs model frequencies side by side ("" when the frequency stage did not run).
std::string format_frequency_report(const FrequencyStartReport& f);
/// One line per start ("" for a single start).
std::string format_starts_report(const FitResult& r);

}  // namespace flexarm
