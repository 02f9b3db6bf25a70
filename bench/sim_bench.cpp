/// @file sim_bench.cpp
/// Wall-clock benchmark of the plant (IDA + Newton linear solver) and of the PDS closed loop.
///
///   flexarm-bench-sim [--quick] [--csv FILE] [--repeat K] [--only METHOD:N]... [--scenario S]... [--no-onref]
///   flexarm-bench-sim --accuracy [--quick] [--csv FILE]
///
/// --accuracy: accuracy against cost of every plant path (integrator.type ida | generalized_alpha | exponential,
/// plant.model full | modal) on four scenarios at Chebyshev N = 20, each against IDA at rtol 1e-10
/// run in the same process: free fall (1 s; --quick 0.2 s), the driven arm (tau = 40 N m,
/// F_b = 5 N, 0.5 s; 0.1 s), the paper's PDS loop (continuous PDS, 0.5 s; 0.1 s) and a sampled
/// loop (sampled PDS on the hub, kp = 200, kd = 5, no tip gains, 0.5 s; 0.1 s). Max errors of
/// theta, w(l), tau over the 1 ms samples (loop/metrics.hpp trajectory_error) against wall time
/// per simulated second (docs/fast-plant.md).
///
/// For each discretisation (chebyshev N = 8, 16, 20, 24, 32, 48; fd N = 16, 32, 64, 128):
///   free          gravity on, tau = F_b = 0, from rest at theta = 0, 1 s (Plant directly,
///                 set_inputs({}), advance(1e-3) a thousand times)
///   pds           the default config (paper gains, cosine reference a_r = 0.62, omega = 0.9 pi,
///                 continuous PDS, rtol 1e-8, atol 1e-10) via run_closed_loop, t_end = 5 s
///                 (--quick: 1 s), reported as
///                   -start    [0, 0.5] s: the start-up transient (theta(0) = 0, theta_r(0) = 0.62)
///                   -rest     [0.5, t_end]
///                   -settled  [1, t_end] (full run only)
///                   -total    the whole run_closed_loop call, including setup
///   pds-loose     the same at rtol 1e-6, atol 1e-8
///   pds-onref     the default config started on the reference (theta(0) = theta_r(0) = 0.62,
///                 theta_d(0) = theta_r'(0) = 0): no start-up kick (--no-onref skips it)
///   pds-onref-loose  the same at rtol 1e-6, atol 1e-8
/// Wall time (std::chrono::steady_clock) and process CPU time (CLOCK_PROCESS_CPUTIME_ID) are
/// both reported: on a shared machine the CPU time is the better estimate of the one-core cost.
/// Single thread (the library starts no threads). --repeat K keeps the fastest of K runs per
/// row (the IDA counters are deterministic).
#include <sundials/sundials_config.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/metrics.hpp"
#include "flexarm/loop/simulation_config.hpp"
#include "flexarm/model/parameters.hpp"
#include "flexarm/plant/plant.hpp"

