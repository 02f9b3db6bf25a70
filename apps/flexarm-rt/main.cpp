// flexarm-rt: fixed-rate loop demo (docs/embedding.md, "The flexarm-rt demo").
//
//   flexarm-rt [--rate HZ] [--duration S] [--csv FILE] [--config FILE.yaml] [--set key=value]...
//              [--priority P] [--no-rt] [--arm sim|udp://127.0.0.1:PORT] [--arm-timeout S] [--commands FILE.csv]
//
// One periodic thread wakes on an absolute CLOCK_MONOTONIC schedule (clock_nanosleep with
// TIMER_ABSTIME) every 1/rate seconds and runs, in this order:
//   1. the real-time path against the arm (loop/arm_loop.hpp control_sample: Arm::read ->
//      RealTimePath::command -> Arm::write -> observer step), timed: "step latency" = wake-up to
//      the end of the observer step, "command latency" = wake-up to the command written;
//   2. the period passing (Arm::advance): --arm sim (default) advances the config's simulated
//      plant by one period in lock-step with the command (integrator.type: auto is the
//      exponential plant, docs/fast-plant.md; simulation code, not real-time: timed separately
//      and not part of the step latency); --arm udp://127.0.0.1:PORT talks to flexarm-sim
//      serve-arm in another process (docs/embedding.md, "The arm interface") and does nothing here.
// Sample 0 runs before the schedule starts (the plant's first advance builds its exponentials).
// Statistics (min, median, p99, p99.9, max, mean; microseconds) of the period jitter (actual
// period between consecutive wake-ups minus the nominal one), the wake-up latency (wake-up time
// minus the scheduled time), the step latency, the command latency and the plant's advance are
// printed and, with --csv, written atomically (FILE.tmp, then rename). A period whose plant
// advance ends after the next deadline is an overrun: the schedule then skips to the next
// period boundary still ahead (counted as skipped periods) instead of firing back-to-back.
//
// The thread asks for SCHED_FIFO (--priority, default 80) and the process for
// mlockall(MCL_CURRENT | MCL_FUTURE); either may be refused (no CAP_SYS_NICE / CAP_IPC_LOCK, or
// RLIMIT_RTPRIO = 0, or a container): a note says so and the demo runs under the default policy.
//
// Exit codes: 0 success, 1 command line error, 2 configuration error, 3 run-time error.
#include <CLI/CLI.hpp>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/csv_writer.hpp"
#include "flexarm/loop/arm_loop.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/loop/plant_sensing.hpp"
#include "flexarm/loop/realtime_path.hpp"
#include "flexarm/loop/udp_arm.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "flexarm/plant/plant.hpp"

using namespace flexarm;

namespace {

constexpr int kExitUsage = 1;
constexpr int kExitConfig = 2;
constexpr int kExitRuntime = 3;

/// The demo's default scenario (replaced by --config, refined by --set): the paper's arm
/// (Table 3, I_h = 0.01 kg m^2) at the demo's rate with the discrete LQG (docs/lqg.md), the PDE
/// observer running beside it. The run starts on the reference with an exact initial estimate, so
/// that the plant integration (not real-time code) stays cheap enough to run in lock-step. The
/// paper's MPOC at 1 kHz: --set controller.type=mpoc (implicit discretisation, docs/mpoc-implicit.md;
/// the observer's soft tip injection kp 100, kd 10 is the one the sampled MPOC needs, "Observer gains").
const char* const kDemoYaml = R"(
discretization: {method: chebyshev, nodes: 20}
initial: {theta: 0.62, theta_d: 0.0, w_tip_hat: 0.0}
observer: {type: pde, kp: 100, kd: 10}
reference: {type: cosine, amplitude: 0.62, omega: 2.827433388230814}
loop: {mode: sampled}
controller: {type: lqg}
)";
struct Stats {
  std::string name;
  long count = 0;
  double min = NAN, median = NAN, p99 = NAN, p999 = NAN, max = NAN, mean = NAN;
};

