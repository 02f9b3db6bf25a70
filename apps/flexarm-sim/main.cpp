// flexarm-sim: command line front end of the flexarm library (docs/config.md).
//
//   flexarm-sim run CONFIG.yaml -o OUT.csv [--set key=value]... [--profile FILE.csv]
//   flexarm-sim modes CONFIG.yaml [--count K] [-o FILE.csv] [--set key=value]...
//   flexarm-sim identify CONFIG.yaml --data RUN.csv -o FITTED.yaml [--fit EI,rho_A,...] [--use-w3]
//               [--loss none|huber|cauchy] [--loss-scale X] [--set key=value]...
//   flexarm-sim sweep SPEC.yaml -d OUTDIR [--jobs N] [--shard K/N] [--resume]   (docs/sweeps.md)
//   flexarm-sim merge OUTDIR_OR_SUMMARY... -o summary.csv [--stats stats.csv]
//   flexarm-sim stats OUTDIR_OR_SUMMARY... [-o stats.csv]
//   flexarm-sim analyze CONFIG.yaml [-o FILE.csv] [--set key=value]...   (linear analysis of a sampled loop)
//   flexarm-sim validate CONFIG.yaml [--set key=value]...   (prints the resolved config)
//   flexarm-sim serve-arm CONFIG.yaml [--port P] [--samples N]   (the simulated arm over UDP, serve_arm.cpp)
//   flexarm-sim --version | --help
//
// Exit codes: 0 success, 1 command line error, 2 configuration error, 3 run-time error
// (integration failure, I/O); identify: 2 also for data-file errors, 4 when the fit finished but
// a parameter is not identifiable (the fitted file is written). On failure no output file is created (CsvWriter writes to
// <file>.tmp and renames only after the run completed; on SIGINT/SIGTERM/SIGHUP the .tmp files
// are removed before the process ends). docs/hardening.md lists every code.
#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/csv_writer.hpp"
#include "flexarm/io/run_output.hpp"
#include "flexarm/io/sweep.hpp"
#include "flexarm/identify/identification.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/linear_analysis.hpp"
#include "flexarm/loop/metrics.hpp"
#include "flexarm/model/parameters.hpp"
#include "flexarm/plant/plant.hpp"

#ifndef FLEXARM_VERSION
#define FLEXARM_VERSION "0.1.0"
#endif

CLI::App* add_serve_arm_subcommand(CLI::App& app);  // serve_arm.cpp
int cmd_serve_arm();

namespace {

constexpr int kExitUsage = 1;
constexpr int kExitConfig = 2;
constexpr int kExitRuntime = 3;

struct RunOptions {
  std::string config, output, profile, summary;
  std::vector<std::string> overrides;
};

struct ModesOptions {
  std::string config, output;
  int count = 6;
  std::vector<std::string> overrides;
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// the configuration's warnings (config_warnings), one line each on stderr
void print_warnings(const flexarm::SimulationConfig& cfg) {
  for (const std::string& w : flexarm::config_warnings(cfg)) std::cerr << "flexarm-sim: warning: " << w << "\n";
}

int cmd_run(const RunOptions& o) {
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, o.overrides);
  print_warnings(cfg);
  // the outputs are opened before the (possibly long) run, so that a bad path fails at once
  const flexarm::RunOutcome r = flexarm::run_to_csv(cfg, {o.output, o.profile, o.summary});
  const flexarm::Metrics& m = r.metrics;
  std::cout << "flexarm-sim: wrote " << r.rows << " rows to " << o.output;
  if (!o.profile.empty()) std::cout << " and " << r.profile_rows << " profile rows to " << o.profile;
  std::cout << " (simulated " << fmt("%.6g", r.t_last) << " s in " << fmt("%.3f", r.wall_s) << " s wall time)\n";
  // the paper's error measures (Table 4 / Figure 6; NaN where a quantity does not exist)
  std::cout << "metrics on [" << fmt("%g", cfg.metrics.t_from) << ", " << fmt("%g", cfg.metrics.t_to) << "] s (" << m.samples
            << " samples): ATEM e1 " << fmt("%.4g", m.atem_e1) << ", ATEM theta-theta_r " << fmt("%.4g", m.atem_theta)
            << " rad, ATEM w_hat(l) " << fmt("%.4g", m.atem_w_tip_hat) << " m, ATEM w(l) " << fmt("%.4g", m.atem_w_tip)
            << " m, MIM tau " << fmt("%.5g", m.mim_tau) << " N m, MIM F_b " << fmt("%.5g", m.mim_F_b) << " N; t_c "
            << fmt("%.4g", m.t_c) << " s, max |tau| on (0, t_c] " << fmt("%.5g", m.mim_tau_tc) << " N m; whole beam: max |w(xi, t)| "
            << fmt("%.4g", m.max_w_beam) << " m, mean of max_xi |w| " << fmt("%.4g", m.atem_w_beam) << " m\n";
  if (!o.summary.empty()) std::cout << "flexarm-sim: wrote the metrics to " << o.summary << "\n";
  return 0;
}

int cmd_modes(const ModesOptions& o) {
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, o.overrides);
  const std::vector<flexarm::ModeFrequency> modes = flexarm::compute_modes(cfg, o.count);
  std::unique_ptr<flexarm::CsvWriter> csv;
  if (!o.output.empty())
    csv = std::make_unique<flexarm::CsvWriter>(o.output, std::vector<std::string>{"mode", "clamped_rad_s", "free_hub_rad_s"});
  const double two_pi = 6.283185307179586;
  std::printf("Natural frequencies at rest (%s, N = %d)\n", flexarm::config_value(cfg, "discretization.method").c_str(), cfg.discretization.nodes);
  std::printf("%4s  %18s  %14s  %18s  %14s\n", "mode", "clamped [rad/s]", "clamped [Hz]", "free hub [rad/s]", "free hub [Hz]");
  for (std::size_t k = 0; k < modes.size(); ++k) {
    const auto& m = modes[k];
    std::printf("%4zu  %18.10g  %14.8g  %18.10g  %14.8g\n", k + 1, m.clamped, m.clamped / two_pi, m.free_hub,
                m.free_hub / two_pi);
    if (csv) csv->row({static_cast<double>(k + 1), m.clamped, m.free_hub});
  }
  if (csv) {
    csv->commit();
    std::printf("flexarm-sim: wrote %zu modes to %s\n", modes.size(), o.output.c_str());
  }
  return 0;
}

