// flexarm-sim: command line front end of the flexarm library (docs/config.md).
//
//   flexarm-sim run CONFIG.yaml -o OUT.csv [--set key=value]... [--profile FILE.csv]
//   flexarm-sim modes CONFIG.yaml [--count K] [-o FILE.csv] [--set key=value]...
//   flexarm-sim identify CONFIG.yaml --data RUN.csv -o FITTED.yaml [--fit EI,rho_A,...] [--use-w3]
//               [--loss none|huber|cauchy] [--loss-scale X] [--set key=value]...
//   flexarm-sim --version | --help
//
// Exit codes: 0 success, 1 command line error, 2 configuration error, 3 run-time error
// (integration failure, I/O); identify: 2 also for data-file errors, 4 when the fit finished but
// a parameter is not identifiable (the fitted file is written). On failure no output file is created (CsvWriter writes to
// <file>.tmp and renames only after the run completed).
#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <functional>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/csv_writer.hpp"
#include "flexarm/identify/identification.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/metrics.hpp"
#include "flexarm/model/parameters.hpp"
#include "flexarm/plant/plant.hpp"

#ifndef FLEXARM_VERSION
#define FLEXARM_VERSION "0.1.0"
#endif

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

const std::vector<std::string> kSampleHeader = {"t",   "theta", "theta_d", "theta_r", "w_tip",   "w_tip_d",
                                                "tau", "F_b",   "energy",  "w3_tip",  "w2_root", "input_power",
                                                "w_tip_hat", "w_tip_hat_d", "u_ob", "V_ob", "z_l2",
                                                "e1", "e2", "V", "V_t", "V_f", "delta1", "delta2", "xi0",
                                                "s_hat_M", "s_hat_s1", "s_hat_s2", "s_hat_m",
                                                "controller_fault", "saturated", "observer_status"};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

int cmd_run(const RunOptions& o) {
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, o.overrides);
  if (cfg.controller == "mpoc" && cfg.loop_mode == "sampled" && cfg.sampling_period > 5e-6)
    std::cerr << "flexarm-sim: warning: MPOC sampled with T = " << fmt("%g", cfg.sampling_period)
              << " s; with the light hub the sampled law diverges for T above a few microseconds "
                 "(docs/mpoc-sampling.md); loop.mode: continuous runs the law in continuous time\n";
  // open the outputs before the (possibly long) run, so that a bad path fails at once
  flexarm::CsvWriter out(o.output, kSampleHeader);
  std::unique_ptr<flexarm::CsvWriter> profile, summary;
  if (!o.summary.empty()) summary = std::make_unique<flexarm::CsvWriter>(o.summary, flexarm::Metrics::names());
  flexarm::MetricsAccumulator metrics(cfg.metrics);
  if (!o.profile.empty()) profile = std::make_unique<flexarm::CsvWriter>(o.profile, std::vector<std::string>{"t", "xi", "w", "w_hat"});

  long calls = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  double t_last = 0;
  const std::function<void(const flexarm::SampleRecord&, const flexarm::LoopView&)> on_sample =
      [&](const flexarm::SampleRecord& s, const flexarm::LoopView& view) {
    const flexarm::Plant& plant = view.plant;
    metrics.add(s);
    out.row({s.t, s.theta, s.theta_d, s.theta_r, s.w_tip, s.w_tip_d, s.tau, s.F_b, s.energy, s.w3_tip, s.w2_root,
             s.input_power, s.w_tip_hat, s.w_tip_hat_d, s.u_ob, s.V_ob, s.z_l2, s.e1, s.e2, s.V, s.V_t, s.V_f,
             s.delta1, s.delta2, s.xi0, s.s_hat_M, s.s_hat_s1, s.s_hat_s2, s.s_hat_m, double(s.controller_fault),
             double(s.saturated), double(s.observer_status)});
    t_last = s.t;
    if (profile && calls % cfg.profile_every == 0) {
      const auto& xi = plant.beam().op().xi_all;
      const auto w = plant.w();
      // xi_all[0] = 0 is the clamped root (w = 0, not an unknown), xi_all[j] carries w[j-1]
      for (Eigen::Index j = 0; j < xi.size(); ++j) {
        const double w_hat = view.w_hat ? (j == 0 ? 0.0 : (*view.w_hat)(j - 1)) : std::nan("");
        profile->row({s.t, xi(j), j == 0 ? 0.0 : w(j - 1), w_hat});
      }
    }
    ++calls;
  };
  flexarm::run_closed_loop(cfg, on_sample);
  const flexarm::Metrics m = metrics.result();
  if (summary) summary->row(m.values());
  out.commit();
  if (profile) profile->commit();
  if (summary) summary->commit();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::cout << "flexarm-sim: wrote " << out.rows() << " rows to " << o.output;
  if (profile) std::cout << " and " << profile->rows() << " profile rows to " << o.profile;
  std::cout << " (simulated " << fmt("%.6g", t_last) << " s in " << fmt("%.3f", wall) << " s wall time)\n";
  // the paper's error measures (Table 4 / Figure 6; NaN where a quantity does not exist)
  std::cout << "metrics on [" << fmt("%g", cfg.metrics.t_from) << ", " << fmt("%g", cfg.metrics.t_to) << "] s (" << m.samples
            << " samples): ATEM e1 " << fmt("%.4g", m.atem_e1) << ", ATEM theta-theta_r " << fmt("%.4g", m.atem_theta)
            << " rad, ATEM w_hat(l) " << fmt("%.4g", m.atem_w_tip_hat) << " m, ATEM w(l) " << fmt("%.4g", m.atem_w_tip)
            << " m, MIM tau " << fmt("%.5g", m.mim_tau) << " N m, MIM F_b " << fmt("%.5g", m.mim_F_b) << " N; t_c "
            << fmt("%.4g", m.t_c) << " s, max |tau| on (0, t_c] " << fmt("%.5g", m.mim_tau_tc) << " N m\n";
  if (summary) std::cout << "flexarm-sim: wrote the metrics to " << o.summary << "\n";
  return 0;
}

