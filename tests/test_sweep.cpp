// flexarm-sim sweep / merge: spec parsing and grid expansion (library), and the binary end to end
// (jobs, shards + merge, resume, bad specs). Tiny cases: open loop, N = 8, t_end 0.02.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/sweep.hpp"

namespace fs = std::filesystem;
using flexarm::test_support::make_temp_dir;
using flexarm::test_support::read_file;
using flexarm::test_support::write_file;
using flexarm::test_support::CommandResult;
using flexarm::test_support::run_binary;
using flexarm::test_support::shell_quote;

namespace {

const char* kBase =
    "discretization:\n  method: chebyshev\n  nodes: 8\n"
    "sampling:\n  period: 1.0e-3\n"
    "simulation:\n  t_end: 0.02\n"
    "controller:\n  type: none\n"
    "inputs:\n  tau: 1.0\n"
    "metrics:\n  t_from: 0.0\n  t_to: 0.01\n";

// 3 x 2 = 6 cases; values chosen so that the runs differ
const char* kSpec =
    "base: base.yaml\n"
    "set:\n  simulation.t_end: 0.01\n"
    "grid:\n"
    "  cartesian:\n    inputs.tau: [0.5, 1.0, 2.0]\n"
    "  zip:\n    plant.EI: [4000, 5000]\n    plant.tip_mass: [1.5, 2.5]\n";

flexarm::SweepSpec parse(const std::string& yaml) { return flexarm::parse_sweep_spec(yaml, "spec.yaml", "/cfg"); }


}  // namespace

TEST(SweepSpec, CartesianTimesZipCountsAndOrder) {
  const auto spec = parse(kSpec);
  EXPECT_EQ(spec.base, "/cfg/base.yaml");
  ASSERT_EQ(spec.set.size(), 1u);
  EXPECT_EQ(spec.set[0], "simulation.t_end=0.01");
  EXPECT_EQ(spec.keys(), (std::vector<std::string>{"inputs.tau", "plant.EI", "plant.tip_mass"}));
  const auto cases = flexarm::expand_sweep(spec);
  ASSERT_EQ(cases.size(), 6u);
  // last axis (the zip block) fastest
  const std::vector<std::vector<std::string>> expect = {{"0.5", "4000", "1.5"}, {"0.5", "5000", "2.5"},
                                                        {"1.0", "4000", "1.5"}, {"1.0", "5000", "2.5"},
                                                        {"2.0", "4000", "1.5"}, {"2.0", "5000", "2.5"}};
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(cases[i].index, int(i));
    EXPECT_EQ(cases[i].values, expect[i]) << i;
  }
  EXPECT_EQ(cases[3].name, "case_0003");
  EXPECT_EQ(cases[3].overrides,
            (std::vector<std::string>{"simulation.t_end=0.01", "inputs.tau=1.0", "plant.EI=5000", "plant.tip_mass=2.5"}));
  EXPECT_EQ(flexarm::sweep_case_name(7, 8), "case_0007");
  EXPECT_EQ(flexarm::sweep_case_name(12, 20000), "case_00012");
  // no grid: one case
  EXPECT_EQ(flexarm::expand_sweep(parse("base: b.yaml\n")).size(), 1u);
  // two cartesian axes: 2 x 3
  const auto c2 = flexarm::expand_sweep(parse("base: b.yaml\ngrid:\n  cartesian:\n    plant.EI: [1, 2]\n    plant.rho_A: [3, 4, 5]\n"));
  ASSERT_EQ(c2.size(), 6u);
  EXPECT_EQ(c2[1].values, (std::vector<std::string>{"1", "4"}));
  EXPECT_EQ(c2[3].values, (std::vector<std::string>{"2", "3"}));
}

