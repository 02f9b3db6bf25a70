#pragma once
/// @file arm_server.hpp
/// The arm's side of the UDP arm link (loop/udp_arm.hpp is the control loop's): flexarm-sim
/// serve-arm plays the simulated arm of a configuration for a control loop in another process.
/// Needs the plant (SUNDIALS) and the configuration: in the full flexarm library, not flexarm_rt.
#include <functional>

#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/loop/udp_arm.hpp"

namespace flexarm {

struct ArmServerSettings {
  int port = 0;                  ///< the UDP port on 127.0.0.1 (0: an ephemeral one, see on_listening)
  long samples = 0;              ///< stop after this many samples (0: when the loop goes quiet)
  double command_timeout = 0.1;  ///< how long each sample waits for its command [s]
  double start_timeout = 30;     ///< how long to wait for the loop's hello [s]
  double quiet_stop = 1.0;       ///< stop after this long without any command [s]
};
struct ArmServerReport {
  int port = 0;
  long samples = 0;   ///< samples served (measurements sent, plant advanced)
  long commands = 0;  ///< samples whose command arrived
  long missing = 0;   ///< samples without their command: the last command held
  long stale = 0;     ///< commands of other samples, discarded
  long malformed = 0; ///< packets that failed parse() or were not commands
};

/// The simulated arm of cfg (SimulatedArm, loop/arm_loop.hpp) served on 127.0.0.1: waits for a
/// hello, then per sample sends the measurement, waits command_timeout for the command of that
/// sample (a missing one: the last command is held, counted), advances the plant. Calls
/// on_listening(port) once the socket is bound. Throws std::invalid_argument (config) or
/// std::runtime_error (socket, no hello, plant failure). Not RT.
ArmServerReport serve_arm(const SimulationConfig& cfg, const ArmServerSettings& s,
                          const std::function<void(int port)>& on_listening);

}  // namespace flexarm