namespace {

using Clock = std::chrono::steady_clock;

/// A point in time: wall clock and process CPU time.
struct Stamp {
  Clock::time_point wall{};
  double cpu = 0;
  static Stamp now() {
    Stamp s;
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    s.cpu = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    s.wall = Clock::now();
    return s;
  }
};

struct Row {
  std::string method;
  int n = 0;
  std::string scenario;
  double sim_s = 0, wall_s = 0, cpu_s = 0;
  long steps = 0, res = 0, jac = 0;
  std::string error;  // non-empty: the run failed
};

flexarm::IntegratorStats diff(const flexarm::IntegratorStats& a, const flexarm::IntegratorStats& b) {
  flexarm::IntegratorStats d;
  d.steps = a.steps - b.steps;
  d.residual_evals = a.residual_evals - b.residual_evals;
  d.jacobian_evals = a.jacobian_evals - b.jacobian_evals;
  d.restarts = a.restarts - b.restarts;
  return d;
}

Row make_row(const std::string& m, int n, const std::string& sc, double sim, const Stamp& from, const Stamp& to,
             const flexarm::IntegratorStats& s) {
  Row r;
  r.method = m;
  r.n = n;
  r.scenario = sc;
  r.sim_s = sim;
  r.wall_s = std::chrono::duration<double>(to.wall - from.wall).count();
  r.cpu_s = to.cpu - from.cpu;
  r.steps = s.steps;
  r.res = s.residual_evals;
  r.jac = s.jacobian_evals;
  return r;
}

flexarm::SimulationConfig base_config(const std::string& method, int n) {
  // the loader turns the method's word into its enum, as for a config file
  return flexarm::load_config_string("", {"discretization.method=" + method, "discretization.nodes=" + std::to_string(n)});
}

// (a) free motion under gravity, held zero inputs, 1 s in 1 ms samples, on IDA (free), the
// exponential plant (free-exp) or the modal exponential plant with 8 modes (free-exp-modal8);
// the exponential rows include the first advance(), which builds the matrix exponentials
std::vector<Row> run_free(const std::string& method, int n, const std::string& scenario = "free") {
  flexarm::SimulationConfig cfg = base_config(method, n);
  cfg.integrator.type = scenario == "free" ? flexarm::IntegratorType::Ida : flexarm::IntegratorType::Exponential;
  if (scenario == "free-exp-modal8") {
    cfg.integrator.model = flexarm::PlantModel::Modal;
    cfg.integrator.modes = std::min(8, n);
  }
  const flexarm::Model model(cfg.plant);
  const flexarm::SpatialOperator<double> op = flexarm::make_operator(cfg);
  flexarm::Plant plant(model, op, cfg.integrator);
  plant.set_state(0.0, 0.0, 0.0);
  plant.set_inputs({});
  const double T = 1e-3, t_end = 1.0;
  const long samples = std::lround(t_end / T);
  const Stamp t0 = Stamp::now();
  std::string error;
  try {
    for (long k = 0; k < samples; ++k) plant.advance(T);
  } catch (const std::exception& e) {
    error = e.what();
  }
  Row r = make_row(method, n, scenario, plant.time(), t0, Stamp::now(), plant.stats());
  r.error = error;
  return {r};
}

// (b)/(c)/(d) PDS closed loop; returns the -start, -rest, -settled and -total rows
std::vector<Row> run_pds(const std::string& method, int n, const std::string& name, double rtol, double atol,
                         double t_end, bool on_reference) {
  flexarm::SimulationConfig cfg = base_config(method, n);
  cfg.integrator.type = flexarm::IntegratorType::Ida;  // the IDA rows (steps, residuals per step)
  cfg.integrator.rtol = rtol;
  cfg.integrator.atol = atol;
  cfg.t_end = t_end;
  if (on_reference) {  // cosine reference: theta_r(0) = a_r, theta_r'(0) = 0
    cfg.theta0 = flexarm::make_reference(cfg.reference).evaluate(0.0).r;
    cfg.theta_d0 = flexarm::make_reference(cfg.reference).evaluate(0.0).rd;
  }
  const double t_split = 0.5, t_settled = 1.0;
  const double half_T = 0.5 * cfg.sampling_period;
  Stamp w_first, w_split, w_settled, w_last;
  flexarm::IntegratorStats s_first, s_split, s_settled, s_last;
  double t_last = 0;
  bool have_first = false, have_split = false, have_settled = false;
  std::string error;
  const Stamp w_begin = Stamp::now();
  try {
    flexarm::run_closed_loop(cfg, [&](const flexarm::SampleRecord& rec, const flexarm::Plant& p) {
      const Stamp now = Stamp::now();
      if (!have_first) {
        have_first = true;
        w_first = now;
        s_first = p.stats();
      }
      if (!have_split && std::abs(rec.t - t_split) < half_T) {
        have_split = true;
        w_split = now;
        s_split = p.stats();
      }
      if (!have_settled && std::abs(rec.t - t_settled) < half_T) {
        have_settled = true;
        w_settled = now;
        s_settled = p.stats();
      }
      w_last = now;
      s_last = p.stats();
      t_last = rec.t;
    });
  } catch (const std::exception& e) {
    error = e.what();
  }
  const Stamp w_end = Stamp::now();
  std::vector<Row> rows;
  if (!have_first) {  // failed during setup
    Row r = make_row(method, n, name + "-total", 0, w_begin, w_end, {});
    r.error = error.empty() ? "no samples" : error;
    rows.push_back(r);
    return rows;
  }
  if (have_split) {
    rows.push_back(make_row(method, n, name + "-start", t_split, w_first, w_split, diff(s_split, s_first)));
    rows.push_back(make_row(method, n, name + "-rest", t_last - t_split, w_split, w_last, diff(s_last, s_split)));
  }
  if (have_settled && t_last > t_settled + half_T)
    rows.push_back(make_row(method, n, name + "-settled", t_last - t_settled, w_settled, w_last, diff(s_last, s_settled)));
  rows.push_back(make_row(method, n, name + "-total", t_last, w_begin, w_end, diff(s_last, s_first)));
  if (!error.empty())
    for (Row& r : rows) r.error = error;
  return rows;
}

// keep the fastest of repeated runs, row by row (the counters are identical across repeats)
void keep_fastest(std::vector<Row>& best, const std::vector<Row>& rows) {
  if (best.empty()) {
    best = rows;
    return;
  }
  for (size_t i = 0; i < best.size() && i < rows.size(); ++i)
    if (rows[i].error.empty() && rows[i].wall_s < best[i].wall_s) best[i] = rows[i];
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      const auto p = line.find(':');
      if (p != std::string::npos && p + 1 < line.size()) {
        const auto q = line.find_first_not_of(" \t", p + 1);
        return q == std::string::npos ? "" : line.substr(q);
      }
    }
  return "unknown";
}