TEST(SweepSpec, ErrorsNameTheKeyAndLine) {
  try {
    parse("base: b.yaml\ngrid:\n  zip:\n    plant.EI: [1, 2]\n    plant.rho_A: [3, 4, 5]\n");
    FAIL() << "no error";
  } catch (const flexarm::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("spec.yaml:5:"), std::string::npos) << m;
    EXPECT_NE(m.find("plant.rho_A"), std::string::npos) << m;
    EXPECT_NE(m.find("equal length"), std::string::npos) << m;
    EXPECT_EQ(e.line(), 5);
  }
  try {
    parse("base: b.yaml\ngrid:\n  cartesian:\n    plant.EJ: [1, 2]\n");
    FAIL() << "no error";
  } catch (const flexarm::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("spec.yaml:4:5"), std::string::npos) << m;
    EXPECT_NE(m.find("plant.EJ"), std::string::npos) << m;
  }
  EXPECT_THROW(parse("grid: {}\n"), flexarm::ConfigError);                                   // no base
  EXPECT_THROW(parse("base: b.yaml\ngrid:\n  cartesian:\n    plant.EI: []\n"), flexarm::ConfigError);  // empty
  EXPECT_THROW(parse("base: b.yaml\ngrid:\n  cartesian:\n    plant.EI: 3\n"), flexarm::ConfigError);   // not a list
  EXPECT_THROW(parse("base: b.yaml\nset: {plant.EI: 1}\ngrid:\n  cartesian:\n    plant.EI: [1]\n"),
               flexarm::ConfigError);  // set and swept
  EXPECT_THROW(parse("base: b.yaml\ngrids: {}\n"), flexarm::ConfigError);
}

TEST(SweepSpec, BadValueIsReportedAtTheSpecLine) {
  const fs::path dir = make_temp_dir("sweepspec");
  write_file(dir / "base.yaml", kBase);
  write_file(dir / "spec.yaml", "base: base.yaml\ngrid:\n  cartesian:\n    discretization.nodes: [8, -3]\n");
  const auto spec = flexarm::load_sweep_spec((dir / "spec.yaml").string());
  try {
    flexarm::load_sweep_configs(spec, flexarm::expand_sweep(spec));
    FAIL() << "no error";
  } catch (const flexarm::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("spec.yaml:4:"), std::string::npos) << m;
    EXPECT_NE(m.find("discretization.nodes"), std::string::npos) << m;
    EXPECT_NE(m.find("case_0001"), std::string::npos) << m;
  }
  fs::remove_all(dir);
}

TEST(SweepMerge, RejectsDuplicatesAndHeaderMismatch) {
  const fs::path dir = make_temp_dir("sweepmerge");
  write_file(dir / "a.csv", "case,name,x,status\n2,case_0002,1,ok\n0,case_0000,1,ok\n");
  write_file(dir / "b.csv", "case,name,x,status\n1,case_0001,1,ok\n");
  write_file(dir / "c.csv", "case,name,y,status\n3,case_0003,1,ok\n");
  write_file(dir / "d.csv", "case,name,x,status\n0,case_0000,1,ok\n");
  EXPECT_EQ(flexarm::merge_sweep_summaries({(dir / "a.csv").string(), (dir / "b.csv").string()}),
            "case,name,x,status\n0,case_0000,1,ok\n1,case_0001,1,ok\n2,case_0002,1,ok\n");
  EXPECT_THROW(flexarm::merge_sweep_summaries({(dir / "a.csv").string(), (dir / "c.csv").string()}), flexarm::SweepError);
  EXPECT_THROW(flexarm::merge_sweep_summaries({(dir / "a.csv").string(), (dir / "d.csv").string()}), flexarm::SweepError);
  fs::remove_all(dir);
}

TEST(SweepSpec, Table4SpecHasTheEightPaperColumns) {
  const std::string path = std::string(FLEXARM_SOURCE_DIR) + "/configs/paper/table4.yaml";
  const auto spec = flexarm::load_sweep_spec(path);
  const auto cases = flexarm::expand_sweep(spec);
  ASSERT_EQ(cases.size(), 8u);
  EXPECT_EQ(spec.keys(), (std::vector<std::string>{"controller.mpoc.lambda_theta", "controller.mpoc.lambda_omega",
                                                   "controller.mpoc.c_f"}));
  const auto cfgs = flexarm::load_sweep_configs(spec, cases);
  const double lam[8] = {3, 4, 5, 6, 5, 5, 5, 5}, cf[8] = {0.05, 0.05, 0.05, 0.05, 0.03, 0.04, 0.05, 0.06};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(cfgs[i].mpoc.settings.lambda_theta, lam[i]) << i;
    EXPECT_EQ(cfgs[i].mpoc.settings.lambda_omega, lam[i]) << i;
    EXPECT_EQ(cfgs[i].mpoc.settings.c_f, cf[i]) << i;
  }
}

