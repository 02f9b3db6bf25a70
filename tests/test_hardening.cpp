// Hardening (docs/hardening.md): bad configs and data files through the real binary (table
// driven: message fragment, exit code, no output file), the fault flags of the real-time path
// (non-finite and out-of-range measurements, diverged estimate, the CSV columns), `validate`,
// no partial output when a run is killed, and byte-identical output for the same config + seed.
// Sweep --jobs 1 vs 2 identity is in test_sweep.cpp (SweepCli.JobsOneAndTwoGiveByteIdenticalOutputs).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "flexarm/beam/shapes.hpp"
#include "flexarm/control/mpoc.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/input_table.hpp"
#include "flexarm/io/run_output.hpp"
#include "flexarm/io/sweep.hpp"
#include "flexarm/loop/closed_loop.hpp"
#include "flexarm/loop/realtime_path.hpp"
#include "flexarm/observer/pde_observer.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace flexarm;
using flexarm::test_support::make_temp_dir;
using flexarm::test_support::read_file;
using flexarm::test_support::run_binary;
using flexarm::test_support::shell_quote;
using flexarm::test_support::write_file;

namespace {

// A short valid open-loop run (50 samples, N = 8), with and without its inputs line.
#define FLEXARM_SHORT_BASE \
  "discretization: {method: chebyshev, nodes: 8}\n" \
  "sampling: {period: 1.0e-3}\n" \
  "simulation: {t_end: 0.05}\n" \
  "controller: {type: none}\n"
const char* kShort = FLEXARM_SHORT_BASE "inputs: {tau: 1.0}\n";
const char* kShortTable = FLEXARM_SHORT_BASE "inputs: {type: file, file: table.csv}\n";

const char* kRunHeader = "t,tau,F_b,theta,w_tip";

// Every file of dir whose name looks like an output (anything but the inputs the case wrote).
std::vector<std::string> outputs_in(const fs::path& dir, const std::vector<std::string>& inputs) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    bool input = false;
    for (const auto& i : inputs) input = input || rel == i;
    if (!input) out.push_back(rel);
  }
  return out;
}

struct BadInput {
  const char* name;
  /// files written into a fresh directory: {name, content} (cfg.yaml is the usual config)
  std::vector<std::pair<std::string, std::string>> files;
  /// flexarm-sim arguments (run in that directory)
  std::string args;
  int exit_code;
  std::vector<std::string> fragments;  ///< all must appear in stderr
};
void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

std::pair<std::string, std::string> cfg(const std::string& text) { return {"cfg.yaml", text}; }
std::pair<std::string, std::string> short_cfg_with(const std::string& extra) { return {"cfg.yaml", std::string(kShort) + extra}; }
const std::string kRun = "run cfg.yaml -o out.csv --summary out_summary.csv --profile out_profile.csv";
const std::string kValidate = "validate cfg.yaml";
// identify: a valid config, a data file
const std::string kIdentify = "identify cfg.yaml --data data.csv -o fitted.yaml";
std::pair<std::string, std::string> fixed_table_cfg() { return {"cfg.yaml", kShortTable}; }