// ---- analyze (docs/lqg.md, "Linear analysis") ------------------------------------------------
struct AnalyzeOptions {
  std::string config, output;
  double growth_tolerance = 0;
  bool finite_difference = false;
  std::vector<std::string> overrides;
};

int cmd_analyze(const AnalyzeOptions& o) {
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, o.overrides);
  const flexarm::LoopAnalysis a = flexarm::analyze_sampled_loop(
      cfg, o.growth_tolerance,
      o.finite_difference ? flexarm::ControllerLinearization::FiniteDifference : flexarm::ControllerLinearization::Auto);
  const double nan = std::nan("");
  // a margin of an unstable loop does not exist: NaN in the CSV, "undefined" in the text
  auto margin = [&](double v) { return a.margins_defined ? v : nan; };
  auto scanned = [&](double v) { return a.scans_defined ? v : nan; };
  auto arm_mode = [&](int k) -> const flexarm::LoopAnalysis::ArmMode* {
    return k >= 0 && k < static_cast<int>(a.arm_modes.size()) ? &a.arm_modes[std::size_t(k)] : nullptr;
  };
  // one CSV row: the headline numbers, the parameter ranges and the first six closed-loop modes
  std::vector<std::string> head = {"T", "spectral_radius", "disk_margin", "disk_gain_low", "disk_gain_high", "disk_phase_deg",
                                   "delay_margin_s", "disk_freq_hz", "disk_margin_tau", "disk_freq_tau_hz",
                                   "disk_margin_F", "disk_freq_F_hz", "multiloop_disk_margin", "multiloop_disk_freq_hz"};
  std::vector<double> vals = {cfg.sampling_period, a.spectral_radius, margin(a.disk_margin), margin(a.disk_gain_low),
                              margin(a.disk_gain_high), margin(a.disk_phase_deg), scanned(a.delay_margin),
                              margin(a.disk_freq_hz), margin(a.loop_disk_margin[0]), margin(a.loop_disk_freq_hz[0]),
                              margin(a.loop_disk_margin[1]), margin(a.loop_disk_freq_hz[1]),
                              margin(a.multiloop_disk_margin), margin(a.multiloop_disk_freq_hz)};
  const char* short_names[4] = {"tip_mass", "EI", "rho_A", "hub_inertia"};
  for (std::size_t k = 0; k < a.ranges.size() && k < 4; ++k) {
    head.push_back(std::string(short_names[k]) + "_low");
    head.push_back(std::string(short_names[k]) + "_high");
    vals.push_back(scanned(a.ranges[k].low));
    vals.push_back(scanned(a.ranges[k].high));
  }
  for (std::size_t k = 0; k < 6; ++k) {
    head.push_back("mode" + std::to_string(k + 1) + "_hz");
    head.push_back("mode" + std::to_string(k + 1) + "_damping");
    vals.push_back(k < a.modes.size() ? a.modes[k].freq_hz : nan);
    vals.push_back(k < a.modes.size() ? a.modes[k].damping : nan);
  }
  // the implicit MPOC's loaded regime (NaN for the other controllers)
  head.push_back("loaded_spectral_radius");
  head.push_back("loaded_worst_hz");
  vals.push_back(a.has_loaded ? a.loaded_spectral_radius : nan);
  vals.push_back(a.has_loaded ? a.loaded_worst_mode.freq_hz : nan);
  // the arm's damping: the keys, its first four free-hub modes and the modes nearest to the worst
  // closed-loop mode and to the multiloop disk margin's frequency (1-based mode number, NaN if none)
  head.insert(head.end(), {"kelvin_voigt", "air_damping"});
  vals.insert(vals.end(), {a.kelvin_voigt, a.air_damping});
  for (int k = 0; k < 4; ++k) {
    head.push_back("arm_mode" + std::to_string(k + 1) + "_hz");
    head.push_back("arm_mode" + std::to_string(k + 1) + "_damping");
    const auto* m = arm_mode(k);
    vals.push_back(m ? m->freq_hz : nan);
    vals.push_back(m ? m->damping : nan);
  }
  // the sensors' anti-alias filters in the analysed loop: type code (0 none, 1 butterworth,
  // 2 bessel), order and cut-off per channel (NaN for none)
  head.push_back("filter_states");
  vals.push_back(a.filter_states);
  for (int k = 0; k < flexarm::kSensorChannels; ++k) {
    const auto& f = a.filters[k];
    const std::string ch = std::string("filter_") + flexarm::sensor_channel_name(k);
    head.insert(head.end(), {ch + "_type", ch + "_order", ch + "_hz"});
    vals.insert(vals.end(), {double(static_cast<int>(f.type)), f.active() ? double(f.order) : nan, f.active() ? f.cutoff_hz : nan});
  }
  const auto* wm = arm_mode(a.worst_mode_arm_mode);
  const auto* dmm = arm_mode(a.disk_arm_mode);
  const auto* lm = arm_mode(a.loaded_arm_mode);
  head.insert(head.end(), {"worst_mode_arm_mode", "worst_mode_arm_hz", "worst_mode_arm_damping", "disk_arm_mode",
                           "disk_arm_hz", "disk_arm_damping", "loaded_arm_mode", "loaded_arm_hz", "loaded_arm_damping"});
  vals.insert(vals.end(), {wm ? a.worst_mode_arm_mode + 1.0 : nan, wm ? wm->freq_hz : nan, wm ? wm->damping : nan,
                           dmm ? a.disk_arm_mode + 1.0 : nan, dmm ? dmm->freq_hz : nan, dmm ? dmm->damping : nan,
                           lm ? a.loaded_arm_mode + 1.0 : nan, lm ? lm->freq_hz : nan, lm ? lm->damping : nan});
  std::unique_ptr<flexarm::CsvWriter> csv;
  if (!o.output.empty()) csv = std::make_unique<flexarm::CsvWriter>(o.output, head);

  std::printf("Sampled loop: controller %s, T = %g s, ", flexarm::config_value(cfg, "controller.type").c_str(),
              cfg.sampling_period);
  if (a.design_modes > 0) std::printf("design modes %d (rigid + flexible), ", a.design_modes);
  std::printf("plant modes %d (%s, N = %d)\n", a.plant_modes, flexarm::config_value(cfg, "discretization.method").c_str(),
              cfg.discretization.nodes);
  std::printf("controller: %d states, %s\n", a.controller_states,
              a.finite_difference ? "finite-difference linearisation of the real-time path at rest (docs/lqg.md)"
                                  : "analytic linear form");
  // the arm the margins are computed on: its damping (docs/lqg.md: the margins depend on it)
  const double fs = 1.0 / cfg.sampling_period;
  auto describe_arm_mode = [&](int k) {
    const auto* m = arm_mode(k);
    std::string d = "arm mode " + std::to_string(k + 1) + " at " + fmt("%.5g", m->freq_hz) + " Hz";
    if (m->freq_hz > 0.5 * fs) d += " (alias " + fmt("%.4g", fs - m->freq_hz) + " Hz)";
    return d + ", damping " + fmt("%.3g", 100 * m->damping) + " %";
  };
  std::printf("arm (simulated): plant.kelvin_voigt %g s, plant.air_damping %g N s/m^2; free-hub modes f_n (damping):",
              a.kelvin_voigt, a.air_damping);
  for (int k = 0; k < 6 && arm_mode(k); ++k)
    std::printf("%s %.5g Hz (%.3g %%)", k ? "," : "", a.arm_modes[std::size_t(k)].freq_hz,
                100 * a.arm_modes[std::size_t(k)].damping);
  std::printf("\n");
  std::printf("sensors: ");
  if (a.filter_states == 0) std::printf("ideal samplers (no anti-alias filter)");
  for (int k = 0, first = 1; k < flexarm::kSensorChannels; ++k) {
    const auto& f = a.filters[k];
    if (!f.active()) continue;
    std::printf("%s%s behind a %s order-%d low-pass at %g Hz", first ? "" : ", ", flexarm::sensor_channel_name(k),
                f.type == flexarm::AnalogFilterType::Bessel ? "Bessel" : "Butterworth", f.order, f.cutoff_hz);
    first = 0;
  }
  if (a.filter_states > 0) std::printf(" (%d filter states in the loop)", a.filter_states);
  std::printf("\n");
  std::printf("closed-loop spectral radius  %.9f  (%s)\n", a.spectral_radius, a.spectral_radius < 1 ? "stable" : "UNSTABLE");
  if (a.spectral_radius >= 1) std::printf("  worst mode grows by e in %.4g s\n", a.e_fold_s);
  if (!a.modes.empty()) {
    std::printf("largest |z| of a mode          %.9f at %.6g Hz (damping %.4g)", a.worst_mode.abs_z, a.worst_mode.freq_hz,
                a.worst_mode.damping);
    if (wm) std::printf("; nearest %s", describe_arm_mode(a.worst_mode_arm_mode).c_str());
    std::printf("\n");
  }
  if (a.has_loaded) {
    std::printf("loaded regime (both layer gains at layer_gain_max, as K = c_delta^2 |v| above the floors on the moving arm; "
                "docs/mpoc-implicit.md):\n  spectral radius %.9f  (%s), largest |z| at %.6g Hz (damping %.4g)",
                a.loaded_spectral_radius, a.loaded_spectral_radius < 1 ? "stable" : "UNSTABLE", a.loaded_worst_mode.freq_hz,
                a.loaded_worst_mode.damping);
    if (a.loaded_spectral_radius >= 1) std::printf(", grows by e in %.4g s", a.loaded_e_fold_s);
    if (arm_mode(a.loaded_arm_mode)) std::printf("; nearest %s", describe_arm_mode(a.loaded_arm_mode).c_str());
    std::printf("\n");
  }
  if (o.growth_tolerance > 0)
    std::printf("delay and parameter scans: stable = no mode growing by e in less than %g s (--growth-tolerance)\n",
                o.growth_tolerance);
  if (!a.modes.empty()) {
    std::printf("first closed-loop modes (s = log(z) / T):\n%4s %14s %12s %12s\n", "k", "f_n [Hz]", "damping", "|z|");
    const std::size_t nm = std::min<std::size_t>(a.modes.size(), 12);
    for (std::size_t k = 0; k < nm; ++k)
      std::printf("%4zu %14.6g %12.5g %12.9f\n", k + 1, a.modes[k].freq_hz, a.modes[k].damping, a.modes[k].abs_z);
  }
  const char* undefined = "undefined (loop unstable)";
  if (a.margins_defined) {
    std::printf("multiloop disk margin        %.4g  (both inputs at once, independent perturbations (mu); worst at %.4g Hz",
                a.multiloop_disk_margin, a.multiloop_disk_freq_hz);
    if (dmm) std::printf("; nearest %s", describe_arm_mode(a.disk_arm_mode).c_str());
    std::printf(")\n");
    std::printf("full-block disk margin alpha %.4g  (gain x[%.3g, %.3g], phase +-%.3g deg, both inputs at once, one full "
                "block: a lower bound of the multiloop one; worst at %.4g Hz)\n",
                a.disk_margin, a.disk_gain_low, a.disk_gain_high, a.disk_phase_deg, a.disk_freq_hz);
    std::printf("loop-at-a-time disk margin   tau %.4g (at %.4g Hz), F_b %.4g (at %.4g Hz)\n", a.loop_disk_margin[0],
                a.loop_disk_freq_hz[0], a.loop_disk_margin[1], a.loop_disk_freq_hz[1]);
  } else {
    std::printf("multiloop disk margin        %s\n", undefined);
    std::printf("full-block disk margin alpha %s\n", undefined);
    std::printf("loop-at-a-time disk margin   %s\n", undefined);
  }
  if (a.scans_defined) {
    std::printf("extra input delay tolerated  %.4g s%s%s\n", a.delay_margin,
                a.delay_margin >= a.delay_cap ? " (at least; the scan stops at 20 T)" : "",
                a.margins_defined ? "" : " (by the --growth-tolerance criterion)");
    std::printf("stable ranges (plant parameter x factor, the design unchanged; scan x%.2g..x%.2g%s):\n",
                a.ranges.empty() ? 0.0 : a.ranges[0].scan_low, a.ranges.empty() ? 0.0 : a.ranges[0].scan_high,
                a.margins_defined ? "" : ", by the --growth-tolerance criterion");
    for (const auto& r : a.ranges) std::printf("  %-18s x%.4g .. x%.4g\n", r.parameter.c_str(), r.low, r.high);
  } else {
    std::printf("extra input delay tolerated  %s\n", undefined);
    std::printf("stable ranges                %s\n", undefined);
  }
  if (csv) {
    csv->row(vals);
    csv->commit();
    std::printf("flexarm-sim: wrote the analysis to %s\n", o.output.c_str());
  }
  return 0;
}