#ifdef FLEXARM_SIM_PATH
namespace {
using Result = CommandResult;

class SweepCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir("sweep");
    write_file(dir_ / "base.yaml", kBase);
    write_file(dir_ / "spec.yaml", kSpec);
  }
  void TearDown() override { fs::remove_all(dir_); }
  Result sim(const std::string& args) { return run_binary(dir_, FLEXARM_SIM_PATH, args); }
  std::string file(const std::string& rel) { return read_file(dir_ / rel); }
  fs::path dir_;
};
}  // namespace

TEST_F(SweepCli, JobsOneAndTwoGiveByteIdenticalOutputs) {
  const Result r1 = sim("sweep spec.yaml -d j1 --jobs 1");
  ASSERT_EQ(r1.code, 0) << r1.err;
  const Result r2 = sim("sweep spec.yaml -d j2 --jobs 2");
  ASSERT_EQ(r2.code, 0) << r2.err;
  EXPECT_NE(r1.err.find("case 6/6 done in"), std::string::npos) << r1.err;  // plain progress lines (no tty)
  const std::string s = file("j1/summary.csv");
  EXPECT_EQ(s, file("j2/summary.csv"));
  for (int i = 0; i < 6; ++i) {
    const std::string n = flexarm::sweep_case_name(i, 6) + ".csv";
    ASSERT_TRUE(fs::exists(dir_ / "j1" / n)) << n;
    EXPECT_EQ(file("j1/" + n), file("j2/" + n)) << n;
  }
  // header, 6 rows sorted by index, swept values, status ok
  std::vector<std::string> l;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x);) l.push_back(x);
  ASSERT_EQ(l.size(), 7u);
  EXPECT_EQ(l[0],
            "case,name,inputs.tau,plant.EI,plant.tip_mass,atem_e1,atem_theta,atem_w_tip_hat,atem_w_tip,mim_tau,mim_F_b,t_c,"
            "mim_tau_tc,samples,max_w_beam,atem_w_beam,status");
  EXPECT_EQ(l[4].rfind("3,case_0003,1.0,5000,2.5,", 0), 0u) << l[4];
  for (std::size_t i = 1; i < l.size(); ++i) EXPECT_EQ(l[i].substr(l[i].size() - 3), ",ok") << l[i];
  // the case CSV is the run CSV of the same overrides (same code path as `flexarm-sim run`)
  const Result run = sim("run base.yaml -o run3.csv --set simulation.t_end=0.01 --set inputs.tau=1.0 --set plant.EI=5000 "
                         "--set plant.tip_mass=2.5");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(file("run3.csv"), file("j1/case_0003.csv"));
  EXPECT_NE(file("j1/case_0000.csv"), file("j1/case_0003.csv"));
}

TEST_F(SweepCli, ShardsMergedEqualTheUnshardedSweep) {
  ASSERT_EQ(sim("sweep spec.yaml -d all").code, 0);
  for (int k = 1; k <= 4; ++k) {  // shard 4/4 of 6 cases: case 3 only
    const Result r = sim("sweep spec.yaml -d shards --shard " + std::to_string(k) + "/4");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir_ / "shards" / ("summary_shard_" + std::to_string(k) + "_of_4.csv")));
  }
  EXPECT_FALSE(fs::exists(dir_ / "shards" / "summary.csv"));
  const Result m = sim("merge shards -o merged.csv");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(file("merged.csv"), file("all/summary.csv"));
  for (int i = 0; i < 6; ++i) {
    const std::string n = flexarm::sweep_case_name(i, 6) + ".csv";
    EXPECT_EQ(file("shards/" + n), file("all/" + n)) << n;
  }
  // merging a shard twice is an error
  const Result dup = sim("merge shards/summary_shard_1_of_4.csv shards/summary_shard_1_of_4.csv -o dup.csv");
  EXPECT_EQ(dup.code, 2);
  EXPECT_NE(dup.err.find("case 0 appears in both"), std::string::npos) << dup.err;
  EXPECT_FALSE(fs::exists(dir_ / "dup.csv"));
}