const std::vector<BadInput>& bad_inputs() {
  static const std::vector<BadInput> cases = {
      // ---- configuration files: exit 2, file:line:col and key path in the message
      {"UnknownSection", {cfg("plnt:\n  EI: 1\n")}, kRun, 2, {"cfg.yaml:1:1", "unknown key 'plnt'", "did you mean 'plant'"}},
      {"UnknownKeyInSection", {cfg("plant:\n  EJ: 4500\n")}, kRun, 2, {"cfg.yaml:2:3", "plant.EJ", "did you mean 'plant.EI'"}},
      {"TopLevelLeafName", {cfg("EI: 4500\n")}, kValidate, 2, {"cfg.yaml:1:1", "did you mean 'plant.EI'"}},
      {"NotANumber", {cfg("plant:\n  EI: abc\n")}, kRun, 2, {"cfg.yaml:2:7", "plant.EI", "expected a number"}},
      {"NegativeEI", {cfg("plant:\n  rho_A: 0.2\n  EI: -1\n")}, kRun, 2, {"cfg.yaml:3:7", "plant.EI"}},
      {"ZeroLength", {cfg("plant:\n  length: 0\n")}, kValidate, 2, {"cfg.yaml:2:11", "plant.length"}},
      {"NodesTooFew", {cfg("discretization:\n  nodes: 2\n")}, kRun, 2, {"cfg.yaml:2:10", "discretization.nodes", "[4, 64]"}},
      {"NodesTooManyChebyshev", {cfg("discretization:\n  nodes: 100\n")}, kValidate, 2, {"discretization.nodes", "[4, 64]"}},
      {"NodesNotInteger", {cfg("discretization:\n  nodes: 3.5\n")}, kValidate, 2, {"cfg.yaml:2:10", "expected an integer"}},
      {"PeriodZero", {cfg("sampling:\n  period: 0\n")}, kRun, 2, {"cfg.yaml:2:11", "sampling.period", "> 0"}},
      {"TEndNegative", {cfg("simulation:\n  t_end: -1\n")}, kRun, 2, {"cfg.yaml:2:10", "simulation.t_end", "> 0"}},
      {"PeriodLongerThanTEnd", {cfg("sampling:\n  period: 2\nsimulation:\n  t_end: 1\n")}, kRun, 2,
       {"cfg.yaml:2:11", "sampling.period", "<= simulation.t_end"}},
      {"RtolBelowRoundOff", {cfg("integrator:\n  rtol: 1.0e-20\n")}, kRun, 2, {"cfg.yaml:2:9", "integrator.rtol", ">= 1e-14"}},
      {"RtolOne", {cfg("integrator:\n  rtol: 1\n")}, kValidate, 2, {"integrator.rtol", "< 1"}},
      {"AtolHuge", {cfg("integrator:\n  atol: 5\n")}, kValidate, 2, {"cfg.yaml:2:9", "integrator.atol", "< 1"}},
      {"MaxOrderSix", {cfg("integrator:\n  max_order: 6\n")}, kValidate, 2, {"integrator.max_order", "[1, 5]"}},
      {"InvalidYaml", {cfg("plant: [1, 2\n")}, kRun, 2, {"cfg.yaml:", "invalid YAML"}},
      {"TopLevelList", {cfg("- 1\n- 2\n")}, kValidate, 2, {"cfg.yaml:1:1", "top level must be a map"}},
      {"DuplicateKey", {cfg("plant:\n  EI: 1\n  EI: 2\n")}, kValidate, 2, {"cfg.yaml:3:3", "plant.EI", "duplicate key"}},
      {"NotFinite", {cfg("plant:\n  EI: .nan\n")}, kValidate, 2, {"cfg.yaml:2:7", "plant.EI", "finite"}},
      {"SectionNotAMap", {cfg("plant: 5\n")}, kValidate, 2, {"cfg.yaml:1:8", "plant", "expected a map"}},
      {"BadBool", {cfg("controller:\n  pds:\n    continuous: maybe\n")}, kValidate, 2,
       {"cfg.yaml:3:17", "controller.pds.continuous", "expected a bool"}},
      {"UnknownController", {cfg("controller:\n  type: lqr\n")}, kRun, 2, {"cfg.yaml:2:9", "controller.type", "'lqr'"}},
      {"RhoInfOutOfRange", {cfg("observer:\n  rho_inf: 2\n")}, kValidate, 2, {"cfg.yaml:2:12", "observer.rho_inf", "[0, 1]"}},
      {"NegativeSigma", {cfg("sensors:\n  type: noisy\n  sigma: -0.1\n")}, kValidate, 2, {"cfg.yaml:3:10", "sensors.sigma"}},
      {"NegativeFaultLimit", {cfg("faults:\n  theta_max: -1\n")}, kValidate, 2, {"cfg.yaml:2:14", "faults.theta_max", ">= 0"}},
      {"InitialEstimateBeyondDivergenceBound", {cfg("faults:\n  estimate_max: 0.05\n")}, kValidate, 2,
       {"initial.w_tip_hat", "faults.estimate_max"}},
      {"SetUnknownKey", {cfg(kShort)}, "validate cfg.yaml --set plant.EJ=3", 2, {"--set 'plant.EJ=3'", "did you mean 'plant.EI'"}},
      {"SetBadValue", {cfg(kShort)}, kRun + " --set simulation.t_end=abc", 2, {"simulation.t_end", "expected a number"}},
      {"MissingConfigFile", {}, kRun, 2, {"cfg.yaml", "cannot open configuration file"}},
      {"ContinuousPds", {cfg("loop:\n  mode: continuous\n")}, kValidate, 2, {"loop.mode", "'continuous' is for controller.type 'mpoc'"}},
      // ---- open-loop input tables (inputs.file): exit 2, file:line and column
      {"TableMissingColumn", {fixed_table_cfg(), {"table.csv", "t,tau\n0,1\n1,2\n"}}, kRun, 2, {"table.csv:1", "missing column", "F_b"}},
      {"TableNotIncreasing", {fixed_table_cfg(), {"table.csv", "t,tau,F_b\n0,0,0\n0.5,1,1\n0.5,2,2\n"}}, kRun, 2,
       {"table.csv:4", "strictly increasing"}},
      {"TableBadCell", {fixed_table_cfg(), {"table.csv", "t,tau,F_b\n0,0,0\n1,x,1\n"}}, kRun, 2, {"table.csv:3", "column tau", "'x'"}},
      {"TableNaNCell", {fixed_table_cfg(), {"table.csv", "t,tau,F_b\n0,nan,0\n"}}, kRun, 2, {"table.csv:2", "not a finite number"}},
      {"TableRaggedRow", {fixed_table_cfg(), {"table.csv", "t,tau,F_b\n0,0,0\n1,1\n"}}, kRun, 2, {"table.csv:3", "expected 3 cells"}},
      {"TableHeaderOnly", {fixed_table_cfg(), {"table.csv", "t,tau,F_b\n"}}, kRun, 2, {"table.csv", "no data rows"}},
      {"TableEmpty", {fixed_table_cfg(), {"table.csv", ""}}, kRun, 2, {"table.csv", "empty file"}},
      {"TableMissingFile", {fixed_table_cfg()}, kRun, 2, {"inputs.file", "cannot open"}},
      // ---- identification data (identify --data): exit 2, no fitted file
      {"IdentifyMissingColumn", {cfg(kShort), {"data.csv", "t,tau,F_b,theta\n0,0,0,0\n0.001,1,0,0\n"}}, kIdentify, 2,
       {"data.csv:1", "missing column", "w_tip"}},
      {"IdentifyOneRow", {cfg(kShort), {"data.csv", std::string(kRunHeader) + "\n0,0,0,0,0\n"}}, kIdentify, 2,
       {"data.csv", "at least 2 data rows"}},
      {"IdentifyBadCell", {cfg(kShort), {"data.csv", std::string(kRunHeader) + "\n0,0,0,0,0\n0.001,1,0,abc,0\n"}}, kIdentify, 2,
       {"data.csv:3", "column theta"}},
      {"IdentifyTimeBackwards", {cfg(kShort), {"data.csv", std::string(kRunHeader) + "\n0.002,0,0,0,0\n0.001,1,0,0,0\n"}},
       kIdentify, 2, {"data.csv:3", "strictly increasing"}},
      {"IdentifyInfCell", {cfg(kShort), {"data.csv", std::string(kRunHeader) + "\n0,0,0,0,0\n0.001,inf,0,0,0\n"}}, kIdentify, 2,
       {"data.csv:3", "not a finite number"}},
      {"IdentifyW3Missing", {cfg(kShort), {"data.csv", std::string(kRunHeader) + "\n0,0,0,0,0\n0.001,1,0,0,0\n"}},
       kIdentify + " --use-w3", 2, {"data.csv:1", "w3_tip"}},
      // ---- sweep specs: exit 2, nothing written in the output directory
      {"SweepUnknownSpecKey", {cfg(kShort), {"spec.yaml", "base: cfg.yaml\ngird: {}\n"}}, "sweep spec.yaml -d sw", 2,
       {"spec.yaml:2:1", "unknown sweep spec key 'gird'"}},
      {"SweepZipLengths", {cfg(kShort), {"spec.yaml", "base: cfg.yaml\ngrid:\n  zip:\n    plant.EI: [1, 2]\n    plant.rho_A: [3]\n"}},
       "sweep spec.yaml -d sw", 2, {"spec.yaml", "zip"}},
      {"SweepBadSweptValue", {cfg(kShort), {"spec.yaml", "base: cfg.yaml\ngrid:\n  cartesian:\n    plant.EI: [4500, abc]\n"}},
       "sweep spec.yaml -d sw", 2, {"spec.yaml:4", "plant.EI", "expected a number"}},
      {"SweepUnknownSweptKey", {cfg(kShort), {"spec.yaml", "base: cfg.yaml\ngrid:\n  cartesian:\n    plant.EJ: [1, 2]\n"}},
       "sweep spec.yaml -d sw", 2, {"spec.yaml:4", "plant.EJ", "did you mean 'plant.EI'"}},
      {"SweepMissingBase", {{"spec.yaml", "base: nowhere.yaml\n"}}, "sweep spec.yaml -d sw", 2, {"nowhere.yaml"}},
      {"MergeNotASummary", {{"a.csv", "x,y\n1,2\n"}}, "merge a.csv -o merged.csv", 2, {"a.csv"}},
      // ---- run-time failure: exit 3, the time and IDA's flag name, no output
      {"IntegratorGivesUp", {short_cfg_with("integrator: {type: ida, max_steps: 1}\n")}, kRun, 3,
       {"IDA failed at t = ", "IDA_TOO_MUCH_WORK"}},
      {"ExponentialIntegratorGivesUp", {short_cfg_with("integrator: {type: exponential, max_steps: 1}\n")}, kRun, 3,
       {"exponential stepping failed at t = 0 s", "integrator.max_steps 1"}},
      // ---- command line: exit 1
      {"RunWithoutOutput", {cfg(kShort)}, "run cfg.yaml", 1, {"--output"}},
  };
  return cases;
}