Stats stats(const std::string& name, std::vector<double> x) {
  Stats s;
  s.name = name;
  s.count = static_cast<long>(x.size());
  if (x.empty()) return s;
  std::sort(x.begin(), x.end());
  // nearest-rank quantile: the smallest value with at least q of the samples at or below it
  auto q = [&](double p) {
    const auto r = static_cast<std::size_t>(std::ceil(p * static_cast<double>(x.size())));
    return x[std::min(x.size() - 1, r == 0 ? 0 : r - 1)];
  };
  s.min = x.front();
  s.median = q(0.5);
  s.p99 = q(0.99);
  s.p999 = q(0.999);
  s.max = x.back();
  double sum = 0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(x.size());
  return s;
}

double ns_between(const timespec& a, const timespec& b) {  // b - a
  return 1e9 * static_cast<double>(b.tv_sec - a.tv_sec) + static_cast<double>(b.tv_nsec - a.tv_nsec);
}
void add_ns(timespec& t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1000000000L) {
    t.tv_nsec -= 1000000000L;
    ++t.tv_sec;
  }
}
bool before(const timespec& a, const timespec& b) {
  return a.tv_sec < b.tv_sec || (a.tv_sec == b.tv_sec && a.tv_nsec < b.tv_nsec);
}

struct Options {
  double rate = 1000, duration = 2;
  std::string csv, config;
  std::vector<std::string> overrides;
  int priority = 80;
  bool no_rt = false;
  std::string commands;  // --commands FILE.csv
  std::string arm = "sim";              // --arm sim | udp://HOST:PORT
  std::optional<UdpArmSettings> udp;    // the parsed udp:// address
  double arm_timeout = 0;               // --arm-timeout [s]; 0: half a period
};

struct LoopResult {
  std::vector<double> period_jitter, wake_latency, step_latency, command_latency, plant_advance;  // us
  long periods = 0, overruns = 0, skipped = 0, faults = 0, observer_rejects = 0;
  double max_tracking_error = 0, max_abs_tau = 0, max_abs_F = 0;
  bool commands_finite = true;
  std::string sched_note, error;
  struct CommandRow {
    double t, tau, F_b;
    int fault;
    bool measured;
  };
  std::vector<CommandRow> commands;  // --commands: one row per sample
  ArmFaultCounts arm_faults;
};

struct LoopArgs {
  const SimulationConfig* cfg;
  const Options* opt;
  LoopResult* out;
};

