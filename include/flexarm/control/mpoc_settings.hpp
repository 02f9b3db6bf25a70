#pragma once
/// @file mpoc_settings.hpp
/// The MPOC's settings (controller.mpoc.*) and their declared ranges, apart from the controller
/// (control/mpoc.hpp): what the configuration needs without the law. No Eigen.
#include <array>
#include <stdexcept>

#include "flexarm/numerics/ranges.hpp"
#include "flexarm/sensors/measurement_limits.hpp"

namespace flexarm {

/// Boundary layer of Remark 13.
enum class Regularization { None = 0, Saturation = 1, Tanh = 2 };

/// How a sampled step discretises the switching / boundary-layer terms (controller.mpoc.discretization):
/// Explicit = Table 2 literally (the continuous law evaluated at t = nT and held); Implicit = the
/// backward-Euler (Acary-Brogliato) resolution on the one-sample prediction of the reduced model
/// (docs/mpoc-implicit.md).
enum class MpocDiscretization { Explicit = 0, Implicit = 1 };

/// Parameter adaptation settings (controller.mpoc.adaptation.*).
struct AdaptationSettings {
  bool enabled = false;
  /// adaptation gains Gamma for s = [M, s1, s2, m]; each estimate moves at most
  /// Gamma_i |e1 d thdd / d s_i| per second
  std::array<double, 4> gain{{1e-4, 10.0, 100.0, 2e-3}};
  /// uncertainty space Q (Assumption 6) as fractions of the nominal values: s_l = lower s_nom, s_h = upper s_nom
  double lower = 0.5, upper = 1.5;
};

/// MPOC settings (config keys controller.mpoc.*; Section 5 defaults).
struct MpocSettings {
  double lambda_theta = 5.0, lambda_omega = 5.0;  ///< sliding-variable slopes (79)
  double c_f = 0.05;                              ///< weight of the distributed term of V_f (87)
  double c_delta1 = 0.95, c_delta2 = 0.9;         ///< delta1 = c_delta1 sqrt|e1 v1|, delta2 = c_delta2 sqrt|xi0|
  double zeta1 = 0.05, zeta2 = 0.05;              ///< boundary layers of Remark 13 (e1 [rad/s], e2 [m/s])
  Regularization regularization = Regularization::Saturation;
  double d_tau_bound = 0.0, d_F_bound = 0.0;      ///< disturbance bounds for the robust terms (90), (98)
  bool fault_hold = true;                          ///< on a fault: hold the last command (true) or command zero
  AdaptationSettings adaptation;
  FaultLimits limits{};                            ///< faults.*: plausible measurement and estimate ranges
  /// controller.mpoc.discretization (the loader resolves its default: implicit when loop.mode is
  /// sampled); the keys below act only in the implicit form (docs/mpoc-implicit.md)
  MpocDiscretization discretization = MpocDiscretization::Explicit;
  double reach_min1 = 10.0;           ///< floor of the row-1 reaching gain K1 [rad/s^2] (0 = none)
  double reach_min2 = 10.0;           ///< floor of the row-2 reaching gain K2 [m/s^2] (0 = none)
  double reach_max1 = 0.0;            ///< bound on the row-1 reaching gain K1 [rad/s^2] (0 = unbounded)
  double reach_max2 = 0.0;            ///< bound on the row-2 reaching gain K2 [m/s^2] (0 = unbounded)
  double equivalent_bandwidth = 5.0;  ///< low-pass corner of the elastic terms in v [Hz] (0 = unfiltered)
  double drift_bandwidth = 5.0;       ///< corner of the one-step drift correction d [Hz] (0 = off)
  double root_damping = 0.0;          ///< k_b [rad/(s N m)]: e1 tracks thd_r + k_b EI (l w'''(l) + w''(0)) (0 = off)
  /// g_max: bound on the per-sample layer gain g_i = T K_i / zeta_i of the implicit map; the
  /// layer of row i is widened to max(zeta_i, T K_i / g_max), so that e_i^+ = e_i / (1 + g) with
  /// g <= g_max inside it (docs/mpoc-implicit.md, "The sampled layer gain"); 0 = unbounded
  double layer_gain_max = 0.5;
};

/// The declared range of each numeric controller.mpoc.* key used by both forms of the law:
/// f(range, value) for every one.
template <class F>
void visit_ranges(const MpocSettings& s, F&& f) {
  f(above("controller.mpoc.lambda_theta", 0), s.lambda_theta);
  f(above("controller.mpoc.lambda_omega", 0), s.lambda_omega);
  f(at_least("controller.mpoc.c_f", 0), s.c_f);
  f(at_least("controller.mpoc.c_delta1", 0), s.c_delta1);
  f(at_least("controller.mpoc.c_delta2", 0), s.c_delta2);
  f(at_least("controller.mpoc.zeta1", 0), s.zeta1);
  f(at_least("controller.mpoc.zeta2", 0), s.zeta2);
  f(at_least("controller.mpoc.d_tau_bound", 0), s.d_tau_bound);
  f(at_least("controller.mpoc.d_F_bound", 0), s.d_F_bound);
  const char* gain_keys[4] = {"controller.mpoc.adaptation.gain_M", "controller.mpoc.adaptation.gain_s1",
                              "controller.mpoc.adaptation.gain_s2", "controller.mpoc.adaptation.gain_m"};
  for (int i = 0; i < 4; ++i) f(at_least(gain_keys[i], 0), s.adaptation.gain[i]);
  f(Range{"controller.mpoc.adaptation.lower", 0, 1, true, false, "a fraction of the nominal value"}, s.adaptation.lower);
  f(at_least("controller.mpoc.adaptation.upper", 1, "a multiple of the nominal value"), s.adaptation.upper);
}

/// The declared range of each key that acts only in the implicit form (docs/mpoc-implicit.md).
template <class F>
void visit_implicit_ranges(const MpocSettings& s, F&& f) {
  f(at_least("controller.mpoc.reach_min1", 0, "0: none"), s.reach_min1);
  f(at_least("controller.mpoc.reach_min2", 0, "0: none"), s.reach_min2);
  f(at_least("controller.mpoc.reach_max1", 0, "0: unbounded"), s.reach_max1);
  f(at_least("controller.mpoc.reach_max2", 0, "0: unbounded"), s.reach_max2);
  f(at_least("controller.mpoc.equivalent_bandwidth", 0, "0: unfiltered"), s.equivalent_bandwidth);
  f(at_least("controller.mpoc.drift_bandwidth", 0, "0: no drift correction"), s.drift_bandwidth);
  f(finite("controller.mpoc.root_damping"), s.root_damping);
  f(at_least("controller.mpoc.layer_gain_max", 0, "0: unbounded"), s.layer_gain_max);
}

/// The MPOC's rules between keys, written once (as visit_ranges for one key's range):
/// validate_mpoc_settings throws on the first broken one, and the configuration validator
/// (src/io/config/validation.cpp) reports it with the file's value. f(key, holds, what the key
/// must be, the key's value).
template <class F>
void visit_mpoc_rules(const MpocSettings& s, F&& f) {
  const bool tanh = s.regularization == Regularization::Tanh;
  f("controller.mpoc.zeta1", !tanh || s.zeta1 > 0, "must be > 0 with regularization 'tanh'", s.zeta1);
  f("controller.mpoc.zeta2", !tanh || s.zeta2 > 0, "must be > 0 with regularization 'tanh'", s.zeta2);
  f("controller.mpoc.reach_max1", s.reach_max1 == 0 || s.reach_max1 >= s.reach_min1, "must be 0 (unbounded) or >= reach_min1",
    s.reach_max1);
  f("controller.mpoc.reach_max2", s.reach_max2 == 0 || s.reach_max2 >= s.reach_min2, "must be 0 (unbounded) or >= reach_min2",
    s.reach_max2);
}

/// Throws std::invalid_argument naming the config key.
inline void validate_mpoc_settings(const MpocSettings& s) {
  visit_ranges(s, CheckRange{});
  if (s.discretization == MpocDiscretization::Implicit) visit_implicit_ranges(s, CheckRange{});
  visit_mpoc_rules(s, [](const char* key, bool holds, const char* rule, double v) {
    if (!holds) throw std::invalid_argument(std::string(key) + " " + rule + " (got " + shortest_number(v) + ")");
  });
  validate_fault_limits(s.limits);
  if (s.discretization == MpocDiscretization::Implicit && s.regularization == Regularization::Tanh)
    throw std::invalid_argument("controller.mpoc.regularization 'tanh' needs controller.mpoc.discretization 'explicit' "
                                "(the implicit layer is the saturation or the set-valued sign)");
}

}  // namespace flexarm
