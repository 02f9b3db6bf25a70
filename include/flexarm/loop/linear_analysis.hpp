#pragma once
/// @file linear_analysis.hpp
/// Linearisation of the arm at rest (theta = 0, w = 0, no gravity: gravity only shifts the
/// equilibrium) and the stability of the PDS loop, continuous and sampled with a zero-order
/// hold. Independent of the nonlinear simulation: used to predict (and test) the sampled
/// stability limit of the paper's high-gain PDS (docs/model-interpretation.md R7, docs/pds-sampling.md).
/// Not real-time.
#include <Eigen/Dense>
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/sensors/analog_filter.hpp"
#include "flexarm/beam/linear_arm.hpp"
#include "flexarm/control/lqg.hpp"
#include <string>
#include <vector>
#include "flexarm/operators/spatial_operator.hpp"

namespace flexarm {

// LinearArm, linearize_at_rest: beam/linear_arm.hpp

/// PDS output-feedback gain: u = -K y (integral term not included: ki = 0).
Eigen::MatrixXd pds_output_gain(const PdsSettings& g);

/// Largest real part of the continuous closed loop A - B K C.
double pds_continuous_abscissa(const LinearArm& lin, const PdsSettings& g);

/// Spectral radius of the sampled closed loop Phi - Gamma K C with a zero-order hold of period T.
double pds_sampled_spectral_radius(const LinearArm& lin, const PdsSettings& g, double T);

}  // namespace flexarm