// ---- validate (docs/hardening.md) ----------------------------------------------------------
struct ValidateOptions {
  std::string config;
  std::vector<std::string> overrides;
};

int cmd_validate(const ValidateOptions& o) {
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, o.overrides);
  print_warnings(cfg);
  std::cout << flexarm::dump_config(cfg);
  std::cerr << "flexarm-sim validate: " << o.config << " is valid\n";
  return 0;
}

int report(const char* what, int code) {
  std::cerr << "flexarm-sim: error: " << what << "\n";
  return code;
}

// ---- identify (docs/identification.md) -----------------------------------------------------
constexpr int kExitNotIdentifiable = 4;

struct IdentifyOptions {
  std::string config, data, output, fit, loss, loss_scale, init, starts, jobs;
  bool use_w3 = false;
  std::vector<std::string> overrides;
};

int cmd_identify(const IdentifyOptions& o) {
  // the flags are identify.* keys: the loader checks them and names them in messages
  std::vector<std::string> ov = o.overrides;
  if (!o.fit.empty()) ov.push_back("identify.fit=" + o.fit);
  if (!o.loss.empty()) ov.push_back("identify.loss=" + o.loss);
  if (!o.loss_scale.empty()) ov.push_back("identify.loss_scale=" + o.loss_scale);
  if (o.use_w3) ov.push_back("identify.use_w3=true");
  if (!o.init.empty()) ov.push_back("identify.init=" + o.init);
  if (!o.starts.empty()) ov.push_back("identify.starts=" + o.starts);
  if (!o.jobs.empty()) ov.push_back("identify.jobs=" + o.jobs);
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, ov);
  flexarm::RunData data;
  try {
    data = flexarm::read_run_data(o.data, cfg.identify.use_w3);
  } catch (const flexarm::DataError& e) {
    return report(e.what(), kExitConfig);
  }
  {  // fail on an unwritable output before the (long) fit; the probe file is removed at once
    const std::string probe = o.output + ".tmp";
    std::ofstream test(probe, std::ios::binary | std::ios::trunc);
    if (!test) throw std::runtime_error("cannot write '" + probe + "'");
    test.close();
    std::filesystem::remove(probe);
  }
  std::cout << "flexarm-sim identify: fitting " << cfg.identify.fit << " to " << o.data << " (" << data.t.size()
            << " samples, channels theta, w_tip" << (cfg.identify.use_w3 ? ", w3_tip" : "") << "; loss "
            << flexarm::config_value(cfg, "identify.loss") << ")\n"
            << std::flush;
  const flexarm::FitResult r = flexarm::fit_parameters(cfg, data);
  std::cout << r.brief_report << "\n" << flexarm::format_fit_report(r);
  flexarm::write_text_atomically(o.output, flexarm::fitted_config_yaml(cfg, r, o.data));
  std::cout << "flexarm-sim: wrote " << o.output << "\n";
  for (const auto& e : r.parameters)
    if (!e.identifiable)
      std::cerr << "flexarm-sim: warning: plant." << e.name << " is not identifiable from this data: " << e.note << "\n";
  for (const auto& w : r.warnings) std::cerr << "flexarm-sim: warning: " << w << "\n";
  return r.all_identifiable && r.warnings.empty() ? 0 : kExitNotIdentifiable;
}