template <int N>
void run_loop(const SimulationConfig& cfg, const Options& opt, LoopResult& r) {
  // the blocks come from the one assembly (loop/assembly.hpp), as in flexarm-sim's sampled loop
  const SpatialOperator<double> op_dyn = make_operator(cfg);
  typename RealTimePath<N>::Op op;
  if constexpr (N == Eigen::Dynamic) op = op_dyn;
  else op = ChebyshevOperator<double, N>(cfg.plant.length);
  const Reference ref = make_reference(cfg.reference);
  const double T = cfg.sampling_period;
  RealTimePath<N> path = make_realtime_path(cfg, op);
  // the arm (loop/arm.hpp): the simulated one of the config, in lock-step
  // or an arm in another process over UDP (loop/udp_arm.hpp; flexarm-sim serve-arm)
  std::unique_ptr<Plant> plant;
  std::unique_ptr<Arm> arm;
  if (opt.udp) {
    UdpArmSettings us = *opt.udp;
    us.period = T;
    us.timeout = opt.arm_timeout > 0 ? opt.arm_timeout : 0.5 * T;
    auto udp = std::make_unique<UdpArm>(us);
    udp->start();
    arm = std::move(udp);
  } else {
    plant = std::make_unique<Plant>(Model(arm_parameters(cfg)), op_dyn, cfg.integrator);
    arm = std::make_unique<SimulatedArm<N>>(*plant, path, cfg);
  }

  const long n = std::max(1L, std::lround(opt.duration / T));
  const long period_ns = std::lround(T * 1e9);
  for (auto* v : {&r.period_jitter, &r.wake_latency, &r.step_latency, &r.command_latency, &r.plant_advance})
    v->reserve(static_cast<std::size_t>(n));
  auto account = [&](const ArmSample<N>& s) {
    if (!opt.commands.empty()) r.commands.push_back({s.t, s.u.tau, s.u.F_b, static_cast<int>(s.u.fault), s.measured});
    const auto& c = s.u;
    if (c.fault != ControllerFault::Ok) ++r.faults;
    if (s.observer != ObserverStatus::Ok) ++r.observer_rejects;
    if (!std::isfinite(c.tau) || !std::isfinite(c.F_b)) r.commands_finite = false;
    r.max_abs_tau = std::max(r.max_abs_tau, std::abs(c.tau));
    r.max_abs_F = std::max(r.max_abs_F, std::abs(c.F_b));
    if (s.measured) r.max_tracking_error = std::max(r.max_tracking_error, std::abs(s.m.theta - ref.evaluate(s.t).r));
  };
  // sample 0 before the schedule: the first advance builds the simulated plant's exponentials at
  // the first command (SimulatedArm::advance); the UDP arm's first measurement ends its start-up
  if (!opt.commands.empty()) r.commands.reserve(static_cast<std::size_t>(n + 1));
  account(control_sample(*arm, path, ref));
  arm->advance();
  timespec next{}, prev_wake{}, wake{}, t_cmd{}, t_rt{}, t_plant{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  add_ns(next, 2 * period_ns);  // start two periods ahead
  for (long k = 0; k < n; ++k) {
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    clock_gettime(CLOCK_MONOTONIC, &wake);
    // --- deadline-critical part: read -> command -> write -> observer (loop/arm_loop.hpp) ---
    const ArmSample<N> s = control_sample(*arm, path, ref, [&] { clock_gettime(CLOCK_MONOTONIC, &t_cmd); });
    clock_gettime(CLOCK_MONOTONIC, &t_rt);
    // --- not real-time: the period passes (the simulated arm integrates it, in lock-step) ---
    arm->advance();
    clock_gettime(CLOCK_MONOTONIC, &t_plant);

    r.wake_latency.push_back(1e-3 * ns_between(next, wake));
    if (k > 0) r.period_jitter.push_back(1e-3 * (ns_between(prev_wake, wake) - static_cast<double>(period_ns)));
    r.command_latency.push_back(1e-3 * ns_between(wake, t_cmd));
    r.step_latency.push_back(1e-3 * ns_between(wake, t_rt));
    r.plant_advance.push_back(1e-3 * ns_between(t_rt, t_plant));
    prev_wake = wake;
    ++r.periods;
    account(s);
    add_ns(next, period_ns);
    if (before(next, t_plant)) {  // overrun: skip to the next boundary still ahead
      ++r.overruns;
      while (before(next, t_plant)) {
        add_ns(next, period_ns);
        ++r.skipped;
      }
    }
  }
  r.arm_faults = arm->faults();
}

void* loop_thread(void* p) {
  auto* a = static_cast<LoopArgs*>(p);
  try {
    const auto& d = a->cfg->discretization;
    if (d.method == flexarm::SpatialMethod::Chebyshev && d.nodes == 20)
      run_loop<20>(*a->cfg, *a->opt, *a->out);  // the default size, compile-time
    else
      run_loop<Eigen::Dynamic>(*a->cfg, *a->opt, *a->out);
  } catch (const std::exception& e) {
    a->out->error = e.what();
  }
  return nullptr;
}

void print_stats(const Stats& s) {
  std::printf("  %-22s %7ld %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f\n", s.name.c_str(), s.count, s.min, s.median, s.p99,
              s.p999, s.max, s.mean);
}

// The statistics as CSV, written atomically (io/csv_writer.hpp). Throws std::runtime_error.
void write_csv(const std::string& path, const std::vector<Stats>& rows, const LoopResult& r, const Options& o) {
  std::ostringstream f;
  f.precision(9);
  f << "quantity,unit,count,min,median,p99,p999,max,mean\n";
  for (const Stats& s : rows)
    f << s.name << ",us," << s.count << ',' << s.min << ',' << s.median << ',' << s.p99 << ',' << s.p999 << ',' << s.max
      << ',' << s.mean << '\n';
  f << "# rate_hz=" << o.rate << " duration_s=" << o.duration << " periods=" << r.periods << " overruns=" << r.overruns
    << " skipped=" << r.skipped << " faults=" << r.faults << " observer_rejects=" << r.observer_rejects << '\n';
  write_text_atomically(path, f.str());
}

// The command of every sample, exactly (%.17g), written atomically. Throws std::runtime_error.
void write_commands(const std::string& path, const LoopResult& r) {
  std::string f = "k,t,tau,F_b,fault,measured\n";
  char line[160];
  for (std::size_t k = 0; k < r.commands.size(); ++k) {
    const auto& c = r.commands[k];
    std::snprintf(line, sizeof line, "%zu,%.17g,%.17g,%.17g,%d,%d\n", k, c.t, c.tau, c.F_b, c.fault, c.measured ? 1 : 0);
    f += line;
  }
  write_text_atomically(path, f);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"flexarm-rt: observer + MPOC controller in a fixed-rate thread, with the simulated arm in lock-step"};
  app.add_option("--rate", opt.rate, "loop rate [Hz]")->check(CLI::Range(1.0, 100000.0))->capture_default_str();
  app.add_option("--duration", opt.duration, "run time [s]")->check(CLI::Range(1e-3, 3600.0))->capture_default_str();
  app.add_option("--csv", opt.csv, "write the statistics to this CSV file (atomically)");
  app.add_option("--config", opt.config, "YAML configuration (docs/config.md); default: the demo scenario")->check(CLI::ExistingFile);
  app.add_option("--set", opt.overrides, "override a configuration key: key=value (repeatable)");
  app.add_option("--priority", opt.priority, "SCHED_FIFO priority of the loop thread")->check(CLI::Range(1, 99))->capture_default_str();
  app.add_flag("--no-rt", opt.no_rt, "do not ask for SCHED_FIFO and mlockall");
  app.add_option("--arm", opt.arm, "the arm: sim (the config's simulated arm, in lock-step) or udp://127.0.0.1:PORT "
                 "(flexarm-sim serve-arm in another process)")->capture_default_str();
  app.add_option("--arm-timeout", opt.arm_timeout, "udp arm: how long a sample waits for its measurement [s] (default: half a period)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--commands", opt.commands, "write the command of every sample (k,t,tau,F_b,fault,measured) to this CSV file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }

  SimulationConfig cfg;
  try {
    char period[64];
    std::snprintf(period, sizeof period, "sampling.period=%.17g", 1.0 / opt.rate);
    std::vector<std::string> ov = {period};
    ov.insert(ov.end(), opt.overrides.begin(), opt.overrides.end());
    cfg = opt.config.empty() ? load_config_string(kDemoYaml, ov, "flexarm-rt demo scenario") : load_config(opt.config, ov);
    check_sampled_arm_config(cfg);  // loop/arm_loop.hpp
    if (opt.arm != "sim") {
      opt.udp = parse_arm_address(opt.arm);
      if (cfg.observer.type == flexarm::ObserverKind::None)
        throw std::invalid_argument("--arm udp: observer.type none reads the arm's whole beam state, which the packet does not "
                                    "carry (docs/embedding.md, \"The arm interface\"): choose an observer");
    }
    if (std::abs(cfg.sampling_period * opt.rate - 1.0) > 1e-6)
      throw std::invalid_argument("sampling.period must be 1 / --rate");
    cfg.sampling_period = 1.0 / opt.rate;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-rt: configuration error: %s\n", e.what());
    return kExitConfig;
  }

  // Real-time setup: lock memory, then a SCHED_FIFO thread. Both may be refused.
  std::string mlock_note = "mlockall: not requested (--no-rt)";
  if (!opt.no_rt) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      mlock_note = "mlockall(MCL_CURRENT | MCL_FUTURE): ok (pages locked)";
    else
      mlock_note = std::string("NOTE: mlockall(MCL_CURRENT | MCL_FUTURE) not permitted (") + std::strerror(errno) +
                   "): page faults may add latency";
  }
  LoopResult res;
  LoopArgs args{&cfg, &opt, &res};
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, 1 << 20);  // the loop's objects need ~100 kB
  std::string sched_note = "scheduling: default policy (--no-rt)";
  bool fifo = false;
  if (!opt.no_rt) {
    sched_param sp{};
    sp.sched_priority = opt.priority;
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    pthread_attr_setschedparam(&attr, &sp);
    fifo = true;
  }
  pthread_t th;
  const bool locked = mlock_note.rfind("mlockall(", 0) == 0;
  auto unlock_if_eagain = [&](int e) {
    if (e != EAGAIN || !locked) return false;  // the locked stack exceeds RLIMIT_MEMLOCK
    munlockall();
    mlock_note = std::string("NOTE: memory unlocked again: the loop thread could not start with locked memory (") +
                 std::strerror(e) + "): page faults may add latency";
    return true;
  };
  int rc = pthread_create(&th, &attr, loop_thread, &args);
  if (unlock_if_eagain(rc)) rc = pthread_create(&th, &attr, loop_thread, &args);
  if (rc == EPERM && fifo) {  // no permission for SCHED_FIFO: run under the default policy
    sched_note = std::string("NOTE: SCHED_FIFO priority ") + std::to_string(opt.priority) + " not permitted (" +
                 std::strerror(rc) + "): running under SCHED_OTHER, expect larger jitter";
    pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
    fifo = false;
    rc = pthread_create(&th, &attr, loop_thread, &args);
    if (unlock_if_eagain(rc)) rc = pthread_create(&th, &attr, loop_thread, &args);
  }
  if (rc == 0 && fifo) sched_note = "scheduling: SCHED_FIFO priority " + std::to_string(opt.priority);
  pthread_attr_destroy(&attr);
  if (rc != 0) {
    std::fprintf(stderr, "flexarm-rt: cannot start the loop thread: %s\n", std::strerror(rc));
    return kExitRuntime;
  }
  pthread_join(th, nullptr);
  if (!res.error.empty()) {
    std::fprintf(stderr, "flexarm-rt: run-time error after %ld periods: %s\n", res.periods, res.error.c_str());
    return kExitRuntime;
  }

  const std::vector<Stats> rows = {stats("period_jitter", res.period_jitter), stats("wake_latency", res.wake_latency),
                                   stats("step_latency", res.step_latency), stats("command_latency", res.command_latency),
                                   stats("plant_advance", res.plant_advance)};
  std::printf("flexarm-rt: %g Hz for %g s, %s %d nodes, N %s\n", opt.rate, opt.duration, flexarm::config_value(cfg, "discretization.method").c_str(),
              cfg.discretization.nodes,
              (cfg.discretization.method == flexarm::SpatialMethod::Chebyshev && cfg.discretization.nodes == 20) ? "fixed (20)" : "dynamic");
  std::printf("  %s\n  %s\n", sched_note.c_str(), mlock_note.c_str());
  std::printf("  step latency = sensor + MPOC + observer (wake-up to end of observer step); command latency = wake-up\n"
              "  to command; plant_advance = simulated arm (the config's integrator, not real-time), run after the real-time part\n");
  std::printf("  %-22s %7s %10s %10s %10s %10s %10s %10s   [us]\n", "quantity", "count", "min", "median", "p99", "p99.9",
              "max", "mean");
  for (const Stats& s : rows) print_stats(s);
  std::printf("  periods %ld, overruns %ld (skipped %ld periods), controller faults %ld, observer rejections %ld\n",
              res.periods, res.overruns, res.skipped, res.faults, res.observer_rejects);
  const ArmFaultCounts& af = res.arm_faults;
  std::printf("  arm faults: missed %ld, stale %ld, skipped %ld, malformed %ld, send failed %ld\n", af.missed, af.stale,
              af.skipped, af.malformed, af.send_failed);
  std::printf("  max |theta_measured - theta_r| = %.3g rad, max |tau| = %.3g N m, max |F_b| = %.3g N, commands %s\n",
              res.max_tracking_error, res.max_abs_tau, res.max_abs_F, res.commands_finite ? "finite" : "NOT FINITE");
  if (!opt.csv.empty()) {
    try {
      write_csv(opt.csv, rows, res, opt);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flexarm-rt: cannot write %s: %s\n", opt.csv.c_str(), e.what());
      return kExitRuntime;
    }
  }
  if (!opt.commands.empty()) {
    try {
      write_commands(opt.commands, res);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flexarm-rt: cannot write %s: %s\n", opt.commands.c_str(), e.what());
      return kExitRuntime;
    }
  }
  return res.commands_finite ? 0 : kExitRuntime;
}