int cmd_modes(const ModesOptions& o) {
  const flexarm::SimulationConfig cfg = flexarm::load_config(o.config, o.overrides);
  const std::vector<flexarm::ModeFrequency> modes = flexarm::compute_modes(cfg, o.count);
  std::unique_ptr<flexarm::CsvWriter> csv;
  if (!o.output.empty())
    csv = std::make_unique<flexarm::CsvWriter>(o.output, std::vector<std::string>{"mode", "clamped_rad_s", "free_hub_rad_s"});
  const double two_pi = 6.283185307179586;
  std::printf("Natural frequencies at rest (%s, N = %d)\n", cfg.discretization.method.c_str(), cfg.discretization.nodes);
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

int report(const char* what, int code) {
  std::cerr << "flexarm-sim: error: " << what << "\n";
  return code;
}

// ---- identify (docs/identification.md) -----------------------------------------------------
constexpr int kExitNotIdentifiable = 4;

struct IdentifyOptions {
  std::string config, data, output, fit, loss, loss_scale;
  bool use_w3 = false;
  std::vector<std::string> overrides;
};

/// Writes text to path via path.tmp + rename (no partial file on failure).
void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + tmp + "'");
    out << text;
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(tmp);
      throw std::runtime_error("I/O error while writing '" + tmp + "'");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  }
}

int cmd_identify(const IdentifyOptions& o) {
  // the flags are identify.* keys: the loader checks them and names them in messages
  std::vector<std::string> ov = o.overrides;
  if (!o.fit.empty()) ov.push_back("identify.fit=" + o.fit);
  if (!o.loss.empty()) ov.push_back("identify.loss=" + o.loss);
  if (!o.loss_scale.empty()) ov.push_back("identify.loss_scale=" + o.loss_scale);
  if (o.use_w3) ov.push_back("identify.use_w3=true");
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
            << cfg.identify.loss << ")\n"
            << std::flush;
  const flexarm::FitResult r = flexarm::fit_parameters(cfg, data);
  std::cout << r.brief_report << "\n" << flexarm::format_fit_report(r);
  write_atomically(o.output, flexarm::fitted_config_yaml(cfg, r, o.data));
  std::cout << "flexarm-sim: wrote " << o.output << "\n";
  if (!r.all_identifiable) {
    for (const auto& e : r.parameters)
      if (!e.identifiable)
        std::cerr << "flexarm-sim: warning: plant." << e.name << " is not identifiable from this data: " << e.note << "\n";
    return kExitNotIdentifiable;
  }
  return 0;
}

CLI::App* add_identify_command(CLI::App& app, IdentifyOptions& io) {
  CLI::App* c = app.add_subcommand(
      "identify", "Fit plant parameters (Ceres, output error) to a recorded run and write the fitted config as YAML");
  c->add_option("config", io.config, "YAML configuration file (start values, identify.* settings)")->required();
  c->add_option("--data", io.data, "recorded run: CSV with t,tau,F_b,theta,w_tip (the output of flexarm-sim run)")->required();
  c->add_option("-o,--output", io.output, "fitted configuration (YAML; the input config with plant.* replaced)")->required();
  c->add_option("--fit", io.fit, "parameters to fit, comma-separated subset of EI,rho_A,tip_mass,hub_inertia (identify.fit)");
  c->add_flag("--use-w3", io.use_w3, "also fit the w3_tip column (identify.use_w3)");
  c->add_option("--loss", io.loss, "robust loss: none | huber | cauchy (identify.loss)");
  c->add_option("--loss-scale", io.loss_scale, "scale of the robust loss, normalised residual units (identify.loss_scale)");
  c->add_option("--set", io.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  c->footer("Exit codes: 0 ok, 1 command line error, 2 configuration or data-file error (no output), 3 run-time error,\n"
            "4 fitted and written, but a parameter is not identifiable from the data. See docs/identification.md.");
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-sim: closed-loop simulation of a single-link flexible arm (see docs/config.md)", "flexarm-sim"};
  app.set_version_flag("--version", std::string("flexarm-sim ") + FLEXARM_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 ok, 1 command line error, 2 configuration error, 3 run-time error (integration, I/O).\n"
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
    const CLI::App* which = run->parsed() ? run : modes->parsed() ? modes : &app;
    std::cerr << which->help();
    return kExitUsage;
  }

  try {
    if (run->parsed()) return cmd_run(ro);
    if (modes->parsed()) return cmd_modes(mo);
    if (identify->parsed()) return cmd_identify(io);
    return report("no subcommand (use run or modes; see --help)", kExitUsage);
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
