#pragma once
/// @file pds_settings.hpp
/// The PDS gains (controller.pds.*), apart from the law (control/pds.hpp).

namespace flexarm {

/// PDS gains (controller.pds.*). The block checks no invariant of its own: any finite gains
/// give a law (validation of ranges is the config loader's).
struct PdsSettings {
  double kp = 50000, kd = 2000, ki = 0;    ///< controller.pds.kp, kd, ki (hub)
  double kpw = 50000, kdw = 2000, ksw = 5; ///< controller.pds.kpw, kdw, ksw (tip)
};

}  // namespace flexarm