CLI::App* add_identify_command(CLI::App& app, IdentifyOptions& io) {
  CLI::App* c = app.add_subcommand(
      "identify", "Fit plant parameters (Ceres, output error) to a recorded run and write the fitted config as YAML");
  c->add_option("config", io.config, "YAML configuration file (start values, identify.* settings)")->required();
  c->add_option("--data", io.data, "recorded run: CSV with t,tau,F_b,theta,w_tip (the output of flexarm-sim run)")->required();
  c->add_option("-o,--output", io.output, "fitted configuration (YAML; the input config with plant.* replaced)")->required();
  c->add_option("--fit", io.fit,
                "parameters to fit, comma-separated subset of " + flexarm::identifiable_parameter_list() + " (identify.fit)");
  c->add_option("--init", io.init, "start: frequency (from the measured modal frequencies) | config (identify.init)");
  c->add_option("--starts", io.starts, "number of starts, the best minimum is kept (identify.starts)");
  c->add_option("-j,--jobs", io.jobs, "starts fitted in parallel threads (identify.jobs)");
  c->add_flag("--use-w3", io.use_w3, "also fit the w3_tip column (identify.use_w3)");
  c->add_option("--loss", io.loss, "robust loss: none | huber | cauchy (identify.loss)");
  c->add_option("--loss-scale", io.loss_scale, "scale of the robust loss, normalised residual units (identify.loss_scale)");
  c->add_option("--set", io.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  c->footer("Exit codes: 0 ok, 1 command line error, 2 configuration or data-file error (no output), 3 run-time error,\n"
            "4 fitted and written, but a parameter is not identifiable from the data, another start ended in a different\n"
            "minimum of similar cost, or an estimate is at a bound. See docs/identification.md.");
  return c;
}


// ---- sweep / merge (docs/sweeps.md) --------------------------------------------------------
struct SweepCliOptions {
  std::string spec, outdir, shard;
  int jobs = 1;
  bool resume = false, dry_run = false;
};

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string output, stats;
};

