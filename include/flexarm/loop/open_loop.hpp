#pragma once
/// @file open_loop.hpp
/// controller.type: none as a controller block (the shape of control/controller.hpp): the
/// command is a known function of time, not of the measurement - constant inputs.tau/F_b, an
/// input table (inputs.file) or an excitation (inputs.type chirp | multisine).
///  - inputs : the sample time (measurement and estimate unused);
///  - state  : none;
///  - outputs: (tau, F_b) at t.
/// configure() copies the schedule (allocates); step() is noexcept and allocation-free.
#include <optional>

#include "flexarm/control/controller.hpp"
#include "flexarm/control/excitation.hpp"
#include "flexarm/io/input_table.hpp"

namespace flexarm {

struct OpenLoopSettings {
  double tau = 0, F_b = 0;               ///< inputs.tau, inputs.F_b (constant, or the excitation's offset)
  InputTable table;                      ///< inputs.file (used when not empty)
  std::optional<Excitation> excitation;  ///< inputs.type chirp | multisine (takes precedence)
};

class OpenLoopController {
 public:
  using Settings = OpenLoopSettings;
  using Output = ControlCommand;

  /// Not RT.
  void configure(const OpenLoopSettings& s, double /*T*/) { s_ = s; }
  /// RT-safe (no state).
  void reset() noexcept {}
  /// RT-safe.
  template <typename Scalar, int N>
  ControlCommand step(const ControllerInput<Scalar, N>& in) const noexcept {
    return at(in.t);
  }
  /// The command at time t. RT-safe.
  ControlCommand at(double t) const noexcept {
    ControlCommand c;
    if (s_.excitation) {
      s_.excitation->at(t, c.tau, c.F_b);
    } else if (!s_.table.empty()) {
      s_.table.at(t, c.tau, c.F_b);
    } else {
      c.tau = s_.tau;
      c.F_b = s_.F_b;
    }
    return c;
  }

 private:
  OpenLoopSettings s_;
};

}  // namespace flexarm
