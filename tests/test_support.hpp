#pragma once
// Small helpers shared by the tests.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "flexarm/control/pds.hpp"
#include "flexarm/loop/continuous_pds.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/metrics.hpp"
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/plant/plant.hpp"

namespace flexarm::test_support {

inline constexpr double kPi = 3.14159265358979323846;

/// IDA at a tight tolerance (atol = rtol / 100): the plant tests' reference integrator settings.
inline IntegratorSettings tight(double rtol = 1e-8) {
  IntegratorSettings s;
  s.rtol = rtol;
  s.atol = rtol * 1e-2;
  return s;
}

/// One channel's anti-alias filter (sensors.filter.<channel>.*).
inline AnalogFilterSettings analog_filter(AnalogFilterType type, int order, double fc) {
  AnalogFilterSettings s;
  s.type = type;
  s.order = order;
  s.cutoff_hz = fc;
  return s;
}

/// The plant alone: open loop, gravity on, from rest at theta = 0, tau and F_b held (controller
/// none, no observer), t_end simulated (the fast-plant accuracy scenarios).
inline SimulationConfig open_loop(double tau, double F_b, double t_end) {
  SimulationConfig c;
  c.controller = ControllerKind::None;
  c.observer.type = ObserverKind::None;
  c.inputs.tau = tau;
  c.inputs.F_b = F_b;
  c.t_end = t_end;
  return c;
}

/// The prescribed-hub spin-up (Kane, Ryan and Banerjee: 20 rad/s reached in 0.2 s), the plant
/// alone, t_end simulated.
inline SimulationConfig spin_up(double t_end) {
  SimulationConfig c = open_loop(0, 0, t_end);
  c.hub = HubMode::Prescribed;
  c.reference.type = Reference::Type::SpinUp;
  c.reference.spin_rate = 20.0;
  c.reference.spin_time = 0.2;
  return c;
}

/// The sampled PDS on the hub only (kp = 200, kd = 5, tip gains 0: the zero-order hold at
/// T = 1 ms is stable; docs/pds-sampling.md), no observer, t_end simulated.
inline SimulationConfig sampled_hub_pds(double t_end) {
  SimulationConfig c;
  c.observer.type = ObserverKind::None;
  c.pds.continuous = false;
  c.pds.kp = 200;
  c.pds.kd = 5;
  c.pds.kpw = c.pds.kdw = c.pds.ksw = 0;
  c.t_end = t_end;
  return c;
}

/// The IDA reference of a scenario: rtol 1e-10, atol 1e-12, BDF orders up to max_order (5: the
/// converged plant of the exponential-plant tests; the plant's default cap 2 is 1.4e-6 rad off
/// in 1 s of free fall, docs/fast-plant.md).
inline SimulationConfig ida_reference(SimulationConfig c, int max_order = 2) {
  c.integrator.type = IntegratorType::Ida;
  c.integrator.rtol = 1e-10;
  c.integrator.atol = 1e-12;
  c.integrator.max_order = max_order;
  return c;
}

/// One line of a trajectory comparison (loop/metrics.hpp trajectory_error).
inline void print_error(const char* what, const TrajectoryError& e) {
  std::printf("%-38s max err theta %.3e rad, w(l) %.3e m (%.5f %% of peak %.3e), tau %.3e N m\n", what, e.theta, e.w_tip,
              100 * e.w_tip / e.w_tip_peak, e.w_tip_peak, e.tau);
}

/// A fresh directory under the gtest temp dir.
inline std::filesystem::path make_temp_dir(const std::string& tag) {
  std::string tmpl = (std::filesystem::path(::testing::TempDir()) / ("flexarm_" + tag + "_XXXXXX")).string();
  char* d = ::mkdtemp(tmpl.data());
  if (!d) throw std::runtime_error("mkdtemp failed");
  return std::filesystem::path(d);
}

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream o(p);
  o << text;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Single-quote a string for /bin/sh.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Exit code and output of a command-line run.
struct CommandResult {
  int code = -1;
  std::string out, err;
};

/// Runs `BINARY ARGS` in directory dir (stdin closed), capturing stdout and stderr.
inline CommandResult run_binary(const std::filesystem::path& dir, const std::string& binary, const std::string& args) {
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = "cd " + shell_quote(dir.string()) + " && " + shell_quote(binary) + " " + args + " >" +
                          shell_quote(out.string()) + " 2>" + shell_quote(err.string()) + " </dev/null";
  const int st = std::system(cmd.c_str());
  CommandResult r;
  r.code = (st != -1 && WIFEXITED(st)) ? WEXITSTATUS(st) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// Smooth open-loop inputs evaluated inside the plant residual (no ZOH restarts):
/// tau = a0 + a sin(wa t), F_b = b cos(wb t).
struct SmoothInputs : ContinuousFeedback {
  SmoothInputs(double a0_, double a_, double wa_, double b_, double wb_) : a0(a0_), a(a_), wa(wa_), b(b_), wb(wb_) {}
  void inputs(double t, const Eigen::Ref<const Eigen::VectorXd>&, double& tau, double& F, double*, double*) override {
    tau = a0 + a * std::sin(wa * t);
    F = b * std::cos(wb * t);
  }
  double a0, a, wa, b, wb;
};

/// The paper's PDS loop (default config: continuous PDS, paper gains and reference) with the
/// plant started on the reference, theta(0) = a_r, at rest (undeformed unless w0 is given).
struct PdsRig {
  explicit PdsRig(const Eigen::VectorXd* w0 = nullptr)
      : cfg(started_on_reference()), model(cfg.plant), op(make_operator(cfg)), plant(model, op, cfg.integrator),
        ref(make_reference(cfg.reference)), law(cfg.pds, ref, plant) {
    plant.set_feedback(&law);
    if (w0)
      plant.set_state(0.0, cfg.theta0, 0.0, *w0, Eigen::VectorXd::Zero(op.dofs()));
    else
      plant.set_state(0.0, cfg.theta0, 0.0);
  }
  static SimulationConfig started_on_reference() {
    SimulationConfig c;
    c.theta0 = c.reference.amplitude;
    return c;
  }
  SimulationConfig cfg;
  Model model;
  SpatialOperator<double> op;
  Plant plant;
  Reference ref;
  ContinuousPds law;
};

/// Free motion from rest at theta = 0 with zero inputs (gravity only): the largest deviation of
/// the plant's total energy from its initial value and the largest kinetic energy over `steps`
/// advances of dt (energy conservation tests).
struct EnergyDrift {
  double max_dev = 0, max_kin = 0;
};
inline EnergyDrift free_motion_energy_drift(Plant& plant, int steps, double dt) {
  plant.set_state(0.0, 0.0, 0.0);
  plant.set_inputs({});
  const double E0 = plant.energy();
  EnergyDrift d;
  for (int k = 0; k < steps; ++k) {
    plant.advance(dt);
    d.max_dev = std::max(d.max_dev, std::abs(plant.energy() - E0));
    d.max_kin = std::max(d.max_kin, plant.kinetic_energy());
  }
  return d;
}

}  // namespace flexarm::test_support
