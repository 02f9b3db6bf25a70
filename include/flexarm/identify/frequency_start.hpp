#pragma once
/// @file frequency_start.hpp
/// Frequency-domain start of `flexarm-sim identify` (identify.init: frequency,
/// docs/identification.md section 2a): the flexible modes' frequencies and damping ratios are
/// read off the recorded w_tip spectrum, the fitted plant parameters are moved (least change in
/// ln p) until the model's own free-hub frequencies (compute_modes, as `flexarm-sim modes`)
/// match them, the common mass/stiffness scale (which leaves every frequency unchanged) is set
/// from the output amplitude, and the damping coefficients from the measured damping ratios.
/// None of this is real-time code (allocates, may throw).
#include <string>
#include <vector>

#include "flexarm/identify/identification.hpp"

namespace flexarm {

/// One spectral peak: a flexible mode seen in a recorded signal.
struct MeasuredMode {
  double freq_hz = 0;    ///< frequency of the DTFT magnitude maximum [Hz]
  double damping = 0;    ///< damping ratio from the half-power width less the window's own width (0 if not resolved)
  double magnitude = 0;  ///< |DTFT| at the peak (windowed signal units)
};

/// Spectral peaks of the uniformly sampled y (period dt): the linear trend removed, a Hann
/// window, local maxima of |DTFT| on an 8x zero-padded grid above f_min, each refined by a
/// golden-section search on the continuous DTFT. Peaks below 1e-3 of the largest are dropped;
/// the `count` largest are returned sorted by frequency. Not RT.
std::vector<MeasuredMode> spectral_peaks(const std::vector<double>& y, double dt, double f_min, int count);

/// What the frequency stage did (printed by `flexarm-sim identify`).
struct FrequencyStart {
  bool used = false;                  ///< false: no peak could be matched, the fit starts at the given values
  std::string note;                   ///< why not used, or what was matched
  std::vector<MeasuredMode> measured; ///< the matched peaks, one per matched mode
  std::vector<int> mode_index;        ///< free-hub mode number (1 = first flexible) of each measured peak
  std::vector<double> model_hz_given; ///< the model's frequencies of those modes at the given start
  std::vector<double> model_hz_start; ///< ... at the start found here
  double scale = 1;                   ///< common factor applied to EI, rho_A, tip_mass, hub_inertia (1: not applied)
  Parameters start;                   ///< the start of the time-domain fit
};

/// The model's free-hub flexible frequencies [Hz] of the plant p with cfg's discretisation
/// (compute_modes; `count` modes). Not RT.
std::vector<double> free_hub_frequencies_hz(const SimulationConfig& cfg, const Parameters& p, int count);

/// The frequency stage for the parameters `names` (identify.fit), from cfg.plant. Damping
/// coefficients are set only when they are among `names`. Bounds (identify.bounds) are
/// respected. Throws std::runtime_error if a simulation fails.
FrequencyStart frequency_start(const SimulationConfig& cfg, const RunData& data, const std::vector<std::string>& names);

}  // namespace flexarm