class BadInputs : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputs, ClearErrorExitCodeAndNoOutput) {
#ifndef FLEXARM_SIM_PATH
  GTEST_SKIP() << "flexarm-sim not built";
#else
  const BadInput& c = GetParam();
  const fs::path dir = make_temp_dir(std::string("bad_") + c.name);
  std::vector<std::string> inputs;
  for (const auto& [name, text] : c.files) {
    write_file(dir / name, text);
    inputs.push_back(name);
  }
  const auto r = run_binary(dir, FLEXARM_SIM_PATH, c.args);
  EXPECT_EQ(r.code, c.exit_code) << r.err;
  for (const std::string& f : c.fragments) EXPECT_NE(r.err.find(f), std::string::npos) << "missing '" << f << "' in: " << r.err;
  EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.find("wrote") == std::string::npos) << r.out;
  EXPECT_EQ(outputs_in(dir, inputs), std::vector<std::string>{}) << "a failed command left files behind";
  fs::remove_all(dir);
#endif
}

INSTANTIATE_TEST_SUITE_P(Hardening, BadInputs, ::testing::ValuesIn(bad_inputs()),
                         [](const ::testing::TestParamInfo<BadInput>& i) { return std::string(i.param.name); });

TEST(BadInputsTable, HasAtLeastThirtyConfigAndDataCases) {
  int configs = 0, data = 0;
  for (const auto& c : bad_inputs()) {
    bool has_data = false;
    for (const auto& f : c.files) has_data = has_data || f.first != "cfg.yaml";
    (has_data ? data : configs)++;
  }
  EXPECT_GE(configs + data, 30);
  EXPECT_GE(data, 10);
}