void print_machine_info(bool quick, int repeat) {
  std::printf("flexarm-bench-sim\n");
  std::printf("  nproc (online)  : %ld\n", sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("  hw concurrency  : %u\n", std::thread::hardware_concurrency());
  std::printf("  CPU model       : %s\n", cpu_model().c_str());
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3) std::printf("  load average    : %.2f %.2f %.2f (at start)\n", load[0], load[1], load[2]);
#if defined(__clang__)
  std::printf("  compiler        : clang %s\n", __clang_version__);
#elif defined(__GNUC__)
  std::printf("  compiler        : g++ %s\n", __VERSION__);
#endif
#ifdef NDEBUG
  std::printf("  build           : NDEBUG (optimised)\n");
#else
  std::printf("  build           : assertions on (not a Release build?)\n");
#endif
#ifdef SUNDIALS_VERSION
  std::printf("  SUNDIALS        : %s\n", SUNDIALS_VERSION);
#endif
  std::printf("  threads used    : 1\n");
  std::printf("  mode            : %s, repeat %d (fastest kept)\n\n", quick ? "quick" : "full", repeat);
}

void print_header() {
  std::printf("%-9s %4s  %-23s %6s %9s %9s %8s %8s %8s %8s %6s %8s %8s %8s\n", "method", "N", "scenario", "sim_s",
              "wall_s", "cpu_s", "RTF", "RTF_cpu", "steps", "res", "jac", "steps/s", "us/step", "us/res");
}

double ratio(double a, double b) { return b > 0 ? a / b : 0.0; }

void print_row(const Row& r) {
  std::printf("%-9s %4d  %-23s %6.3f %9.4f %9.4f %8.2f %8.2f %8ld %8ld %6ld %8.0f %8.2f %8.2f%s\n", r.method.c_str(), r.n,
              r.scenario.c_str(), r.sim_s, r.wall_s, r.cpu_s, ratio(r.sim_s, r.wall_s), ratio(r.sim_s, r.cpu_s), r.steps,
              r.res, r.jac, ratio(static_cast<double>(r.steps), r.sim_s), 1e6 * ratio(r.wall_s, static_cast<double>(r.steps)),
              1e6 * ratio(r.wall_s, static_cast<double>(r.res)), r.error.empty() ? "" : ("  FAILED: " + r.error).c_str());
  std::fflush(stdout);
}

void write_csv(const std::string& file, const std::vector<Row>& rows) {
  std::ofstream f(file);
  if (!f) throw std::runtime_error("cannot write " + file);
  f << "method,N,scenario,sim_s,wall_s,cpu_s,real_time_factor,real_time_factor_cpu,steps,residual_evals,"
       "jacobian_evals,steps_per_sim_s,wall_per_step_us,wall_per_residual_us,error\n";
  f.precision(9);
  for (const Row& r : rows) {
    std::string err = r.error;
    std::replace(err.begin(), err.end(), ',', ';');
    std::replace(err.begin(), err.end(), '\n', ' ');
    f << r.method << ',' << r.n << ',' << r.scenario << ',' << r.sim_s << ',' << r.wall_s << ',' << r.cpu_s << ','
      << ratio(r.sim_s, r.wall_s) << ',' << ratio(r.sim_s, r.cpu_s) << ',' << r.steps << ',' << r.res << ',' << r.jac
      << ',' << ratio(static_cast<double>(r.steps), r.sim_s) << ',' << 1e6 * ratio(r.wall_s, static_cast<double>(r.steps))
      << ',' << 1e6 * ratio(r.wall_s, static_cast<double>(r.res)) << ',' << err << '\n';
  }
  if (!f) throw std::runtime_error("error writing " + file);
}

void usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--quick] [--csv FILE] [--repeat K] [--only METHOD:N]... [--scenario S]... [--no-onref]\n"
               "  --quick        PDS runs of 1 s instead of 5 s\n"
               "  --csv FILE     also write the table as CSV\n"
               "  --repeat K     run every case K times, keep the fastest (default 1)\n"
               "  --only M:N     only this discretisation, e.g. chebyshev:20 (repeatable)\n"
               "  --scenario S   only scenario S: free, free-exp, free-exp-modal8, pds, pds-loose, pds-onref, pds-onref-loose (repeatable)\n"
               "  --no-onref     skip the pds-onref scenarios (start on the reference)\n"
               "  --accuracy     error against IDA rtol 1e-10 versus cost of every plant path (docs/fast-plant.md)\n",
               argv0);
}

// ---------------------------------------------------------------------------------------------
// --accuracy: error against IDA rtol 1e-10 versus wall time per simulated second.

struct Path {
  std::string name;
  flexarm::IntegratorType type = flexarm::IntegratorType::Ida;
  double rtol = 1e-8, atol = 1e-10, step = 1e-5, rho_inf = 0.8;
  int modes = 0;  // 0: full model
};

flexarm::SimulationConfig accuracy_scenario(const std::string& s, bool quick) {
  flexarm::SimulationConfig c;
  c.observer.type = flexarm::ObserverKind::None;
  if (s == "free") {
    c.controller = flexarm::ControllerKind::None;
    c.t_end = quick ? 0.2 : 1.0;
  } else if (s == "driven") {
    c.controller = flexarm::ControllerKind::None;
    c.inputs.tau = 40;
    c.inputs.F_b = 5;
    c.t_end = quick ? 0.1 : 0.5;
  } else if (s == "pds") {
    c.t_end = quick ? 0.1 : 0.5;
  } else {  // sampled
    c.pds.continuous = false;
    c.pds.kp = 200;
    c.pds.kd = 5;
    c.pds.kpw = c.pds.kdw = c.pds.ksw = 0;
    c.t_end = quick ? 0.1 : 0.5;
  }
  return c;
}

struct Timed {
  std::vector<flexarm::SampleRecord> rec;
  double wall = 0, cpu = 0;
  long steps = 0;
  std::string error;
};

Timed timed_run(const flexarm::SimulationConfig& c) {
  Timed t;
  const Stamp a = Stamp::now();
  try {
    run_closed_loop(c, std::function<void(const flexarm::SampleRecord&, const flexarm::Plant&)>(
                           [&](const flexarm::SampleRecord& r, const flexarm::Plant& p) {
                             t.rec.push_back(r);
                             t.steps = p.stats().steps;
                           }));
  } catch (const std::exception& e) {
    t.error = e.what();
  }
  const Stamp b = Stamp::now();
  t.wall = std::chrono::duration<double>(b.wall - a.wall).count();
  t.cpu = b.cpu - a.cpu;
  return t;
}