TEST_F(SweepCli, ResumeAfterAnInterruptedSweepGivesTheSameSummary) {
  ASSERT_EQ(sim("sweep spec.yaml -d out").code, 0);
  const std::string summary = file("out/summary.csv"), c2 = file("out/case_0002.csv");
  // "interrupt": case 2 lost its CSV, case 4 its summary row, case 5 left a half-written .tmp, summary gone
  fs::remove(dir_ / "out" / "case_0002.csv");
  fs::remove(dir_ / "out" / "case_0004.summary.csv");
  fs::rename(dir_ / "out" / "case_0005.csv", dir_ / "out" / "case_0005.csv.tmp");
  fs::remove(dir_ / "out" / "case_0005.summary.csv");
  fs::remove(dir_ / "out" / "summary.csv");
  const auto mtime0 = fs::last_write_time(dir_ / "out" / "case_0000.csv");
  const Result r = sim("sweep spec.yaml -d out --resume --jobs 2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 already done, skipped"), std::string::npos) << r.out;
  EXPECT_EQ(file("out/summary.csv"), summary);
  EXPECT_EQ(file("out/case_0002.csv"), c2);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "case_0005.csv.tmp"));
  EXPECT_EQ(fs::last_write_time(dir_ / "out" / "case_0000.csv"), mtime0);  // not rerun
  for (const auto& e : fs::directory_iterator(dir_ / "out"))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
}

TEST_F(SweepCli, BadGridKeyExitsWith2NamingTheKeyAndWritesNothing) {
  write_file(dir_ / "bad.yaml", "base: base.yaml\ngrid:\n  cartesian:\n    plant.EJ: [4000, 5000]\n");
  const Result r = sim("sweep bad.yaml -d out");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.yaml:4:5"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("plant.EJ"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // a bad value of a known key: also 2, pointing at the value, nothing written
  write_file(dir_ / "bad2.yaml", "base: base.yaml\ngrid:\n  zip:\n    discretization.nodes: [8, abc]\n");
  const Result r2 = sim("sweep bad2.yaml -d out");
  EXPECT_EQ(r2.code, 2) << r2.err;
  EXPECT_NE(r2.err.find("bad2.yaml:4:"), std::string::npos) << r2.err;
  EXPECT_NE(r2.err.find("discretization.nodes"), std::string::npos) << r2.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // zip length mismatch
  write_file(dir_ / "bad3.yaml", "base: base.yaml\ngrid:\n  zip:\n    plant.EI: [1, 2]\n    plant.rho_A: [1]\n");
  const Result r3 = sim("sweep bad3.yaml -d out");
  EXPECT_EQ(r3.code, 2) << r3.err;
  EXPECT_NE(r3.err.find("plant.rho_A"), std::string::npos) << r3.err;
  // bad shard
  EXPECT_EQ(sim("sweep spec.yaml -d out --shard 5/4").code, 1);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(SweepCli, FailedCaseIsReportedInStatusAndLog) {
  // one internal step per sample period is not enough: the second case fails at run time
  write_file(dir_ / "f.yaml", "base: base.yaml\ngrid:\n  cartesian:\n    integrator.max_steps: [500, 1]\n");
  const Result r = sim("sweep f.yaml -d out");
  EXPECT_EQ(r.code, 3) << r.err;
  const std::string s = file("out/summary.csv");
  EXPECT_NE(s.find(",ok\n"), std::string::npos) << s;
  EXPECT_NE(s.find(",failed\n"), std::string::npos) << s;
  EXPECT_NE(file("out/cases.log").find("case_0001 failed: "), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "case_0001.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "case_0001.csv.tmp"));
  // --resume retries the failed case (it fails again) and keeps the good one
  const Result again = sim("sweep f.yaml -d out --resume");
  EXPECT_EQ(again.code, 3) << again.err;
  EXPECT_NE(again.out.find("1 already done, skipped"), std::string::npos) << again.out;
  EXPECT_EQ(file("out/summary.csv"), s);
}
#endif