// ---- validate ---------------------------------------------------------------------------------

TEST(Validate, PrintsTheResolvedConfigWhichReadsBackIdentically) {
#ifndef FLEXARM_SIM_PATH
  GTEST_SKIP() << "flexarm-sim not built";
#else
  const fs::path dir = make_temp_dir("validate");
  write_file(dir / "cfg.yaml", "plant:\n  EI: 4000\n");
  const auto r = run_binary(dir, FLEXARM_SIM_PATH, "validate cfg.yaml --set discretization.nodes=10");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("is valid"), std::string::npos);
  // every key, with the defaults filled in and the overrides applied
  SimulationConfig expected;
  expected.plant.EI = 4000;
  expected.discretization.nodes = 10;
  EXPECT_EQ(r.out, dump_config(expected));
  for (const std::string& key : config_keys()) {
    const std::string leaf = key.substr(key.rfind('.') + 1);
    EXPECT_NE(r.out.find(leaf + ":"), std::string::npos) << key;
  }
  write_file(dir / "resolved.yaml", r.out);
  const auto again = run_binary(dir, FLEXARM_SIM_PATH, "validate resolved.yaml");
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);
  fs::remove_all(dir);
#endif
}

// ---- fault injection: the real-time path ------------------------------------------------------

struct Rig {
  Rig(bool hold = true) : model(heavy()), op(ChebyshevOperator<double>(1.0, 8)), path(model, op) {
    MpocSettings ms;
    ms.fault_hold = hold;
    path.configure(ObserverSettings{}, ms, SensorSettings{}, 1e-3);
    w0 = tip_load_shape(op, 0.02);
    v0 = Eigen::VectorXd::Zero(op.dofs());
    path.reset(w0, v0);
  }
  static Model heavy() {
    Parameters p;
    p.hub_inertia = 1.0;
    return Model(p);
  }
  Measurement good(double t) const {
    Measurement m;
    m.theta = 0.1 * std::sin(t);
    m.theta_d = 0.1 * std::cos(t);
    m.w_tip = 0.02;
    m.w_tip_d = 0.0;
    m.w3_tip = 0.0;
    return m;
  }
  Model model;
  SpatialOperator<double> op;
  RealTimePath<> path;
  Eigen::VectorXd w0, v0;
  Reference ref = Reference::cosine(0.62, 0.9 * M_PI);
};

