#pragma once
/// @file parameters.hpp
/// Physical parameters of the single-link flexible arm (paper Table 3) and their validation.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace flexarm {

/// Error raised when a parameter is outside its physical range. what() names the parameter.
class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Plain parameter record with the paper's Table 3 defaults (SI units).
struct Parameters {
  double rho_A = 2.34;       ///< linear density rho*A [kg/m]
  double EI = 4.5e3;         ///< bending stiffness [N m^2]
  double length = 1.0;       ///< beam length l [m]
  double tip_mass = 2.0;     ///< payload M [kg]
  double hub_inertia = 0.01; ///< hub inertia I_h [kg m^2]
  double gravity = 9.81;     ///< gravitational acceleration g [m/s^2] (0 switches gravity off)
  // Model extensions beyond the paper (issue 9, docs/model.md). All off by default: the paper's model.
  bool distributed_gravity = false;   ///< plant.distributed_gravity: rho A g cos(theta) in (12) and its potential
  double kelvin_voigt = 0.0;          ///< plant.kelvin_voigt c_kv [s]: bending moment EI (w'' + c_kv w_t'') (0 = off)
  double air_damping = 0.0;           ///< plant.air_damping c_a [N s/m^2]: viscous force c_a w_t per unit length (0 = off)
  bool geometric_stiffening = false;  ///< plant.geometric_stiffening: centrifugal axial force on the bending (foreshortening)
  /// true when any extension is switched on
  bool has_extensions() const noexcept {
    return distributed_gravity || kelvin_voigt != 0.0 || air_damping != 0.0 || geometric_stiffening;
  }
};

/// Immutable, validated parameter model (Pinocchio-style `Model`): derived quantities are
/// computed once. Construction throws ParameterError naming the offending parameter.
class Model {
 public:
  /// @param allow_zero_tip_mass  true only for linear modal analysis (mu = 0 case);
  ///        the time-domain plant divides by M (s2 = EI/M) and needs M > 0.
  explicit Model(const Parameters& p = Parameters{}, bool allow_zero_tip_mass = false) : p_(p) {
    check(p.rho_A, "plant.rho_A", false);
    check(p.EI, "plant.EI", false);
    check(p.length, "plant.length", false);
    check(p.tip_mass, "plant.tip_mass", allow_zero_tip_mass);
    check(p.hub_inertia, "plant.hub_inertia", false);
    if (!std::isfinite(p.gravity) || p.gravity < 0.0)
      throw ParameterError("plant.gravity must be finite and >= 0 (got " + fmt(p.gravity) + ")");
    check(p.kelvin_voigt, "plant.kelvin_voigt", true);
    check(p.air_damping, "plant.air_damping", true);
  }
  const Parameters& parameters() const noexcept { return p_; }
  double rho_A() const noexcept { return p_.rho_A; }
  double EI() const noexcept { return p_.EI; }
  double length() const noexcept { return p_.length; }
  double tip_mass() const noexcept { return p_.tip_mass; }
  double hub_inertia() const noexcept { return p_.hub_inertia; }
  double gravity() const noexcept { return p_.gravity; }
  bool distributed_gravity() const noexcept { return p_.distributed_gravity; }
  double kelvin_voigt() const noexcept { return p_.kelvin_voigt; }
  double air_damping() const noexcept { return p_.air_damping; }
  bool geometric_stiffening() const noexcept { return p_.geometric_stiffening; }
  /// beam mass m = rho A l
  double beam_mass() const noexcept { return p_.rho_A * p_.length; }
  /// s1 = EI / (rho A)
  double s1() const noexcept { return p_.EI / p_.rho_A; }
  /// s2 = EI / M
  double s2() const noexcept { return p_.EI / p_.tip_mass; }
  /// mass ratio mu = M / (rho A l)
  double mass_ratio() const noexcept { return p_.tip_mass / beam_mass(); }
  /// rigid inertia about the hub: I_h + rho A l^3 / 3 + M l^2
  double rigid_inertia() const noexcept {
    const double l = p_.length;
    return p_.hub_inertia + p_.rho_A * l * l * l / 3.0 + p_.tip_mass * l * l;
  }

 private:
  static std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }
  static void check(double v, const char* name, bool allow_zero) {
    if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0))
      throw ParameterError(std::string(name) + (allow_zero ? " must be finite and >= 0" : " must be finite and > 0") +
                           " (got " + fmt(v) + ")");
  }
  Parameters p_;
};

}  // namespace flexarm