struct StatsOptions {
  std::vector<std::string> inputs;
  std::string output;
};

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

int cmd_sweep(const SweepCliOptions& o) {
  flexarm::SweepOptions so;
  so.outdir = o.outdir;
  so.jobs = o.jobs;
  so.resume = o.resume;
  if (!o.shard.empty()) {
    int k = 0, n = 0;
    char tail = 0;
    if (std::sscanf(o.shard.c_str(), "%d/%d%c", &k, &n, &tail) != 2 || n < 1 || k < 1 || k > n)
      return report(("--shard '" + o.shard + "': expected K/N with 1 <= K <= N, e.g. --shard 2/4").c_str(), kExitUsage);
    so.shard_k = k;
    so.shard_n = n;
  }
  // everything is validated before anything is written
  const flexarm::SweepSpec spec = flexarm::load_sweep_spec(o.spec);
  const std::vector<flexarm::SweepCase> cases = flexarm::expand_sweep(spec);
  const std::vector<flexarm::SimulationConfig> configs = flexarm::load_sweep_configs(spec, cases);
  if (o.dry_run) {
    int mine = 0;
    for (const auto& c : cases) mine += c.index % so.shard_n == so.shard_k - 1;
    std::cout << "flexarm-sim sweep: " << o.spec << ": valid, " << cases.size() << " cases (" << spec.keys().size()
              << " swept keys)";
    if (so.shard_n > 1) std::cout << ", " << mine << " in shard " << so.shard_k << "/" << so.shard_n;
    std::cout << "; nothing run or written (--dry-run)\n";
    return 0;
  }
  const bool tty = ::isatty(2) != 0;
  std::cerr << "flexarm-sim sweep: " << cases.size() << " cases (" << spec.keys().size() << " swept keys)";
  if (so.shard_n > 1) std::cerr << ", shard " << so.shard_k << "/" << so.shard_n;
  std::cerr << ", " << so.jobs << (so.jobs == 1 ? " job" : " jobs") << ", output " << o.outdir << "\n";
  const auto progress = [&](const flexarm::SweepProgress& p) {
    const double eta = p.done > 0 ? p.elapsed / p.done * (p.total - p.done) : NAN;
    if (tty) {
      const int width = 30, fill = p.total > 0 ? p.done * width / p.total : width;
      std::string bar(std::size_t(fill), '#');
      bar.resize(std::size_t(width), '.');
      std::fprintf(stderr, "\r[%s] %d/%d cases%s, elapsed %s, ETA %s   ", bar.c_str(), p.done, p.total,
                   p.failed ? (", " + std::to_string(p.failed) + " failed").c_str() : "", hms(p.elapsed).c_str(),
                   hms(eta).c_str());
      if (!p.ok) std::fprintf(stderr, "\n%s %s: %s\n", p.last->name.c_str(), p.status.c_str(), p.message.c_str());
      if (p.done == p.total) std::fprintf(stderr, "\n");
      std::fflush(stderr);
    } else {
      std::fprintf(stderr, "case %d/%d done in %.1f s (%s %s)%s%s\n", p.done, p.total, p.seconds, p.last->name.c_str(),
                   p.status.c_str(), p.ok ? "" : ": ", p.ok ? "" : p.message.c_str());
    }
  };
  const flexarm::SweepReport r = flexarm::run_sweep(spec, cases, configs, so, progress);
  std::cout << "flexarm-sim sweep: " << r.cases << " cases";
  if (r.skipped) std::cout << " (" << r.skipped << " already done, skipped)";
  std::cout << ", " << r.run << " run, " << r.failed << " failed";
  if (!spec.bounds.empty()) std::cout << " (beyond the spec's bounds)";
  std::cout << ", " << r.errors << (r.errors == 1 ? " error" : " errors") << "; wrote " << r.summary_path << " and "
            << r.log_path << "\n";
  return r.failed || r.errors ? kExitRuntime : 0;
}