TEST(FaultInjection, NonFiniteMeasurementHoldsTheLastCommandAndFlagsIt) {
  Rig rig(/*hold=*/true);
  RealTimePath<>::Command last;
  for (int k = 0; k < 20; ++k) {
    last = rig.path.command(rig.good(k * 1e-3), rig.ref.evaluate(k * 1e-3));
    ASSERT_EQ(last.fault, ControllerFault::Ok);
    ASSERT_EQ(rig.path.advance_observer(rig.good(k * 1e-3), last), ObserverStatus::Ok);
  }
  ASSERT_NE(last.tau, 0.0);
  const Eigen::VectorXd w_before = rig.path.w_hat();
  for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    Measurement m = rig.good(0.02);
    m.theta = bad;
    const auto u = rig.path.command(m, rig.ref.evaluate(0.02));
    EXPECT_EQ(u.fault, ControllerFault::NonFiniteInput);
    EXPECT_EQ(u.tau, last.tau);  // held
    EXPECT_EQ(u.F_b, last.F_b);
    EXPECT_EQ(rig.path.advance_observer(m, u), ObserverStatus::RejectedMeasurement);
    EXPECT_EQ(rig.path.w_hat(), w_before);  // state unchanged
  }
  Measurement m = rig.good(0.02);
  m.w_tip_d = std::nan("");  // only the observer reads it
  EXPECT_EQ(rig.path.advance_observer(m, last), ObserverStatus::RejectedMeasurement);
}

