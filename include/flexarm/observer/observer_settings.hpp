#pragma once
/// @file observer_settings.hpp
/// The observers' settings (observer.*) and their declared ranges, apart from the observers
/// (observer/pde_observer.hpp, observer/modal_observer.hpp): what the configuration needs.
#include "flexarm/numerics/ranges.hpp"
#include "flexarm/sensors/measurement_limits.hpp"

namespace flexarm {

/// Observer settings (config keys observer.*).
struct ObserverSettings {
  double kp = 2500.0;            ///< observer.kp [1/s^2]: tip position injection gain
  double kd = 100.0;             ///< observer.kd [1/s]: tip velocity injection gain
  bool thdd_from_model = true;   ///< observer.joint_acceleration: model (eq. 21, Table 2 ix) | measured
  double rho_inf = 0.5;          ///< observer.rho_inf: generalised-alpha high-frequency damping in [0, 1]
  int substeps = 1;              ///< observer.substeps: integration steps per sample period (inputs held)
  /// observer.injection: pd (u_ob = -kp z(l) - kd z_t(l), implicit) | paper (our reading of (31)-(32)
  /// with Section 5's decision variables, explicit; docs/observer.md)
  bool paper_injection = false;
  double epsilon = 0.1;          ///< observer.epsilon [m/s]: boundary layer of the paper variant's 1/z_t(l) term
  FaultLimits limits{};          ///< faults.*: measurements outside are rejected, an estimate outside is Diverged
  int modes = 4;                 ///< observer.modes: mode shapes of the modal observer (Remark 7); unused by the PDE observer
};

/// The declared range of each numeric observer.* key (observer.modes depends on the grid: the
/// modal observer checks it): f(range, value) for every one.
template <class F>
void visit_ranges(const ObserverSettings& s, F&& f) {
  f(at_least("observer.kp", 0), s.kp);
  f(at_least("observer.kd", 0), s.kd);
  f(closed("observer.rho_inf", 0, 1), s.rho_inf);
  f(closed("observer.substeps", 1, 1000), s.substeps);
  f(above("observer.epsilon", 0), s.epsilon);
}

/// observer.modes: 1 to the grid's unknown nodes.
inline Range observer_modes_range(int nodes) { return closed("observer.modes", 1, nodes, "the unknown nodes"); }

}  // namespace flexarm
