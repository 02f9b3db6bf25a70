// flexarm-sim end to end (the real binary, FLEXARM_SIM_PATH) and the CSV writer it uses.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "analytic.hpp"
#include "test_support.hpp"
#include "flexarm/io/csv_writer.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::test_support::make_temp_dir;
using flexarm::test_support::read_file;
using flexarm::test_support::write_file;
using flexarm::test_support::CommandResult;
using flexarm::test_support::run_binary;
using flexarm::test_support::shell_quote;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

std::vector<double> cells(const std::string& line) {
  std::vector<double> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(std::stod(c));
  return out;
}


const char* kHeader =
    "t,theta,theta_d,theta_r,w_tip,w_tip_d,tau,F_b,energy,w3_tip,w2_root,input_power,w_tip_hat,w_tip_hat_d,u_ob,V_ob,z_l2,"
    "e1,e2,V,V_t,V_f,delta1,delta2,xi0,s_hat_M,s_hat_s1,s_hat_s2,s_hat_m,controller_fault,saturated,observer_status,"
    "w_beam_max,xi_beam_max";

// The short open-loop scenario: 50 samples, N = 8, constant hub torque.
const char* kShortConfig =
    "discretization:\n  method: chebyshev\n  nodes: 8\n"
    "sampling:\n  period: 1.0e-3\n"
    "simulation:\n  t_end: 0.05\n  profile_every: 10\n"
    "controller:\n  type: none\n"
    "inputs:\n  tau: 1.0\n";

#ifdef FLEXARM_SIM_PATH
using Result = CommandResult;
#endif

}  // namespace

// not in the anonymous namespace: the TEST_F classes derive from it (-Wsubobject-linkage in a
// unity build)
#ifdef FLEXARM_SIM_PATH
class Cli : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("cli"); }
  void TearDown() override { fs::remove_all(dir_); }
  /// runs `flexarm-sim ARGS` in the temp dir
  Result sim(const std::string& args) { return run_binary(dir_, FLEXARM_SIM_PATH, args); }
  fs::path dir_;
};
#define FLEXARM_REQUIRE_SIM()
#else
class Cli : public ::testing::Test {};
#define FLEXARM_REQUIRE_SIM() GTEST_SKIP() << "FLEXARM_SIM_PATH not defined (flexarm-sim not built)"
#endif

#ifdef FLEXARM_SIM_PATH
TEST_F(Cli, RunWritesTheDocumentedHeaderAndOneRowPerSample) {
  write_file(dir_ / "short.yaml", kShortConfig);
  const Result r = sim("run short.yaml -o out.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("51 rows"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "out.csv.tmp"));
  const auto l = lines(read_file(dir_ / "out.csv"));
  ASSERT_EQ(l.size(), 52u);  // header + t = 0 + 50 samples
  EXPECT_EQ(l[0], kHeader);
  for (std::size_t i = 1; i < l.size(); ++i) {
    const auto v = cells(l[i]);
    ASSERT_EQ(v.size(), 34u) << l[i];
    EXPECT_NEAR(v[0], (i - 1) * 1e-3, 1e-12) << l[i];  // t
    EXPECT_EQ(v[6], 1.0) << l[i];                       // tau = inputs.tau
    EXPECT_EQ(v[7], 0.0) << l[i];                       // F_b
    for (std::size_t k = 0; k < 17; ++k) EXPECT_TRUE(std::isfinite(v[k])) << l[i];
    for (std::size_t k = 17; k < 29; ++k) EXPECT_TRUE(std::isnan(v[k])) << l[i];  // MPOC columns: no MPOC here
    for (std::size_t k = 29; k < 32; ++k) EXPECT_EQ(v[k], 0.0) << l[i];          // no fault, no saturation
    EXPECT_GE(v[32], std::abs(v[4])) << l[i];  // w_beam_max: the tip is one of the points
  }
  EXPECT_EQ(cells(l[1])[1], 0.0);  // initial.theta
}

// --summary writes the metrics as one row; they agree with the metrics recomputed from the run CSV.
TEST_F(Cli, RunSummaryWritesTheMetricsRow) {
  write_file(dir_ / "short.yaml", kShortConfig);
  const Result r = sim("run short.yaml -o out.csv --summary sum.csv --set metrics.t_from=0.02 --set metrics.t_to=0.04");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("metrics on [0.02, 0.04] s (21 samples)"), std::string::npos) << r.out;
  const auto l = lines(read_file(dir_ / "sum.csv"));
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0], "atem_e1,atem_theta,atem_w_tip_hat,atem_w_tip,mim_tau,mim_F_b,t_c,mim_tau_tc,samples,max_w_beam,atem_w_beam");
  const auto v = cells(l[1]);
  ASSERT_EQ(v.size(), 11u);
  // recompute ATEM of theta - theta_r and max |tau| from the run CSV (columns 1, 3, 6)
  const auto rows = lines(read_file(dir_ / "out.csv"));
  double sum = 0, mim = 0;
  int n = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto c = cells(rows[i]);
    if (c[0] < 0.02 - 1e-12 || c[0] > 0.04 + 1e-12) continue;
    sum += std::abs(c[1] - c[3]);
    mim = std::max(mim, std::abs(c[6]));
    ++n;
  }
  EXPECT_EQ(n, 21);
  EXPECT_EQ(v[8], 21.0);
  EXPECT_NEAR(v[1], sum / n, 1e-15 + 1e-12 * sum / n);
  EXPECT_EQ(v[4], mim);
  EXPECT_TRUE(std::isnan(v[0]));  // no MPOC: e1 does not exist
}

