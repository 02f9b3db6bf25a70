#pragma once
/// @file arm.hpp
/// The arm seen from the control loop (docs/embedding.md, "The arm interface"): read the sensors
/// at a sample, write the command held over the period, then let the period pass.
///
/// A virtual interface, not CRTP or a std::variant: the arm is chosen at run time (flexarm-rt
/// --arm sim | udp://...), its implementations live in different places (the simulated arm needs
/// the Plant, the UDP arm only POSIX sockets) and a user's own arm (a real drive) must be
/// addable without touching the library. The cost, one indirect call per read and write, is a
/// few nanoseconds next to a sample of microseconds (docs/embedding.md, "What each call costs").
#include <cstdint>

#include "flexarm/sensors/measurement.hpp"

namespace flexarm {

/// What went wrong on an arm's link, counted by kind (all zero for the simulated arm).
struct ArmFaultCounts {
  long missed = 0;       ///< samples without their measurement (timeout): the loop got NaN -> safe command
  long stale = 0;        ///< packets of an earlier sample (duplicated or late), discarded
  long skipped = 0;      ///< samples jumped over when a newer measurement arrived (lost or reordered)
  long malformed = 0;    ///< packets that failed the check (size, magic, version, kind, checksum, non-finite)
  long send_failed = 0;  ///< commands the socket refused
  long total() const noexcept { return missed + stale + skipped + malformed + send_failed; }
};

class Arm {
 public:
  virtual ~Arm() = default;
  /// The measurement of the current sample into m, its sample time into t. Returns false when
  /// there is none (a fault, counted in faults()): m is then all NaN, so that the real-time path
  /// returns its safe command and the observer rejects the sample (docs/embedding.md, "Faults"),
  /// and t is the expected sample time. RT: noexcept, no allocation.
  virtual bool read(Measurement& m, double& t) noexcept = 0;
  /// The command (tau [N m], F_b [N]) to hold over the period of the last read. RT: noexcept, no allocation.
  virtual void write(double tau, double F_b) noexcept = 0;
  /// The period passes: the simulated arm integrates over it; a remote or real arm does nothing
  /// (its time passes by itself). Not RT: may throw (the plant's integration errors).
  virtual void advance() {}
  /// The link's faults so far. RT.
  virtual ArmFaultCounts faults() const noexcept { return {}; }
};

/// A measurement that every real-time block rejects: all channels NaN. RT.
inline Measurement missing_measurement() noexcept {
  Measurement m;
  m.theta = m.theta_d = m.w_tip = m.w_tip_d = m.w3_tip = m.theta_dd = std::nan("");
  return m;
}

}  // namespace flexarm