TEST(FaultInjection, ZeroActionCommandsZeroTorqueAndForce) {
  Rig rig(/*hold=*/false);
  RealTimePath<>::Command u;
  for (int k = 0; k < 5; ++k) {
    u = rig.path.command(rig.good(k * 1e-3), rig.ref.evaluate(k * 1e-3));
    rig.path.advance_observer(rig.good(k * 1e-3), u);
  }
  ASSERT_NE(u.tau, 0.0);
  Measurement m = rig.good(0.0);
  m.theta_d = std::nan("");
  u = rig.path.command(m, rig.ref.evaluate(0.0));
  EXPECT_EQ(u.fault, ControllerFault::NonFiniteInput);
  EXPECT_EQ(u.tau, 0.0);
  EXPECT_EQ(u.F_b, 0.0);
}

TEST(FaultInjection, OutOfRangeMeasurementsAreFaultsNotCommands) {
  Rig rig;
  const auto ok = rig.path.command(rig.good(0), rig.ref.evaluate(0));
  ASSERT_EQ(ok.fault, ControllerFault::Ok);
  rig.path.advance_observer(rig.good(0), ok);
  struct Case {
    const char* what;
    double Measurement::*field;
    double value;
    ControllerFault fault;  // controller's (Ok: the controller does not read it)
  };
  const Case cases[] = {{"theta 1e6 rad", &Measurement::theta, 1e6, ControllerFault::MeasurementOutOfRange},
                        {"theta_d 1e5 rad/s", &Measurement::theta_d, 1e5, ControllerFault::MeasurementOutOfRange},
                        {"w_tip 0.9 m > 0.5 l", &Measurement::w_tip, 0.9, ControllerFault::Ok},
                        {"w_tip_d 1e4 m/s", &Measurement::w_tip_d, 1e4, ControllerFault::Ok}};
  for (const Case& c : cases) {
    Measurement m = rig.good(0);
    m.*c.field = c.value;
    const auto u = rig.path.command(m, rig.ref.evaluate(0));
    EXPECT_EQ(u.fault, c.fault) << c.what;
    if (c.fault != ControllerFault::Ok) {
      EXPECT_EQ(u.tau, ok.tau) << c.what;
      EXPECT_EQ(u.F_b, ok.F_b) << c.what;
    }
    EXPECT_EQ(rig.path.advance_observer(m, u), ObserverStatus::RejectedMeasurement) << c.what;
  }
  // a limit of 0 switches the check off
  MpocSettings ms;
  ms.limits.theta_max = 0;
  RealTimePath<> open(rig.model, rig.op);
  open.configure(ObserverSettings{}, ms, SensorSettings{}, 1e-3);
  open.reset(rig.w0, rig.v0);
  Measurement m = rig.good(0);
  m.theta = 1e6;
  EXPECT_NE(open.command(m, rig.ref.evaluate(0)).fault, ControllerFault::MeasurementOutOfRange);
}

TEST(FaultInjection, DivergedEstimateIsDetectedAndTheControllerHolds) {
  Rig rig;
  const auto ok = rig.path.command(rig.good(0), rig.ref.evaluate(0));
  rig.path.advance_observer(rig.good(0), ok);
  // an estimate beyond faults.estimate_max = 0.5 l: the observer reports Diverged, the
  // controller given that estimate returns the safe command with fault 5
  const Eigen::VectorXd far = tip_load_shape(rig.op, 0.8);
  std::get<PdeObserver<double>>(rig.path.observer()).reset(far, rig.v0);  // the observer only
  const auto u = rig.path.command(rig.good(0), rig.ref.evaluate(0));
  EXPECT_EQ(u.fault, ControllerFault::EstimateOutOfRange);
  EXPECT_EQ(u.tau, ok.tau);
  EXPECT_EQ(rig.path.advance_observer(rig.good(0), u), ObserverStatus::Diverged);
  EXPECT_TRUE(rig.path.w_hat().allFinite());
  // a reset to a sane estimate recovers
  rig.path.reset(rig.w0, rig.v0);
  EXPECT_EQ(rig.path.command(rig.good(0), rig.ref.evaluate(0)).fault, ControllerFault::Ok);
}