// Levenshtein distance, for "did you mean" on a misspelt subcommand.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> d(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = d[0];
    d[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = d[j];
      d[j] = std::min({d[j] + 1, d[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return d[b.size()];
}

int cmd_merge(const MergeOptions& o) {
  std::string text;
  try {
    text = flexarm::merge_sweep_summaries(o.inputs);
  } catch (const flexarm::SweepError& e) {
    return report(e.what(), kExitConfig);
  }
  std::string stats;
  if (!o.stats.empty()) {
    try {
      stats = flexarm::sweep_statistics(text, o.output);
    } catch (const flexarm::SweepError& e) {
      return report(e.what(), kExitConfig);
    }
  }
  flexarm::write_text_atomically(o.output, text);
  std::size_t rows = 0;
  for (char c : text) rows += c == '\n';
  std::cout << "flexarm-sim merge: wrote " << (rows - 1) << " cases to " << o.output << "\n";
  if (!o.stats.empty()) {
    flexarm::write_text_atomically(o.stats, stats);
    std::cout << "flexarm-sim merge: wrote the statistics to " << o.stats << "\n";
  }
  return 0;
}

int cmd_stats(const StatsOptions& o) {
  std::string stats;
  try {
    stats = flexarm::sweep_statistics(flexarm::merge_sweep_summaries(o.inputs), o.inputs.front());
  } catch (const flexarm::SweepError& e) {
    return report(e.what(), kExitConfig);
  }
  if (o.output.empty() || o.output == "-") {
    std::cout << stats;
  } else {
    flexarm::write_text_atomically(o.output, stats);
    std::cout << "flexarm-sim stats: wrote " << o.output << "\n";
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-sim: closed-loop simulation of a single-link flexible arm (see docs/config.md)", "flexarm-sim"};
  app.set_version_flag("--version", std::string("flexarm-sim ") + FLEXARM_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 ok, 1 command line error, 2 configuration (data file, sweep spec) error, 3 run-time error\n"
      "(integration, I/O, a failed sweep case), 4 (identify) a parameter is not identifiable.\n"
      "Configuration keys: docs/config.md; --set takes a full key path, e.g. --set plant.EI=4500.");

  RunOptions ro;
  CLI::App* run = app.add_subcommand("run", "Simulate the closed loop and write the sampled outputs as CSV");
  run->add_option("config", ro.config, "YAML configuration file")->required();
  run->add_option("-o,--output", ro.output,
                  "output CSV (t,theta,...; the columns are listed in docs/config.md)")
      ->required();
  run->add_option("--set", ro.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  run->add_option("--summary", ro.summary,
                  "write the metrics (ATEM, MIM on metrics.t_from..t_to, t_c) as one CSV row: " +
                      [] {
                        std::string h;
                        for (const auto& n : flexarm::Metrics::names()) h += (h.empty() ? "" : ",") + n;
                        return h;
                      }());
  run->add_option("--profile", ro.profile,
                  "also write deflection profiles (long format t,xi,w over all grid nodes) every "
                  "simulation.profile_every-th output sample");

  ModesOptions mo;
  CLI::App* modes = app.add_subcommand("modes", "Natural frequencies of the arm linearised at rest (hub clamped / hub free)");
  modes->add_option("config", mo.config, "YAML configuration file")->required();
  modes->add_option("-c,--count", mo.count, "number of modes (default 6)")->check(CLI::PositiveNumber);
  modes->add_option("-o,--output", mo.output, "write CSV mode,clamped_rad_s,free_hub_rad_s");
  modes->add_option("--set", mo.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();

  IdentifyOptions io;
  CLI::App* identify = add_identify_command(app, io);


  SweepCliOptions so;
  CLI::App* sweep = app.add_subcommand("sweep", "Run a parameter sweep (docs/sweeps.md): one run per grid case plus summary.csv");
  sweep->add_option("spec", so.spec, "sweep spec (YAML: base, set, grid.cartesian / grid.zip / grid.sample)")->required();
  sweep->add_option("-d,--dir", so.outdir, "output directory (case_NNNN.csv, case_NNNN.summary.csv, summary.csv, cases.log)")->required();
  sweep->add_option("-j,--jobs", so.jobs, "cases run in parallel (default 1)")->check(CLI::PositiveNumber);
  sweep->add_option("--shard", so.shard, "run only the cases with index % N == K-1 and write summary_shard_K_of_N.csv");
  sweep->add_flag("--resume", so.resume, "skip cases whose CSV and per-case summary already exist");
  sweep->add_flag("--dry-run", so.dry_run, "only load and validate the spec and every case config; run and write nothing");
  sweep->footer("Exit codes: 0 ok, 1 command line error, 2 bad spec or case config (nothing written), 3 a case failed\n"
                "(a metric beyond the spec's bounds) or ended in an error (summary.csv written, status column and\n"
                "cases.log say which) or I/O error.");

  MergeOptions mgo;
  CLI::App* merge = app.add_subcommand("merge", "Merge the summaries of sweep shards into one summary CSV sorted by case index");
  merge->add_option("inputs", mgo.inputs, "shard output directories or summary CSV files")->required();
  merge->add_option("-o,--output", mgo.output, "merged summary CSV")->required();
  merge->add_option("--stats", mgo.stats,
                    "also write the statistics of the merged summary (as `flexarm-sim stats`) to this CSV");

  StatsOptions sto;
  CLI::App* stats = app.add_subcommand(
      "stats", "Per-metric statistics of sweep summaries: mean, sd, 5/50/95 % quantiles, failed cases (docs/sweeps.md)");
  stats->add_option("inputs", sto.inputs, "summary CSVs or sweep output directories (merged first, as `merge`)")->required();
  stats->add_option("-o,--output", sto.output, "statistics CSV (default: stdout)");
  stats->footer("Columns: metric,cases,ok,failed,error,nonfinite,n,mean,sd,min,q05,q50,q95,max over the finite values of the ok\n"
                "cases (failed: beyond the spec's bounds, error: the run threw; both left out);\n"
                "sd with divisor n - 1; quantiles of Hyndman-Fan type 7 (numpy's default). Exit codes: 0 ok, 1 command line\n"
                "error, 2 inconsistent or unreadable summaries.");

  AnalyzeOptions ao;
  CLI::App* analyze = app.add_subcommand(
      "analyze", "Linear analysis of a sampled loop (mpoc, lqg, sampled pds) against the full linearised arm: spectral radius, "
                 "damping, disk margin, delay margin, parameter ranges");
  analyze->add_option("config", ao.config, "YAML configuration file")->required();
  analyze->add_option("-o,--output", ao.output, "write the results as one CSV row (docs/config.md)");
  analyze->add_option("--growth-tolerance", ao.growth_tolerance,
                      "delay and parameter scans: call a loop stable if no mode grows by e in less than this many seconds "
                      "(default 0: spectral radius < 1)")
      ->check(CLI::NonNegativeNumber);
  analyze->add_flag("--finite-difference", ao.finite_difference,
                    "linearise the controller by central differences of its real-time path also for lqg and pds "
                    "(always for mpoc; docs/lqg.md)");
  analyze->add_option("--set", ao.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();

  ValidateOptions vo;
  CLI::App* validate = app.add_subcommand(
      "validate", "Check a configuration (and --set overrides) and print it fully resolved, every default filled in");
  validate->add_option("config", vo.config, "YAML configuration file")->required();
  validate->add_option("--set", vo.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  validate->footer("Prints YAML that reads back to the same configuration. Exit codes: 0 valid, 1 command line error,\n"
                   "2 invalid (the message names the file:line:column and the key).");

  CLI::App* serve_arm = add_serve_arm_subcommand(app);

  flexarm::install_temp_file_cleanup();  // an interrupted run leaves no output and no .tmp file
  if (argc > 1 && argv[1][0] != '-') {  // name a misspelt subcommand (CLI11 says only "A subcommand is required")
    const std::string word = argv[1];
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), word) == names.end()) {
      std::string list, best;
      std::size_t best_d = 3;  // suggest within an edit distance of 2
      for (const std::string& n : names) {
        list += (list.empty() ? "" : ", ") + n;
        const std::size_t d = edit_distance(word, n);
        if (d < best_d) best_d = d, best = n;
      }
      std::cerr << "flexarm-sim: error: unknown subcommand '" << word << "' (one of: " << list << ")"
                << (best.empty() ? "" : "; did you mean '" + best + "'?") << "\n";
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "flexarm-sim: error: " << e.what() << "\n\n";
    const CLI::App* which = run->parsed() ? run : modes->parsed() ? modes : sweep->parsed() ? sweep : merge->parsed() ? merge : stats->parsed() ? stats
                            : validate->parsed() ? validate : serve_arm->parsed() ? serve_arm : analyze->parsed() ? analyze : identify->parsed() ? identify : &app;
    std::cerr << which->help();
    return kExitUsage;
  }

  try {
    if (run->parsed()) return cmd_run(ro);
    if (modes->parsed()) return cmd_modes(mo);
    if (identify->parsed()) return cmd_identify(io);
    if (sweep->parsed()) return cmd_sweep(so);
    if (merge->parsed()) return cmd_merge(mgo);
    if (stats->parsed()) return cmd_stats(sto);
    if (validate->parsed()) return cmd_validate(vo);
    if (analyze->parsed()) return cmd_analyze(ao);
    if (serve_arm->parsed()) return cmd_serve_arm();
    return report("no subcommand (see --help)", kExitUsage);
  } catch (const flexarm::ConfigError& e) {
    return report(e.what(), kExitConfig);
  } catch (const flexarm::ParameterError& e) {
    return report(e.what(), kExitConfig);
  } catch (const std::invalid_argument& e) {
    return report(e.what(), kExitConfig);
  } catch (const flexarm::IntegrationError& e) {
    return report(e.what(), kExitRuntime);
  } catch (const std::exception& e) {
    return report(e.what(), kExitRuntime);
  }
}