int run_accuracy(bool quick, const std::string& csv) {
  print_machine_info(quick, 1);
  std::vector<Path> paths;
  auto ida = [&](const char* n, double rtol, int m = 0) {
    Path p;
    p.name = n;
    p.rtol = rtol;
    p.atol = rtol * 1e-2;
    p.modes = m;
    paths.push_back(p);
  };
  auto ga = [&](const char* n, double h, double rho, int m = 0) {
    Path p;
    p.name = n;
    p.type = flexarm::IntegratorType::GeneralizedAlpha;
    p.step = h;
    p.rho_inf = rho;
    p.modes = m;
    paths.push_back(p);
  };
  auto ex = [&](const char* n, double rtol, double atol, int m = 0) {  // an IDA-like row on the exponential plant
    ida(n, rtol, m);
    paths.back().type = flexarm::IntegratorType::Exponential;
    paths.back().atol = atol;
  };
  ex("exponential rtol 1e-8 atol 1e-10", 1e-8, 1e-10);
  ex("exponential rtol 1e-6 atol 1e-8", 1e-6, 1e-8);
  ex("exponential rtol 1e-10 atol 1e-12", 1e-10, 1e-12);
  ex("modal m 8, exponential rtol 1e-8", 1e-8, 1e-10, 8);
  ex("modal m 8, exponential rtol 1e-6", 1e-6, 1e-8, 8);
  ida("ida rtol 1e-8 (default)", 1e-8);
  ida("ida rtol 1e-6", 1e-6);
  ga("ga h 1e-3 rho 0.8", 1e-3, 0.8);
  ga("ga h 1e-4 rho 0.8", 1e-4, 0.8);
  ga("ga h 1e-5 rho 0.8", 1e-5, 0.8);
  ga("ga h 5e-6 rho 0.8", 5e-6, 0.8);
  ga("ga h 1e-4 rho 1", 1e-4, 1.0);
  ga("ga h 1e-5 rho 1", 1e-5, 1.0);
  ida("modal m 4, ida rtol 1e-8", 1e-8, 4);
  ida("modal m 8, ida rtol 1e-8", 1e-8, 8);
  ga("modal m 4, ga h 1e-4", 1e-4, 0.8, 4);
  ga("modal m 8, ga h 1e-4", 1e-4, 0.8, 8);
  ga("modal m 8, ga h 1e-5", 1e-5, 0.8, 8);
  std::printf("accuracy against IDA rtol 1e-10, atol 1e-12, max_order 5 (Chebyshev N = 20, 1 ms samples); wall/sim = wall s per simulated s\n\n");
  std::printf("| scenario | path | simulated s | wall/sim | CPU/sim | RTF | steps/sim s | max err theta [rad] | max err w(l) [m] | "
              "w(l) err / peak | max err tau [N m] | tau err / peak |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "scenario,path,sim_s,wall_per_sim_s,cpu_per_sim_s,steps,err_theta,err_w_tip,w_tip_peak,err_tau,tau_peak,error\n";
  }
  for (const char* sc : {"free", "driven", "pds", "sampled"}) {
    flexarm::SimulationConfig rc = accuracy_scenario(sc, quick);
    rc.integrator.type = flexarm::IntegratorType::Ida;  // the converged plant: BDF orders up to 5 (docs/fast-plant.md)
    rc.integrator.rtol = 1e-10;
    rc.integrator.atol = 1e-12;
    rc.integrator.max_order = 5;
    const Timed ref = timed_run(rc);
    const double sim = rc.t_end;
    std::printf("| %s | ida rtol 1e-10 order 5 (reference) | %.1f | %.4g | %.4g | %.3g | %ld | 0 | 0 | 0 | 0 | 0 |\n", sc, sim, ref.wall / sim,
                ref.cpu / sim, sim / ref.wall, long(ref.steps / sim));
    std::fflush(stdout);
    if (!ref.error.empty()) {
      std::printf("reference failed: %s\n", ref.error.c_str());
      continue;
    }
    for (const Path& p : paths) {
      flexarm::SimulationConfig c = accuracy_scenario(sc, quick);
      c.integrator.type = p.type;
      c.integrator.rtol = p.rtol;
      c.integrator.atol = p.atol;
      c.integrator.step = p.step;
      c.integrator.rho_inf = p.rho_inf;
      if (p.modes > 0) {
        c.integrator.model = flexarm::PlantModel::Modal;
        c.integrator.modes = p.modes;
      }
      const Timed t = timed_run(c);
      if (!t.error.empty()) {
        std::printf("| %s | %s | %.1f | failed: %s |\n", sc, p.name.c_str(), sim, t.error.c_str());
        if (out) out << sc << "," << p.name << "," << sim << ",,,,,,,,,\"" << t.error << "\"\n";
        continue;
      }
      const flexarm::TrajectoryError e = flexarm::trajectory_error(t.rec, ref.rec);
      std::printf("| %s | %s | %.1f | %.4g | %.4g | %.3g | %ld | %.2e | %.2e | %.3g %% | %.2e | %.3g %% |\n", sc, p.name.c_str(), sim,
                  t.wall / sim, t.cpu / sim, sim / t.wall, long(t.steps / sim), e.theta, e.w_tip, 100 * e.w_tip / e.w_tip_peak,
                  e.tau, e.tau_peak > 0 ? 100 * e.tau / e.tau_peak : 0.0);
      std::fflush(stdout);
      if (out)
        out << sc << "," << p.name << "," << sim << "," << t.wall / sim << "," << t.cpu / sim << "," << t.steps << "," << e.theta
            << "," << e.w_tip << "," << e.w_tip_peak << "," << e.tau << "," << e.tau_peak << ",\n";
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, onref = true, accuracy = false;
  std::string csv;
  int repeat = 1;
  std::vector<std::string> only, scenarios;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--accuracy") {
      accuracy = true;
    } else if (a == "--no-onref") {
      onref = false;
    } else if (a == "--csv" && i + 1 < argc) {
      csv = argv[++i];
    } else if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--only" && i + 1 < argc) {
      only.emplace_back(argv[++i]);
    } else if (a == "--scenario" && i + 1 < argc) {
      scenarios.emplace_back(argv[++i]);
    } else if (a == "-h" || a == "--help") {
      usage(argv[0]);
      return 0;
    } else {
      usage(argv[0]);
      return 2;
    }
  }
  if (accuracy) return run_accuracy(quick, csv);
  const double t_end = quick ? 1.0 : 5.0;
  struct Disc {
    const char* method;
    int n;
  };
  const std::vector<Disc> discs = {{"chebyshev", 8}, {"chebyshev", 16}, {"chebyshev", 20}, {"chebyshev", 24},
                                   {"chebyshev", 32}, {"chebyshev", 48}, {"fd", 16},       {"fd", 32},
                                   {"fd", 64},        {"fd", 128}};
  print_machine_info(quick, repeat);
  std::printf(
      "scenarios: free = gravity, zero inputs, from rest, 1 s (Plant::advance(1e-3)), IDA; free-exp the same on the\n"
      "  exponential plant, free-exp-modal8 on the modal (m = 8) exponential plant (both incl. the first advance);\n"
      "  pds = default config (paper gains, cosine reference, continuous PDS, rtol 1e-8, atol 1e-10), t_end %.0f s:\n"
      "    -start [0, 0.5] s (start-up transient), -rest [0.5, t_end], -settled [1, t_end] (full run),\n"
      "    -total = whole run_closed_loop call incl. setup;\n"
      "  pds-loose = pds at rtol 1e-6, atol 1e-8; pds-onref(-loose) = started on the reference (theta(0) = 0.62).\n"
      "  RTF = simulated s / wall s, RTF_cpu = simulated s / CPU s; steps/s = IDA steps per simulated s;\n"
      "  us/step, us/res = wall per IDA step, per residual evaluation (= per Newton iteration).\n\n",
      t_end);
  print_header();
  std::vector<Row> all;
  for (const Disc& d : discs) {
    if (!only.empty() &&
        std::find(only.begin(), only.end(), std::string(d.method) + ":" + std::to_string(d.n)) == only.end())
      continue;
    auto measure = [&](const char* scenario, auto&& run) {
      if (!scenarios.empty() && std::find(scenarios.begin(), scenarios.end(), scenario) == scenarios.end()) return;
      std::vector<Row> best;
      for (int k = 0; k < repeat; ++k) keep_fastest(best, run());
      for (const Row& r : best) print_row(r);
      all.insert(all.end(), best.begin(), best.end());
    };
    measure("free", [&] { return run_free(d.method, d.n); });
    measure("free-exp", [&] { return run_free(d.method, d.n, "free-exp"); });
    measure("free-exp-modal8", [&] { return run_free(d.method, d.n, "free-exp-modal8"); });
    measure("pds", [&] { return run_pds(d.method, d.n, "pds", 1e-8, 1e-10, t_end, false); });
    measure("pds-loose", [&] { return run_pds(d.method, d.n, "pds-loose", 1e-6, 1e-8, t_end, false); });
    if (onref) {
      measure("pds-onref", [&] { return run_pds(d.method, d.n, "pds-onref", 1e-8, 1e-10, t_end, true); });
      measure("pds-onref-loose", [&] { return run_pds(d.method, d.n, "pds-onref-loose", 1e-6, 1e-8, t_end, true); });
    }
  }
  if (!csv.empty()) {
    try {
      write_csv(csv, all);
      std::printf("\nwrote %s\n", csv.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  }
  return 0;
}