TEST(FaultInjection, ObserverEstimateLeavingTheBoundIsReportedAsDiverged) {
  // the PD injection pulls the estimate towards a measured tip deflection of 0.4 m (static
  // balance of kp M = 5000 N/m against the beam's 3 EI / l^3 = 13500 N/m: w_hat(l) ~ 0.1 m);
  // with faults.estimate_max = 0.05 (5 cm on the 1 m beam) the observer reports Diverged as
  // soon as its estimate passes that bound, and keeps a finite state
  const Model model = Rig::heavy();
  const SpatialOperator<double> op = ChebyshevOperator<double>(1.0, 8);
  PdeObserver<double> obs(model, op);
  ObserverSettings os;
  os.limits.estimate_max = 0.05;
  obs.configure(os, 1e-3);
  obs.reset(Eigen::VectorXd::Zero(op.dofs()), Eigen::VectorXd::Zero(op.dofs()));
  Measurement m;
  m.w_tip = 0.4;
  ObserverStatus st = ObserverStatus::Ok;
  int k = 0;
  for (; k < 5000 && st == ObserverStatus::Ok; ++k) st = obs.step(m, 0.0, 0.0);
  EXPECT_EQ(st, ObserverStatus::Diverged) << "after " << k << " steps";
  EXPECT_GT(k, 5);  // the first steps (estimate still below 5 cm) are Ok
  EXPECT_GT(obs.w_hat().cwiseAbs().maxCoeff(), 0.05);
  EXPECT_TRUE(obs.w_hat().allFinite());
}

TEST(FaultInjection, InvalidLimitsAreRejectedAtConfigure) {
  MpocSettings ms;
  ms.limits.estimate_max = -1;
  EXPECT_THROW(validate_mpoc_settings(ms), std::invalid_argument);
  ObserverSettings os;
  os.limits.theta_max = std::nan("");
  EXPECT_THROW(validate_observer_settings(os, 1e-3), std::invalid_argument);
}

// The fault flag reaches the CSV: a closed-loop MPOC run whose hub measurement is out of range
// (faults.theta_max below the initial angle's neighbourhood) commands the safe zero torque,
// controller_fault = 4 on every such sample.
TEST(FaultInjection, TheCsvRecordsTheFaultFlag) {
  const fs::path dir = make_temp_dir("fault_csv");
  SimulationConfig c = load_config_string(
      "discretization: {nodes: 8}\nsimulation: {t_end: 0.02}\nplant: {hub_inertia: 1.0}\n"
      "controller: {type: mpoc, mpoc: {fault_action: zero}}\ninitial: {theta: 0.3}\nfaults: {theta_max: 0.31}\n");
  c.faults.theta_max = 0.2;  // below theta(0) = 0.3 (the loader requires initial.theta within the limit)
  run_to_csv(c, {(dir / "run.csv").string(), "", ""});
  const CsvColumns cols = read_csv_columns((dir / "run.csv").string(), {"controller_fault", "tau", "F_b", "observer_status"});
  ASSERT_GT(cols.rows(), 10u);
  for (std::size_t i = 0; i < cols.rows(); ++i) {
    EXPECT_EQ(cols["controller_fault"][i], 4.0) << "row " << i;
    EXPECT_EQ(cols["tau"][i], 0.0) << "row " << i;
    EXPECT_EQ(cols["F_b"][i], 0.0) << "row " << i;
  }
  fs::remove_all(dir);
}

TEST(FaultInjection, ConfigRejectsAnInitialAngleOutsideTheLimit) {
  EXPECT_THROW(load_config_string("initial: {theta: 0.3}\nfaults: {theta_max: 0.2}\n"), ConfigError);
}

// ---- no partial output ------------------------------------------------------------------------