namespace flexarm {

/// A linear discrete controller from the five outputs y = [theta, thd, w(l), w_t(l), w'''(l)] at
/// sample k to the command u_k = [tau, F_b] held over [kT, (k+1)T):
///   xc_{k+1} = Ac xc_k + Bc y_k,  u_k = Cc xc_k + Dc y_k.
/// (Regulation about rest: reference zero, gravity off, as in linearize_at_rest.)
struct LinearController {
  Eigen::MatrixXd Ac, Bc, Cc, Dc;
};

/// The LQG of design_lqg as a LinearController (exactly its step() without feed-forward).
LinearController lqg_linear_controller(const LqgDesign& d);
/// The sampled PDS u = -K y plus the rectangle-rule integral of theta (ki).
LinearController pds_linear_controller(const PdsSettings& g, double T);

/// The closed loop of `plant` (ZOH at T; extra input delay `delay` >= 0 [s], fractional allowed;
/// sensor delay `sensor_delay` samples) and the controller: the transition matrix of
/// [x_plant; x_controller; delay lines].
Eigen::MatrixXd sampled_closed_loop(const LinearArm& plant, const LinearController& c, double T, double delay = 0.0,
                                    int sensor_delay = 0);

/// A closed-loop mode: natural frequency [Hz] and damping ratio of s = log(z) / T.
struct ClosedLoopMode {
  double freq_hz = 0, damping = 0, abs_z = 0;
};

/// The results of `flexarm-sim analyze` (docs/lqg.md, "Linear analysis").
struct LoopAnalysis {
  double spectral_radius = 0;
  ClosedLoopMode worst_mode;           ///< the mode of largest abs(z) (among the eigenvalues with Im z >= 0)
  std::vector<ClosedLoopMode> modes;  ///< the slowest-decaying modes (lowest damping first among the lowest frequencies)
  /// The disk margins below exist only for a stable loop (spectral_radius < 1): margins_defined.
  /// The delay margin and the ranges exist only when the loop at rest passes the scans'
  /// criterion (spectral radius below 1, or below exp(T / growth_tolerance_s)): scans_defined.
  /// Where they do not exist the numbers below are left at 0 (the CLI prints "undefined (loop
  /// unstable)" and writes NaN; the Python analyze() gives NaN).
  bool margins_defined = false, scans_defined = false;
  double disk_margin = 0;             ///< full-block input disk margin alpha (symmetric; 0 if unstable; a lower bound of the multiloop one)
  double disk_gain_low = 0, disk_gain_high = 0, disk_phase_deg = 0;  ///< the gain / phase variations alpha covers
  double disk_freq_hz = 0;            ///< the frequency of the worst (smallest) simultaneous margin
  double multiloop_disk_margin = 0;    ///< both inputs at once, independent (diagonal) perturbations: 2 / max mu
  double multiloop_disk_freq_hz = 0;
  double loop_disk_margin[2] = {0, 0};   ///< loop-at-a-time input disk margins of tau and F_b (the other loop closed)
  double loop_disk_freq_hz[2] = {0, 0};  ///< their worst frequencies
  double delay_margin = 0;            ///< extra input delay tolerated [s] (capped at delay_cap)
  double delay_cap = 0;
  struct Range {
    std::string parameter;
    double low = 0, high = 0;  ///< stable for factor in [low, high] around the nominal 1 (bounded by the scan)
    double scan_low = 0, scan_high = 0;
  };
  std::vector<Range> ranges;  ///< plant.tip_mass, plant.EI, plant.rho_A, plant.hub_inertia
  int plant_modes = 0, design_modes = 0;  ///< design_modes: the LQG's (rigid + flexible); 0 for the other controllers
  /// The damping of the simulated arm (arm_parameters(cfg): plant.kelvin_voigt, plant.air_damping
  /// and uncertainty.arm.*; LinearArm::D) that the margins are computed on: its free-hub
  /// oscillating modes, from the eigenvalues s of the open-loop LinearArm::A with Im s > 0,
  /// ascending in f_n = |s| / 2 pi, damping ratio zeta = -Re s / |s| (exactly 0 when D = 0; the
  /// rigid mode and overdamped modes have no such pair and are not listed).
  struct ArmMode {
    double freq_hz = 0, damping = 0;
  };
  std::vector<ArmMode> arm_modes;
  double kelvin_voigt = 0, air_damping = 0;  ///< of the simulated arm
  /// The sensors' anti-alias filters in the loop (sensors.filter.*, SensorChannel order): the
  /// analysed plant is the arm with these filters between it and the sampler
  /// (append_analog_filters); filter_states counts their states (0: ideal samplers).
  AnalogFilterSettings filters[kSensorChannels];
  int filter_states = 0;
  /// index into arm_modes of the arm mode nearest to the worst closed-loop mode (worst_mode) and
  /// to the frequency of the multiloop disk margin (only with margins_defined), among the arm
  /// modes below the sampling rate 1/T; one above Nyquist counts at its alias 1/T - f (sampled-loop
  /// frequencies lie below Nyquist: e.g. the 771-Hz mode 4 appears at 229 Hz at 1 kHz). The
  /// modes above 1/T (the grid's highest) are left out: their aliases fall anywhere. -1 if none.
  int worst_mode_arm_mode = -1, disk_arm_mode = -1;
  int loaded_arm_mode = -1;  ///< the same for the loaded regime's worst mode (with has_loaded)
  int controller_states = 0;        ///< the dimension of the LinearController's state x_c
  bool finite_difference = false;   ///< the controller was linearised by linearize_realtime_path
  double growth_tolerance_s = 0;  ///< the scans' stability threshold (0 = strict)
  double e_fold_s = 0;            ///< e-folding time of the worst mode, T / ln(rho) (inf if rho < 1)
  /// The implicit MPOC in the loaded regime (docs/mpoc-implicit.md, "Linear analysis"): at rest
  /// the reaching gains sit at their floors reach_min_i, so the layer gains are
  /// g_i = T reach_min_i / zeta_i; on the moving, loaded arm K_i = c_delta_i^2 abs(v_i) rises
  /// above the floors and both layer gains sit at layer_gain_max. This is the loop linearised with
  /// the floors raised until g_1 = g_2 = layer_gain_max (the rest unchanged). has_loaded is false
  /// for the other controllers, the explicit law, layer_gain_max 0 (unbounded gains: no such regime)
  /// or a reach_max_i below the floor that needs.
  bool has_loaded = false;
  double loaded_spectral_radius = 0;
  ClosedLoopMode loaded_worst_mode;
  double loaded_e_fold_s = 0;     ///< T / ln(loaded_spectral_radius) (inf if below 1)
};

/// The controller of the sampled loop of cfg as a LinearController by central finite differences
/// of the one-sample map of its real-time path (make_realtime_path, the code the loop runs):
/// x_c+ = f(x_c, y), u = h(x_c, y) with x_c = RealTimePath::linear_state() and y the five outputs
/// handed to command() and advance_observer() as the Measurement, about rest (gravity off,
/// reference zero, initial estimate zero; the sensor model is left out, its delay is the
/// analysis's). Each state and output is stepped by +-step max(1, |x0|). Works for any sampled
/// controller (mpoc with a pde or modal observer, lqg, pds); for lqg and pds it reproduces
/// lqg_linear_controller / pds_linear_controller (tests/test_realtime_linearization.cpp).
/// What it keeps of the non-smooth terms of the MPOC (|v1| in the reaching gain, the floors and
/// bounds of the gains, the boundary layers): docs/mpoc-implicit.md, "Linear analysis". Throws
/// std::invalid_argument (naming the key) for a loop it cannot linearise, std::runtime_error
/// when rest is not an equilibrium of the path or a step leaves the smooth region (a fault, an
/// active command limit). Not RT.
LinearController linearize_realtime_path(const SimulationConfig& cfg, double step = 1e-6);

/// How analyze obtains the controller's LinearController: Auto = analytically for lqg and the
/// sampled pds, by linearize_realtime_path for mpoc; FiniteDifference = linearize_realtime_path
/// for every controller (flexarm-sim analyze --finite-difference).
enum class ControllerLinearization { Auto, FiniteDifference };

/// Analyses the sampled loop of cfg's controller (lqg, pds with controller.pds.continuous
/// false, or the sampled mpoc through linearize_realtime_path) against the full linearisation of
/// cfg's plant (all N + 1 modes). The delay and
/// parameter scans call a loop stable when its spectral radius is below 1, or, with
/// growth_tolerance_s > 0, below exp(T / growth_tolerance_s) (a mode growing by at most e in
/// growth_tolerance_s seconds: the undamped unmodelled modes of the paper's beam sit on the unit
/// circle to ~1e-7, docs/lqg.md). Not RT.
LoopAnalysis analyze_sampled_loop(const SimulationConfig& cfg, double growth_tolerance_s = 0.0,
                                  ControllerLinearization how = ControllerLinearization::Auto);

}  // namespace flexarm