TEST_F(Cli, RunOverridesAndOutputDecimation) {
  write_file(dir_ / "short.yaml", kShortConfig);
  const Result r = sim("run short.yaml --set simulation.t_end=0.02 -o out.csv --set simulation.output_every=5 --set inputs.tau=-2");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto l = lines(read_file(dir_ / "out.csv"));
  ASSERT_EQ(l.size(), 1u + 1u + 4u);  // header, t = 0, samples 5, 10, 15, 20
  EXPECT_NEAR(cells(l.back())[0], 0.02, 1e-12);
  EXPECT_EQ(cells(l.back())[6], -2.0);
}

TEST_F(Cli, RunProfileWritesLongFormatOverAllNodes) {
  write_file(dir_ / "short.yaml", kShortConfig);
  const Result r = sim("run short.yaml -o out.csv --profile prof.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto l = lines(read_file(dir_ / "prof.csv"));
  ASSERT_FALSE(l.empty());
  EXPECT_EQ(l[0], "t,xi,w,w_hat");
  // 51 samples, every 10th (0, 10, ..., 50): 6 profiles of N + 1 = 9 nodes
  ASSERT_EQ(l.size(), 1u + 6u * 9u);
  for (int p = 0; p < 6; ++p) {
    const auto root = cells(l[1 + 9 * p]);
    const auto tip = cells(l[9 + 9 * p]);
    ASSERT_EQ(root.size(), 4u);
    EXPECT_NEAR(root[0], p * 10e-3, 1e-12);
    EXPECT_EQ(root[1], 0.0);  // the clamped root is included
    EXPECT_EQ(root[2], 0.0);
    EXPECT_EQ(root[3], 0.0);  // w_hat at the root
    EXPECT_NEAR(tip[1], 1.0, 1e-14);  // xi_N = l
    EXPECT_EQ(tip[0], root[0]);
  }
  // the tip deflection of the last profile equals w_tip of the last sample
  const auto out = lines(read_file(dir_ / "out.csv"));
  EXPECT_EQ(cells(l.back())[2], cells(out.back())[4]);
}

TEST_F(Cli, BadConfigExitsWithCode2AndLeavesNoOutput) {
  write_file(dir_ / "bad.yaml", "plant:\n  EI: -1\n");
  const Result r = sim("run bad.yaml -o out.csv --profile prof.csv");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("flexarm-sim: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("plant.EI"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bad.yaml:2:"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out.csv.tmp"));
  EXPECT_FALSE(fs::exists(dir_ / "prof.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "prof.csv.tmp"));
}

TEST_F(Cli, BadOverrideKeyExitsWithCode2) {
  write_file(dir_ / "short.yaml", kShortConfig);
  const Result r = sim("run short.yaml -o out.csv --set plant.EJ=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--set"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("plant.EJ"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean 'plant.EI'?"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out.csv"));
}

TEST_F(Cli, IntegrationFailureExitsWithCode3AndLeavesNoOutput) {
  // one internal step per sample period is not enough: IDA fails during the first period,
  // after the t = 0 row was written to the temporary file
  write_file(dir_ / "short.yaml", kShortConfig);
  const Result r = sim("run short.yaml -o out.csv --profile prof.csv --set integrator.max_steps=1");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("flexarm-sim: error: "), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out.csv.tmp"));
  EXPECT_FALSE(fs::exists(dir_ / "prof.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "prof.csv.tmp"));
}

TEST_F(Cli, UsageErrorsExitWithCode1) {
  write_file(dir_ / "short.yaml", kShortConfig);
  EXPECT_EQ(sim("run short.yaml").code, 1);  // -o missing
  EXPECT_EQ(sim("").code, 1);                // no subcommand
  EXPECT_EQ(sim("simulate short.yaml").code, 1);
  EXPECT_EQ(sim("modes short.yaml --count 0").code, 1);
  EXPECT_FALSE(fs::exists(dir_ / "out.csv"));
}

TEST_F(Cli, MisspeltSubcommandIsNamedWithASuggestion) {
  const Result r = sim("runn short.yaml -o out.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("unknown subcommand 'runn'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean 'run'?"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("validate"), std::string::npos) << r.err;  // the list of subcommands
  const Result far = sim("xyzzy");
  EXPECT_EQ(far.code, 1);
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;  // nothing close: no suggestion
  EXPECT_FALSE(fs::exists(dir_ / "out.csv"));
}

#ifdef FLEXARM_SOURCE_DIR
TEST_F(Cli, ModesMatchTheCharacteristicEquation) {
  const std::string cfg = shell_quote(std::string(FLEXARM_SOURCE_DIR) + "/configs/default.yaml");
  const Result r = sim("modes " + cfg + " -o modes.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("clamped"), std::string::npos) << r.out;
  const auto l = lines(read_file(dir_ / "modes.csv"));
  ASSERT_EQ(l.size(), 1u + 6u);  // default --count 6
  EXPECT_EQ(l[0], "mode,clamped_rad_s,free_hub_rad_s");
  const auto truth = flexarm::truth::clamped_tip_mass_frequencies(2.34, 4.5e3, 1.0, 2.0, 3);
  for (int k = 0; k < 3; ++k) {
    const auto v = cells(l[1 + k]);
    ASSERT_EQ(v.size(), 3u);
    EXPECT_EQ(v[0], k + 1);
    EXPECT_NEAR(v[1] / truth[k], 1.0, 1e-8) << "mode " << k + 1;
    EXPECT_GT(v[2], v[1]);  // freeing the hub stiffens the flexible modes
  }
  // --count and --set
  const Result r2 = sim("modes " + cfg + " --count 3 --set plant.EI=18000 -o m3.csv");
  ASSERT_EQ(r2.code, 0) << r2.err;
  const auto l3 = lines(read_file(dir_ / "m3.csv"));
  ASSERT_EQ(l3.size(), 1u + 3u);
  EXPECT_NEAR(cells(l3[1])[1] / (2 * truth[0]), 1.0, 1e-8);  // omega ~ sqrt(EI)
}
#endif

TEST_F(Cli, VersionAndHelp) {
  const Result v = sim("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_TRUE(std::regex_search(v.out, std::regex("^flexarm-sim [0-9]+\\.[0-9]+\\.[0-9]+"))) << v.out;
  const Result h = sim("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("run"), std::string::npos);
  EXPECT_NE(h.out.find("modes"), std::string::npos);
}
#else
TEST_F(Cli, Binary) { FLEXARM_REQUIRE_SIM(); }
#endif

TEST(CliCsvWriter, CommitRenamesTheTemporaryFile) {
  const fs::path dir = make_temp_dir("csv");
  const fs::path p = dir / "a.csv";
  {
    flexarm::CsvWriter w(p.string(), {"x", "y"});
    EXPECT_TRUE(fs::exists(dir / "a.csv.tmp"));
    EXPECT_FALSE(fs::exists(p));
    w.row({0.1, 1.0 / 3.0});
    w.row({-0.0, 1e300});
    EXPECT_THROW(w.row({1.0}), std::invalid_argument);
    w.commit();
    EXPECT_EQ(w.rows(), 2u);
  }
  EXPECT_FALSE(fs::exists(dir / "a.csv.tmp"));
  const auto l = lines(read_file(p));
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0], "x,y");
  EXPECT_EQ(l[1], "0.1,0.3333333333333333");  // the shortest decimal that reads back the same double
  EXPECT_EQ(std::stod(l[1].substr(l[1].find(',') + 1)), 1.0 / 3.0);
  EXPECT_EQ(std::stod(l[1].substr(0, l[1].find(','))), 0.1);
  EXPECT_EQ(l[2], "-0,1e+300");
  fs::remove_all(dir);
}

TEST(CliCsvWriter, DestructorWithoutCommitRemovesTheTemporaryFile) {
  const fs::path dir = make_temp_dir("csv");
  {
    flexarm::CsvWriter w((dir / "b.csv").string(), {"x"});
    w.row({1.0});
  }
  EXPECT_FALSE(fs::exists(dir / "b.csv"));
  EXPECT_FALSE(fs::exists(dir / "b.csv.tmp"));
  EXPECT_THROW(flexarm::CsvWriter((dir / "no" / "c.csv").string(), {"x"}), std::runtime_error);
  fs::remove_all(dir);
}

// ---- flexarm-sim identify ----------------------------------------------------------------
#ifdef FLEXARM_SIM_PATH
namespace {
const char* kIdentifyExperiment =
    "plant: {gravity: 0}\n"
    "discretization: {method: chebyshev, nodes: 6}\n"
    "integrator: {type: ida, rtol: 1.0e-9, atol: 1.0e-10}\n"
    "sampling: {period: 2.0e-3}\n"
    "simulation: {t_end: 0.1}\n"
    "controller: {type: none}\n"
    "observer: {type: none}\n"
    "inputs:\n"
    "  type: multisine\n"
    "  multisine: {amplitude_tau: 1.0, amplitude_F_b: 0.5, f_min: 2, f_max: 30, count: 6, seed: 3}\n";
}  // namespace

TEST_F(Cli, IdentifyFitsARecordedRunAndWritesTheFittedConfig) {
  write_file(dir_ / "exp.yaml", kIdentifyExperiment);
  ASSERT_EQ(sim("run exp.yaml -o run.csv").code, 0);
  const Result r = sim("identify exp.yaml --data run.csv --fit EI --set plant.EI=4400 -o fitted.yaml");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("Ceres Solver Report"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("plant.EI"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("residual RMS"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "fitted.yaml.tmp"));
  const std::string yaml = read_file(dir_ / "fitted.yaml");
  const std::regex ei("\n  EI: ([0-9.e+-]+)\n");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(yaml, m, ei)) << yaml;
  EXPECT_NEAR(std::stod(m[1]) / 4500.0, 1.0, 1e-6) << yaml;
  // the fitted file is a valid config: run it
  EXPECT_EQ(sim("run fitted.yaml -o again.csv").code, 0);
}

TEST_F(Cli, IdentifyDataErrorsExitWithCode2NameTheLineAndWriteNothing) {
  write_file(dir_ / "exp.yaml", kIdentifyExperiment);
  struct Case {
    const char* csv;
    const char* expect;
  };
  const Case cases[] = {
      {"t,theta,tau,F_b\n0,0,0,0\n0.002,0,1,0\n", "run.csv:1: missing column(s): w_tip"},
      {"t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.002,0,0,1,0\n0.001,0,0,1,0\n", "run.csv:4: column t: time must be strictly increasing"},
      {"t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.002,0,0,1,zero\n", "run.csv:3: column F_b: not a finite number: 'zero'"},
  };
  for (const Case& c : cases) {
    write_file(dir_ / "run.csv", c.csv);
    const Result r = sim("identify exp.yaml --data run.csv -o fitted.yaml");
    EXPECT_EQ(r.code, 2) << c.csv << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "fitted.yaml"));
    EXPECT_FALSE(fs::exists(dir_ / "fitted.yaml.tmp"));
  }
  // a bad --fit name is a configuration error as well
  write_file(dir_ / "run.csv", "t,theta,w_tip,tau,F_b\n0,0,0,0,0\n0.002,0,0,1,0\n");
  const Result r = sim("identify exp.yaml --data run.csv --fit EI,mass -o fitted.yaml");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("identify.fit"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "fitted.yaml"));
  EXPECT_EQ(sim("identify exp.yaml -o fitted.yaml").code, 1);  // --data missing
}

TEST_F(Cli, AnalyzeLinearisesTheSampledMpocAndNamesTheKeyItCannot) {
  // the MPOC by finite differences of its real-time path (docs/lqg.md); -o writes one CSV row
  const std::string cfg = shell_quote(std::string(FLEXARM_SOURCE_DIR) + "/configs/sampled/smooth_1khz.yaml");
  const Result r = sim("analyze " + cfg + " -o a.csv");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("finite-difference linearisation of the real-time path"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("closed-loop spectral radius  1.0038"), std::string::npos) << r.out;  // 435.3 Hz, docs/mpoc-implicit.md
  EXPECT_NE(r.out.find("loaded regime"), std::string::npos) << r.out;  // the 229-Hz mode with both layer gains at their bound
  EXPECT_NE(r.out.find("spectral radius 1.00024"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir_ / "a.csv"));
  // unstable at rest: no margin exists; printed as such (not "0 (at 0 Hz)"), NaN in the CSV; the
  // MPOC has no design modes (an LQG's), so that line is absent; the arm's damping is printed
  EXPECT_EQ(r.out.find("design modes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("plant.kelvin_voigt 0 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("multiloop disk margin        undefined (loop unstable)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("extra input delay tolerated  undefined (loop unstable)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stable ranges                undefined (loop unstable)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("at 0 Hz"), std::string::npos) << r.out;
  {
    std::stringstream csv(read_file(dir_ / "a.csv"));
    std::string h, v;
    std::getline(csv, h);
    std::getline(csv, v);
    std::vector<std::string> hs, vs;
    std::stringstream hh(h), vv(v);
    for (std::string c; std::getline(hh, c, ',');) hs.push_back(c);
    for (std::string c; std::getline(vv, c, ',');) vs.push_back(c);
    ASSERT_EQ(hs.size(), vs.size()) << h << "\n" << v;
    auto cell = [&](const std::string& name) {
      const auto it = std::find(hs.begin(), hs.end(), name);
      return it == hs.end() ? std::string("(no column " + name + ")") : vs[std::size_t(it - hs.begin())];
    };
    for (const char* n : {"multiloop_disk_margin", "disk_margin", "disk_margin_tau", "delay_margin_s", "EI_low", "disk_arm_damping"})
      EXPECT_EQ(cell(n), "nan") << n;
    EXPECT_EQ(cell("arm_mode1_damping"), "0");
    EXPECT_NE(cell("spectral_radius"), "nan");
  }
  // on the damped arm the multiloop margin is printed first among the margins, with the arm mode
  // nearest to its frequency
  const Result d = sim("analyze " + cfg + " --set plant.kelvin_voigt=2.2e-5");
  ASSERT_EQ(d.code, 0) << d.err;
  const std::size_t multi = d.out.find("multiloop disk margin        0."), full = d.out.find("full-block disk margin alpha"),
                    loop = d.out.find("loop-at-a-time disk margin"), delay = d.out.find("extra input delay tolerated  0.");
  ASSERT_NE(multi, std::string::npos) << d.out;
  EXPECT_LT(multi, full) << d.out;
  EXPECT_LT(full, loop) << d.out;
  EXPECT_LT(loop, delay) << d.out;
  EXPECT_NE(d.out.find("nearest arm mode", multi), std::string::npos) << d.out;
  // an LQG has design modes
  const Result l = sim("analyze " + cfg + " --set plant.kelvin_voigt=2.2e-5 --set controller.type=lqg");
  ASSERT_EQ(l.code, 0) << l.err;
  EXPECT_NE(l.out.find("design modes"), std::string::npos) << l.out;
  // an MPOC without an observer has no linearisation from the five outputs: exit 2, the key named
  const Result bad = sim("analyze " + cfg + " -o b.csv --set observer.type=none");
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("observer.type"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "b.csv"));
}
#endif