#ifdef FLEXARM_SIM_PATH
/// Starts flexarm-sim with args in dir; returns the pid.
pid_t spawn(const fs::path& dir, const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(127);
    std::vector<char*> argv;
    std::string bin = FLEXARM_SIM_PATH;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits until path exists (or the timeout passes).
bool wait_for(const fs::path& path, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(path)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

class KilledRun : public ::testing::TestWithParam<int> {};

// A long run killed midway (after its .tmp files appeared and ~1 s of simulation): no output
// file exists under its final name. SIGTERM and SIGINT also remove the .tmp files; SIGKILL
// cannot be handled and leaves only the clearly named <out>.tmp.
TEST_P(KilledRun, LeavesNoOutputFile) {
  const int sig = GetParam();
  const fs::path dir = make_temp_dir("killed");
  write_file(dir / "long.yaml",
             "discretization: {nodes: 8}\nsimulation: {t_end: 1000}\ncontroller: {type: none}\ninputs: {tau: 1.0}\n");
  const pid_t pid = spawn(dir, {"run", "long.yaml", "-o", "out.csv", "--profile", "prof.csv", "--summary", "sum.csv"});
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for(dir / "out.csv.tmp", 30)) << "the run did not start";
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ASSERT_EQ(::kill(pid, sig), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended on its own (status " << status << ")";
  EXPECT_EQ(WTERMSIG(status), sig);
  for (const char* f : {"out.csv", "prof.csv", "sum.csv"}) EXPECT_FALSE(fs::exists(dir / f)) << f;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name == "long.yaml") continue;
    if (sig == SIGKILL)
      EXPECT_EQ(name.substr(name.size() - 4), ".tmp") << name;
    else
      ADD_FAILURE() << "left behind after signal " << sig << ": " << name;
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Hardening, KilledRun, ::testing::Values(SIGTERM, SIGINT, SIGKILL),
                         [](const ::testing::TestParamInfo<int>& i) {
                           return i.param == SIGTERM ? std::string("SIGTERM")
                                                     : i.param == SIGINT ? std::string("SIGINT") : std::string("SIGKILL");
                         });
#endif

TEST(AtomicWrite, FailedRenameIsAnErrorAndLeavesNoTemporary) {
  const fs::path dir = make_temp_dir("atomic");
  fs::create_directory(dir / "target");
  write_file(dir / "target" / "x", "occupied");  // rename onto a non-empty directory fails
  EXPECT_THROW(write_text_atomically((dir / "target").string(), "text"), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir / "target.tmp"));
  fs::remove_all(dir);
}

// ---- determinism ------------------------------------------------------------------------------

// The same config and seed give byte-identical CSV (noisy sensors, observer, sampled MPOC with
// adaptation: every source of randomness and every floating-point path), a different seed a
// different one. The sweep's thread count: test_sweep.cpp.
TEST(Determinism, SameConfigAndSeedGiveByteIdenticalCsv) {
#ifndef FLEXARM_SIM_PATH
  GTEST_SKIP() << "flexarm-sim not built";
#else
  const fs::path dir = make_temp_dir("determinism");
  write_file(dir / "cfg.yaml",
             "discretization: {nodes: 8}\nsimulation: {t_end: 0.2}\nplant: {hub_inertia: 1.0}\n"
             "sensors: {type: noisy, seed: 42, w3: strain_gauge}\n"
             "controller: {type: mpoc, mpoc: {adaptation: {enabled: true}}}\n");
  const std::string common = "run cfg.yaml --profile p.csv --summary s.csv ";
  const auto a = run_binary(dir, FLEXARM_SIM_PATH, common + "-o a.csv");
  ASSERT_EQ(a.code, 0) << a.err;
  std::rename((dir / "p.csv").c_str(), (dir / "pa.csv").c_str());
  const auto b = run_binary(dir, FLEXARM_SIM_PATH, common + "-o b.csv");
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_TRUE(read_file(dir / "pa.csv") == read_file(dir / "p.csv")) << "profiles differ";
  const auto c = run_binary(dir, FLEXARM_SIM_PATH, common + "-o c.csv --set sensors.seed=43");
  ASSERT_EQ(c.code, 0) << c.err;
  const std::string ta = read_file(dir / "a.csv"), tb = read_file(dir / "b.csv"), tc = read_file(dir / "c.csv");
  ASSERT_GT(ta.size(), 1000u);
  EXPECT_TRUE(ta == tb) << "same config and seed, different CSV";
  EXPECT_FALSE(ta == tc) << "the seed has no effect: is the noise model used?";
  fs::remove_all(dir);
#endif
}

}  // namespace
