// flexarm-sim sweep / merge: spec parsing and grid expansion (library), and the binary end to end
// (jobs, shards + merge, resume, bad specs). Tiny cases: open loop, N = 8, t_end 0.02.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "flexarm/io/config_loader.hpp"
#include "flexarm/io/csv_writer.hpp"
#include "flexarm/loop/metrics.hpp"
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

namespace {
// the ConfigError (message, line) of loading the case configs of spec (over kBase); ("", 0) if none
std::pair<std::string, int> case_config_error(const std::string& spec_text) {
  const fs::path dir = make_temp_dir("sweepspec");
  write_file(dir / "base.yaml", kBase);
  write_file(dir / "spec.yaml", spec_text);
  std::pair<std::string, int> r{"", 0};
  try {
    const auto spec = flexarm::load_sweep_spec((dir / "spec.yaml").string());
    flexarm::load_sweep_configs(spec, flexarm::expand_sweep(spec));
  } catch (const flexarm::ConfigError& e) {
    r = {e.what(), e.line()};
  }
  fs::remove_all(dir);
  return r;
}
}  // namespace

TEST(SweepSpec, BadValueIsReportedAtTheSpecLine) {
  const auto [m, line] = case_config_error("base: base.yaml\ngrid:\n  cartesian:\n    discretization.nodes: [8, -3]\n");
  ASSERT_FALSE(m.empty()) << "no error";
  EXPECT_NE(m.find("spec.yaml:4:"), std::string::npos) << m;
  EXPECT_NE(m.find("discretization.nodes"), std::string::npos) << m;
  EXPECT_NE(m.find("case_0001"), std::string::npos) << m;
  EXPECT_EQ(line, 4);
}

TEST(SweepSpec, BoundsAreMetricNamesWithPositiveLimits) {
  const auto spec = parse("base: b.yaml\nbounds:\n  max_w_beam: 2.0e-4\n  atem_theta: 1e-4\n");
  ASSERT_EQ(spec.bounds.size(), 2u);
  EXPECT_EQ(spec.bounds[0].metric, "max_w_beam");
  EXPECT_EQ(spec.bounds[0].max, 2.0e-4);
  EXPECT_EQ(spec.bounds[0].line, 3);
  EXPECT_EQ(spec.bounds[1].metric, "atem_theta");
  EXPECT_EQ(spec.bounds[1].max, 1e-4);
  EXPECT_TRUE(parse("base: b.yaml\n").bounds.empty());
  // bad bounds: the message names the key (bounds.NAME) and the line
  const std::pair<const char*, const char*> bad[] = {
      {"base: b.yaml\nbounds:\n  max_w_tip: 1\n", "spec.yaml:3:3: bounds.max_w_tip: unknown metric 'max_w_tip'"},
      {"base: b.yaml\nbounds:\n  max_w_beam: 0\n", "spec.yaml:3:15: bounds.max_w_beam: a bound must be > 0, got '0'"},
      {"base: b.yaml\nbounds:\n  atem_theta: -1e-4\n", "bounds.atem_theta: a bound must be > 0"},
      {"base: b.yaml\nbounds:\n  atem_theta: small\n", "bounds.atem_theta: expected a finite number, got 'small'"},
      {"base: b.yaml\nbounds:\n  atem_theta: .inf\n", "bounds.atem_theta: expected a finite number"},
      {"base: b.yaml\nbounds:\n  t_c: 1\n  t_c: 2\n", "bounds.t_c: duplicate bound"},
      {"base: b.yaml\nbounds: [max_w_beam]\n", "spec.yaml:2:9: bounds: expected a map metric: bound"},
  };
  for (const auto& [text, want] : bad) {
    try {
      parse(text);
      ADD_FAILURE() << "no error for " << text;
    } catch (const flexarm::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
  // the unknown-metric message lists the summary's metric names
  try {
    parse("base: b.yaml\nbounds:\n  w_beam: 1\n");
  } catch (const flexarm::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_w_beam"), std::string::npos) << e.what();
  }
}

TEST(SweepSpec, BoundViolationIsAboveTheBoundOrNotFinite) {
  const auto spec = parse("base: b.yaml\nbounds:\n  max_w_beam: 2.0e-4\n  t_c: 1.5\n");
  const auto names = flexarm::Metrics::names();
  auto values = [&](double w, double tc) {
    std::vector<double> v(names.size(), 1.0);
    v[std::size_t(std::find(names.begin(), names.end(), "max_w_beam") - names.begin())] = w;
    v[std::size_t(std::find(names.begin(), names.end(), "t_c") - names.begin())] = tc;
    return v;
  };
  EXPECT_EQ(flexarm::sweep_bound_violation(spec, values(1.9e-4, 1.0)), "");
  EXPECT_EQ(flexarm::sweep_bound_violation(spec, values(2.0e-4, 1.5)), "");  // at the bound: within
  EXPECT_EQ(flexarm::sweep_bound_violation(spec, values(2.5e-4, 1.0)), "max_w_beam 0.00025 > bound 2e-04");
  EXPECT_EQ(flexarm::sweep_bound_violation(spec, values(1e-4, std::nan(""))), "t_c nan, not finite (bound 1.5)");
  EXPECT_NE(flexarm::sweep_bound_violation(spec, values(INFINITY, 2.0)).find("; t_c 2 > bound 1.5"), std::string::npos);
  EXPECT_EQ(flexarm::sweep_bound_violation(parse("base: b.yaml\n"), values(1e9, 1e9)), "");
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

namespace {
// a spec shipped in configs/: parsed, expanded, every case config loaded
struct ShippedSpec {
  flexarm::SweepSpec spec;
  std::vector<flexarm::SweepCase> cases;
  std::vector<flexarm::SimulationConfig> cfgs;
};
ShippedSpec load_shipped(const std::string& rel) {
  ShippedSpec s;
  s.spec = flexarm::load_sweep_spec(std::string(FLEXARM_SOURCE_DIR) + "/" + rel);
  s.cases = flexarm::expand_sweep(s.spec);
  s.cfgs = flexarm::load_sweep_configs(s.spec, s.cases);
  return s;
}
}  // namespace

TEST(SweepSpec, Table4SpecHasTheEightPaperColumns) {
  const auto [spec, cases, cfgs] = load_shipped("configs/paper/table4.yaml");
  ASSERT_EQ(cases.size(), 8u);
  EXPECT_EQ(spec.keys(), (std::vector<std::string>{"controller.mpoc.lambda_theta", "controller.mpoc.lambda_omega",
                                                   "controller.mpoc.c_f"}));
  const double lam[8] = {3, 4, 5, 6, 5, 5, 5, 5}, cf[8] = {0.05, 0.05, 0.05, 0.05, 0.03, 0.04, 0.05, 0.06};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(cfgs[i].mpoc.settings.lambda_theta, lam[i]) << i;
    EXPECT_EQ(cfgs[i].mpoc.settings.lambda_omega, lam[i]) << i;
    EXPECT_EQ(cfgs[i].mpoc.settings.c_f, cf[i]) << i;
  }
}

// ---- Monte-Carlo sample block (docs/sweeps.md, "Monte-Carlo sampling") -------------------------

TEST(SweepSample, SplitMix64IsTheReferenceGenerator) {
  // Vigna's splitmix64.c seeded with 0: the first two outputs (published reference values)
  EXPECT_EQ(flexarm::splitmix64(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(flexarm::splitmix64(0x9E3779B97F4A7C15ull), 0x6E789E6AA1B965F4ull);
  // the uniform is ((h >> 11) + 0.5) 2^-53 with h the chained hash of docs/sweeps.md
  std::uint64_t fnv = 0xCBF29CE484222325ull;
  for (unsigned char c : std::string("plant.EI")) fnv = (fnv ^ c) * 0x100000001B3ull;
  using flexarm::splitmix64;
  const std::uint64_t h = splitmix64(splitmix64(splitmix64(splitmix64(7) ^ fnv) ^ 3) ^ 1);
  EXPECT_EQ(flexarm::sample_uniform01(7, "plant.EI", 3, 1), (double(h >> 11) + 0.5) / 9007199254740992.0);
  // different key, index, stream or seed: a different number
  const double u = flexarm::sample_uniform01(7, "plant.EI", 3, 1);
  EXPECT_NE(u, flexarm::sample_uniform01(7, "plant.EJ", 3, 1));
  EXPECT_NE(u, flexarm::sample_uniform01(7, "plant.EI", 4, 1));
  EXPECT_NE(u, flexarm::sample_uniform01(7, "plant.EI", 3, 0));
  EXPECT_NE(u, flexarm::sample_uniform01(8, "plant.EI", 3, 1));
}

namespace {
std::vector<double> draws(const flexarm::SampleDistribution& d, std::size_t n, std::uint64_t seed = 2026) {
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) flexarm::sample_draw(d, seed, "plant.EI", j, &x[j]);
  return x;
}
// sample mean and variance (divisor n - 1)
std::pair<double, double> mean_var(const std::vector<double>& x) {
  double m = 0, s = 0;
  for (double v : x) m += v;
  m /= double(x.size());
  for (double v : x) s += (v - m) * (v - m);
  return {m, s / double(x.size() - 1)};
}
// |sample moment - analytic| within 5 standard errors: SE(mean) = sigma / sqrt(n),
// SE(variance) = sqrt((mu4 - sigma^4) / n) with mu4 the analytic central fourth moment
void expect_moments(const std::vector<double>& x, double mean, double var, double mu4, const char* what) {
  const double n = double(x.size());
  const auto [m, v] = mean_var(x);
  EXPECT_NEAR(m, mean, 5 * std::sqrt(var / n)) << what;
  EXPECT_NEAR(v, var, 5 * std::sqrt((mu4 - var * var) / n)) << what;
}
}  // namespace

TEST(SweepSample, DistributionMomentsMatchTheAnalyticValues) {
  const std::size_t n = 40000;
  using K = flexarm::SampleDistribution::Kind;
  flexarm::SampleDistribution u{K::Uniform, 3600, 5400, {}, {}};
  const double w = 1800;
  const auto xu = draws(u, n);
  expect_moments(xu, 4500, w * w / 12, std::pow(w, 4) / 80, "uniform");
  for (double x : xu) ASSERT_TRUE(x > 3600 && x < 5400) << x;
  // uniform: 10 equal bins, each 1/10 of the draws within 5 binomial standard errors
  std::vector<int> bins(10, 0);
  for (double x : xu) ++bins[std::size_t((x - 3600) / w * 10)];
  for (int b : bins) EXPECT_NEAR(b / double(n), 0.1, 5 * std::sqrt(0.1 * 0.9 / n));

  flexarm::SampleDistribution g{K::Normal, 2.0, 0.2, {}, {}};
  const auto xg = draws(g, n);
  expect_moments(xg, 2.0, 0.04, 3 * 0.04 * 0.04, "normal");
  // the shape, not only two moments: P(X < mean + sd) = Phi(1), P(X < mean - 2 sd) = Phi(-2)
  const double phi1 = 0.5 * std::erfc(-1 / std::sqrt(2.0)), phim2 = 0.5 * std::erfc(2 / std::sqrt(2.0));
  double below1 = 0, belowm2 = 0;
  for (double x : xg) below1 += x < 2.2, belowm2 += x < 1.6;
  EXPECT_NEAR(below1 / n, phi1, 5 * std::sqrt(phi1 * (1 - phi1) / n));
  EXPECT_NEAR(belowm2 / n, phim2, 5 * std::sqrt(phim2 * (1 - phim2) / n));

  // lognormal: raw moments E X^k = exp(k mu + k^2 sigma^2 / 2)
  const double mu = std::log(0.01), s = 0.2;
  flexarm::SampleDistribution l{K::Lognormal, mu, s, {}, {}};
  auto raw = [&](double k) { return std::exp(k * mu + k * k * s * s / 2); };
  const double m1 = raw(1), var = raw(2) - m1 * m1;
  const double mu4 = raw(4) - 4 * m1 * raw(3) + 6 * m1 * m1 * raw(2) - 3 * std::pow(m1, 4);
  const auto xl = draws(l, n);
  expect_moments(xl, m1, var, mu4, "lognormal");
  for (double x : xl) ASSERT_GT(x, 0);
  // its log is normal(mu, sigma)
  std::vector<double> lx;
  for (double x : xl) lx.push_back(std::log(x));
  expect_moments(lx, mu, s * s, 3 * std::pow(s, 4), "log of lognormal");
}

TEST(SweepSample, ChoiceFrequenciesFollowTheWeights) {
  using K = flexarm::SampleDistribution::Kind;
  flexarm::SampleDistribution c{K::Choice, 0, 0, {{"a", "a"}, {"b", "b"}, {"c", "c"}, {"d", "d"}}, {1, 2, 0, 7}};
  const std::size_t n = 40000;
  std::vector<double> count(4, 0);
  double x = 0;
  for (std::size_t j = 0; j < n; ++j) ++count[flexarm::sample_draw(c, 11, "controller.type", j, &x)];
  const double p[4] = {0.1, 0.2, 0, 0.7};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(count[i] / n, p[i], 5 * std::sqrt(p[i] * (1 - p[i]) / n) + 1e-12) << i;
  EXPECT_EQ(count[2], 0);  // weight 0: never drawn
}

namespace {
const char* kSampleSpec =
    "base: base.yaml\n"
    "set:\n  simulation.t_end: 0.01\n"
    "grid:\n"
    "  sample:\n"
    "    count: 9\n"
    "    seed: 12345\n"
    "    plant.EI: {dist: uniform, min: 3600, max: 5400}\n"
    "    plant.tip_mass: {dist: normal, mean: 2.0, sd: 0.2}\n"
    "    plant.rho_A: {dist: lognormal, mu: 0.85, sigma: 0.1}\n"
    "    inputs.tau: {dist: choice, values: [0.5, 1.0, 2.0], weights: [1, 1, 2]}\n";
}  // namespace

TEST(SweepSample, CasesAreAFunctionOfSeedKeyAndDrawIndexOnly) {
  const auto spec = parse(kSampleSpec);
  ASSERT_EQ(spec.axes.size(), 1u);
  EXPECT_TRUE(spec.axes[0].sample);
  EXPECT_EQ(spec.keys(), (std::vector<std::string>{"plant.EI", "plant.tip_mass", "plant.rho_A", "inputs.tau"}));
  const auto cases = flexarm::expand_sweep(spec);
  ASSERT_EQ(cases.size(), 9u);
  for (const auto& c : cases) {
    double x = 0;
    flexarm::sample_draw(spec.axes[0].dists[0], 12345, "plant.EI", std::uint64_t(c.index), &x);
    EXPECT_EQ(std::stod(c.values[0]), x);  // %.17g reads back exactly
    EXPECT_EQ(c.overrides[1], "plant.EI=" + c.values[0]);
    EXPECT_TRUE(c.values[3] == "0.5" || c.values[3] == "1.0" || c.values[3] == "2.0") << c.values[3];
  }
  EXPECT_NE(cases[0].values, cases[1].values);
  // more draws: the first nine cases are unchanged (no state carried across draws)
  std::string more = kSampleSpec;
  more.replace(more.find("count: 9"), 8, "count: 50");
  const auto cases50 = flexarm::expand_sweep(parse(more));
  ASSERT_EQ(cases50.size(), 50u);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(cases50[std::size_t(i)].values, cases[std::size_t(i)].values) << i;
  // another seed: other values
  std::string other = kSampleSpec;
  other.replace(other.find("seed: 12345"), 11, "seed: 12346");
  EXPECT_NE(flexarm::expand_sweep(parse(other))[0].values, cases[0].values);
  // combined with a cartesian axis (slower): every cartesian value sees the same nine draws
  const auto cart = flexarm::expand_sweep(parse(std::string(kSampleSpec) + "  cartesian:\n    discretization.nodes: [8, 10]\n"));
  ASSERT_EQ(cart.size(), 18u);
  for (int i = 0; i < 18; ++i) {
    EXPECT_EQ(cart[std::size_t(i)].values[0], i < 9 ? "8" : "10");
    const std::vector<std::string> drawn(cart[std::size_t(i)].values.begin() + 1, cart[std::size_t(i)].values.end());
    EXPECT_EQ(drawn, cases[std::size_t(i % 9)].values) << i;
  }
}

TEST(SweepSample, ErrorsNameTheKeyAndLine) {
  auto expect_error = [](const std::string& block, const std::string& where, const std::string& what) {
    const std::string yaml = "base: b.yaml\ngrid:\n  sample:\n" + block;
    try {
      parse(yaml);
      ADD_FAILURE() << "no error for\n" << yaml;
    } catch (const flexarm::ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(where), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  };
  const std::string cs = "    count: 4\n    seed: 1\n";
  expect_error(cs + "    plant.EI: {dist: gauss, mean: 1, sd: 1}\n", "spec.yaml:6:", "unknown distribution 'gauss'");
  expect_error(cs + "    plant.EI: {dist: uniform, min: 5, max: 4}\n", "grid.sample.plant.EI.max", "greater than min");
  expect_error(cs + "    plant.EI: {dist: normal, mean: 1}\n", "grid.sample.plant.EI.sd", "missing parameter sd");
  expect_error(cs + "    plant.EI: {dist: normal, mean: 1, sd: -1}\n", "grid.sample.plant.EI.sd", ">= 0");
  expect_error(cs + "    plant.EI: {dist: normal, mean: 1, sd: 1, min: 0}\n", "grid.sample.plant.EI.min", "unknown parameter");
  expect_error(cs + "    plant.EI: {dist: uniform, min: a, max: 4}\n", "spec.yaml:6:", "finite number");
  expect_error(cs + "    plant.EI: {dist: choice, values: [1, 2], weights: [1]}\n", "grid.sample.plant.EI.weights", "2 weights");
  expect_error(cs + "    plant.EI: {dist: choice, values: [1, 2], weights: [0, 0]}\n", "grid.sample.plant.EI.weights", "> 0");
  expect_error(cs + "    plant.EI: [1, 2]\n", "spec.yaml:6:", "distribution map");
  expect_error(cs + "    plant.EJ: {dist: uniform, min: 1, max: 2}\n", "spec.yaml:6:5", "unknown configuration key 'plant.EJ'");
  expect_error("    seed: 1\n    plant.EI: {dist: uniform, min: 1, max: 2}\n", "grid.sample.count", "missing count");
  expect_error("    count: 0\n    seed: 1\n    plant.EI: {dist: uniform, min: 1, max: 2}\n", "spec.yaml:4:", "integer >= 1");
  expect_error("    count: 3\n    plant.EI: {dist: uniform, min: 1, max: 2}\n", "grid.sample.seed", "missing seed");
  expect_error("    count: 10000001\n    seed: 1\n    plant.EI: {dist: uniform, min: 1, max: 2}\n", "spec.yaml:4:", "at most 10000000");
  expect_error("    count: 3\n    seed: -1\n    plant.EI: {dist: uniform, min: 1, max: 2}\n", "spec.yaml:5:", "integer >= 0");
  expect_error(cs, "grid.sample", "no key to draw");
  // a key drawn and swept
  try {
    parse("base: b.yaml\ngrid:\n  cartesian:\n    plant.EI: [1]\n  sample:\n" + cs + "    plant.EI: {dist: uniform, min: 1, max: 2}\n");
    ADD_FAILURE() << "no error";
  } catch (const flexarm::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("spec.yaml:8:5: grid.sample.plant.EI: key is set or swept more than once"),
              std::string::npos)
        << e.what();
  }
}

TEST(SweepSample, ADrawnValueTheLoaderRejectsIsReportedAtTheKeysLine) {
  const auto [m, line] = case_config_error(
      "base: base.yaml\ngrid:\n  sample:\n    count: 3\n    seed: 5\n    plant.EI: {dist: uniform, min: -2, max: -1}\n");
  EXPECT_NE(m.find("spec.yaml:6:5: grid.sample.plant.EI: case_0000 (drawn plant.EI=-1."), std::string::npos) << m;
  EXPECT_EQ(line, 6);
}

// ---- statistics (flexarm-sim stats, merge --stats) -----------------------------------------------

TEST(SweepStats, Type7QuantilesMeanAndSdAgainstHandComputedValues) {
  // {2, 4, 4, 4, 5, 5, 7, 9}: mean 5, sum of squared deviations 32, sd = sqrt(32 / 7);
  // type 7, h = 7 p: q05 = x0 + 0.35 (x1 - x0) = 2.7, q50 = x3 + 0.5 (x4 - x3) = 4.5, q95 = x6 + 0.65 (x7 - x6) = 8.3
  const std::vector<double> s{2, 4, 4, 4, 5, 5, 7, 9};
  EXPECT_NEAR(flexarm::quantile_type7(s, 0.05), 2.7, 1e-14);
  EXPECT_NEAR(flexarm::quantile_type7(s, 0.5), 4.5, 1e-14);
  EXPECT_NEAR(flexarm::quantile_type7(s, 0.95), 8.3, 1e-14);
  EXPECT_EQ(flexarm::quantile_type7(s, 0), 2);
  EXPECT_EQ(flexarm::quantile_type7(s, 1), 9);
  EXPECT_EQ(flexarm::quantile_type7({3}, 0.95), 3);
  EXPECT_TRUE(std::isnan(flexarm::quantile_type7({}, 0.5)));

  // a summary: the eight values in atem_e1 (shuffled), plus a failed case and an ok case with t_c nan
  std::string h = "case,name,plant.EI";
  for (const auto& n : flexarm::Metrics::names()) h += "," + n;
  h += ",status\n";
  std::string csv = h;
  const double v[8] = {5, 2, 9, 4, 7, 4, 5, 4};
  for (int i = 0; i < 8; ++i)
    csv += std::to_string(i) + ",case_000" + std::to_string(i) + ",4500," + std::to_string(int(v[i])) +
           ",1,1,1,1,1," + (i == 3 ? "nan" : "0.5") + ",1,100,0.01,0.01,ok\n";  // ..., samples, max_w_beam, atem_w_beam
  csv += "8,case_0008,4500,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,error\n";
  // a case beyond a bound (finite metrics): counted as failed, left out of the statistics
  csv += "9,case_0009,4500,1000,1,1,1,1,1,0.5,1,100,1000,0.01,failed\n";
  const std::string st = flexarm::sweep_statistics(csv);
  std::stringstream ss(st);
  std::vector<std::string> rows;
  for (std::string l; std::getline(ss, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 1 + flexarm::Metrics::names().size());
  EXPECT_EQ(rows[0], "metric,cases,ok,failed,error,nonfinite,n,mean,sd,min,q05,q50,q95,max");
  const std::string sd = flexarm::csv_number(std::sqrt(32.0 / 7.0));
  EXPECT_EQ(rows[1].rfind("atem_e1,10,8,1,1,0,8,5," + sd + ",2,", 0), 0u) << rows[1];
  auto cell = [&](const std::string& row, int k) {
    std::stringstream r(row);
    std::string c;
    for (int i = 0; i <= k; ++i) std::getline(r, c, ',');
    return std::stod(c);
  };
  EXPECT_NEAR(cell(rows[1], 10), 2.7, 1e-14);
  EXPECT_NEAR(cell(rows[1], 11), 4.5, 1e-14);
  EXPECT_NEAR(cell(rows[1], 12), 8.3, 1e-14);
  EXPECT_EQ(cell(rows[1], 13), 9);
  // t_c: one ok case non-finite, seven values of 0.5, sd 0
  EXPECT_EQ(rows[7], "t_c,10,8,1,1,1,7,0.5,0,0.5,0.5,0.5,0.5,0.5");
  EXPECT_THROW(flexarm::sweep_statistics("a,b\n1,2\n"), flexarm::SweepError);
  // a status that is none of ok, failed, error is refused, naming the line
  std::string odd = csv;
  odd.replace(odd.rfind(",failed\n"), 8, ",maybe\n");
  try {
    flexarm::sweep_statistics(odd);
    ADD_FAILURE() << "no error for status maybe";
  } catch (const flexarm::SweepError& e) {
    EXPECT_NE(std::string(e.what()).find("line 11: status 'maybe'"), std::string::npos) << e.what();
  }
}

TEST(SweepMerge, AMissingShardIsNamed) {
  const fs::path dir = make_temp_dir("sweepshards");
  const std::string h = "case,name,x,status\n";
  write_file(dir / "summary_shard_1_of_3.csv", h + "0,case_0000,1,ok\n3,case_0003,1,ok\n");
  write_file(dir / "summary_shard_3_of_3.csv", h + "2,case_0002,1,ok\n");
  try {
    flexarm::merge_sweep_summaries({dir.string()});
    FAIL() << "no error";
  } catch (const flexarm::SweepError& e) {
    EXPECT_NE(std::string(e.what()).find("missing shard summary summary_shard_2_of_3.csv (2 of 3 shards present"),
              std::string::npos)
        << e.what();
  }
  write_file(dir / "summary_shard_2_of_3.csv", h + "1,case_0001,1,ok\n");
  EXPECT_EQ(flexarm::merge_sweep_summaries({dir.string()}),
            h + "0,case_0000,1,ok\n1,case_0001,1,ok\n2,case_0002,1,ok\n3,case_0003,1,ok\n");
  // a stale shard of another sharding in the same directory
  write_file(dir / "summary_shard_1_of_2.csv", h + "0,case_0000,1,ok\n");
  EXPECT_THROW(flexarm::merge_sweep_summaries({dir.string()}), flexarm::SweepError);
  fs::remove(dir / "summary_shard_1_of_2.csv");
  // a row in the wrong shard
  write_file(dir / "summary_shard_2_of_3.csv", h + "2,case_0002,1,ok\n");
  try {
    flexarm::merge_sweep_summaries({dir.string()});
    FAIL() << "no error";
  } catch (const flexarm::SweepError& e) {
    EXPECT_NE(std::string(e.what()).find("case 2 does not belong to shard 2 of 3"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(SweepSpec, MonteCarloPdsSpecDrawsTheFourParametersWithinTwentyPercent) {
  const auto [spec, cases, cfgs] = load_shipped("configs/sweeps/montecarlo_pds.yaml");
  ASSERT_EQ(cases.size(), 100u);
  EXPECT_EQ(spec.keys(), (std::vector<std::string>{"plant.tip_mass", "plant.EI", "plant.rho_A", "plant.hub_inertia"}));
  const flexarm::SimulationConfig nominal = flexarm::load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/paper/pds.yaml", {});
  const double base[4] = {nominal.plant.tip_mass, nominal.plant.EI, nominal.plant.rho_A, nominal.plant.hub_inertia};
  double lo[4] = {9, 9, 9, 9}, hi[4] = {0, 0, 0, 0};
  for (const auto& c : cfgs) {
    const double v[4] = {c.plant.tip_mass, c.plant.EI, c.plant.rho_A, c.plant.hub_inertia};
    for (int k = 0; k < 4; ++k) {
      const double r = v[k] / base[k];
      EXPECT_GT(r, 0.8 - 1e-12) << k;
      EXPECT_LT(r, 1.2 + 1e-12) << k;
      lo[k] = std::min(lo[k], r), hi[k] = std::max(hi[k], r);
    }
    EXPECT_EQ(c.pds.kp, nominal.pds.kp);  // the controller is the paper's
    EXPECT_EQ(c.discretization.nodes, 12);
  }
  // 100 uniform draws cover the range: P(all above 0.85) = 0.75^100, negligible
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT(lo[k], 0.85) << k;
    EXPECT_GT(hi[k], 1.15) << k;
  }
}

#ifdef FLEXARM_SIM_PATH
namespace {
using Result = CommandResult;
}  // namespace

// not in the anonymous namespace: the TEST_F classes derive from it (-Wsubobject-linkage in a
// unity build)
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
  EXPECT_NE(s.find(",error\n"), std::string::npos) << s;
  EXPECT_EQ(s.find(",failed\n"), std::string::npos) << s;  // failed is for cases beyond a bound
  EXPECT_NE(file("out/cases.log").find("case_0001 error: "), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "case_0001.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "case_0001.csv.tmp"));
  // --resume retries the failed case (it fails again) and keeps the good one
  const Result again = sim("sweep f.yaml -d out --resume");
  EXPECT_EQ(again.code, 3) << again.err;
  EXPECT_NE(again.out.find("1 already done, skipped"), std::string::npos) << again.out;
  EXPECT_EQ(file("out/summary.csv"), s);
}

namespace {
// the cells of a summary row by column name
std::map<std::string, std::string> summary_row(const std::string& summary, int index) {
  std::stringstream ss(summary);
  std::string h, line;
  std::getline(ss, h);
  std::vector<std::string> names;
  std::stringstream hs(h);
  for (std::string c; std::getline(hs, c, ',');) names.push_back(c);
  std::map<std::string, std::string> out;
  while (std::getline(ss, line)) {
    if (line.rfind(std::to_string(index) + ",", 0) != 0) continue;
    std::stringstream ls(line);
    std::size_t k = 0;
    for (std::string c; std::getline(ls, c, ',') && k < names.size(); ++k) out[names[k]] = c;
  }
  return out;
}
}  // namespace

TEST_F(SweepCli, ACaseBeyondABoundFailsAndStatsCountsTheStatuses) {
  // 2 x 2 cases: a constant open-loop hub torque of 0.5 or 2 N m, and one internal step per
  // sample (the run throws: error). Without bounds every finished case is ok.
  const char* grid = "grid:\n  cartesian:\n    inputs.tau: [0.5, 2.0]\n    integrator.max_steps: [500, 1]\n";
  write_file(dir_ / "free.yaml", std::string("base: base.yaml\n") + grid);
  EXPECT_EQ(sim("sweep free.yaml -d free").code, 3);  // the error cases
  const std::string free = file("free/summary.csv");
  const auto small = summary_row(free, 0), large = summary_row(free, 2);
  ASSERT_EQ(small.at("status"), "ok");
  ASSERT_EQ(large.at("status"), "ok");
  EXPECT_EQ(summary_row(free, 1).at("status"), "error");
  EXPECT_EQ(summary_row(free, 3).at("status"), "error");
  // the independent truth: open loop, the command is the constant torque, so max abs(tau) is it
  EXPECT_EQ(small.at("mim_tau"), "0.5");
  EXPECT_EQ(large.at("mim_tau"), "2");
  // a bound of 1 N m between them: the 2 N m case fails, its metrics kept; the 0.5 N m case stays
  // ok; a loose whole-beam bound that neither exceeds changes nothing
  write_file(dir_ / "bounded.yaml", std::string("base: base.yaml\nbounds:\n  mim_tau: 1.0\n  max_w_beam: 1.0\n") + grid);
  const Result r = sim("sweep bounded.yaml -d out");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.out.find("4 run, 1 failed (beyond the spec's bounds), 2 errors"), std::string::npos) << r.out;
  const std::string s = file("out/summary.csv");
  EXPECT_EQ(summary_row(s, 0).at("status"), "ok");
  EXPECT_EQ(summary_row(s, 2).at("status"), "failed");
  EXPECT_EQ(summary_row(s, 2).at("max_w_beam"), large.at("max_w_beam"));
  EXPECT_EQ(summary_row(s, 1).at("status"), "error");
  EXPECT_TRUE(fs::exists(dir_ / "out" / "case_0002.csv"));  // the run finished
  EXPECT_NE(file("out/cases.log").find("case_0002 failed: beyond bounds: mim_tau 2 > bound 1\n"), std::string::npos)
      << file("out/cases.log");
  EXPECT_NE(file("out/cases.log").find("case_0000 ok\n"), std::string::npos) << file("out/cases.log");
  // stats: 4 cases, 1 ok, 1 failed, 2 errors; the statistics of the ok case only
  const Result st = sim("stats out");
  ASSERT_EQ(st.code, 0) << st.err;
  EXPECT_NE(st.out.find("\nmim_tau,4,1,1,2,0,1,0.5,"), std::string::npos) << st.out;
  const Result sf = sim("stats free");
  EXPECT_NE(sf.out.find("\nmim_tau,4,2,0,2,0,2,1.25,"), std::string::npos) << sf.out;
  // --resume on the unbounded sweep's directory with the bounds: the case whose status the
  // bounds change is run again, the ok one kept; the summary is the bounded sweep's
  const Result res = sim("sweep bounded.yaml -d free --resume");
  EXPECT_EQ(res.code, 3) << res.err;
  EXPECT_NE(res.out.find("(1 already done, skipped), 3 run"), std::string::npos) << res.out;
  EXPECT_EQ(file("free/summary.csv"), s);
}
#endif

#ifdef FLEXARM_SIM_PATH
TEST_F(SweepCli, SampledSweepDoesNotDependOnShardingOrResuming) {
  write_file(dir_ / "mc.yaml", kSampleSpec);
  // --dry-run validates every case and writes nothing
  const Result dry = sim("sweep mc.yaml -d all --dry-run --shard 2/3");
  ASSERT_EQ(dry.code, 0) << dry.err;
  EXPECT_NE(dry.out.find("valid, 9 cases (4 swept keys), 3 in shard 2/3; nothing run or written"), std::string::npos) << dry.out;
  EXPECT_FALSE(fs::exists(dir_ / "all"));
  const Result all = sim("sweep mc.yaml -d all");
  ASSERT_EQ(all.code, 0) << all.err;
  const std::string summary = file("all/summary.csv");
  // the drawn values are the summary's columns
  const auto spec = flexarm::load_sweep_spec((dir_ / "mc.yaml").string());
  const auto cases = flexarm::expand_sweep(spec);
  for (const auto& c : cases) {
    std::string row = std::to_string(c.index) + "," + c.name;
    for (const auto& v : c.values) row += "," + v;
    EXPECT_NE(summary.find("\n" + row + ","), std::string::npos) << row;
  }
  // 3 shards, in reverse order, with 2 jobs: same summary and case CSVs
  for (int k = 3; k >= 1; --k) {
    const Result r = sim("sweep mc.yaml -d shards --jobs 2 --shard " + std::to_string(k) + "/3");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  ASSERT_EQ(sim("merge shards -o merged.csv --stats merged_stats.csv").code, 0);
  EXPECT_EQ(file("merged.csv"), summary);
  for (const auto& c : cases) EXPECT_EQ(file("shards/" + c.name + ".csv"), file("all/" + c.name + ".csv")) << c.name;
  // stats: the merge's and the stats command's (on the directory or the file) are the library's
  const std::string st = flexarm::sweep_statistics(summary);
  EXPECT_EQ(file("merged_stats.csv"), st);
  ASSERT_EQ(sim("stats all -o st.csv").code, 0);
  EXPECT_EQ(file("st.csv"), st);
  const Result out = sim("stats merged.csv");
  ASSERT_EQ(out.code, 0) << out.err;
  EXPECT_EQ(out.out, st);
  write_file(dir_ / "not_a_summary.csv", "a,b\n1,2\n");
  const Result bad = sim("stats not_a_summary.csv -o bad_stats.csv");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("not a sweep summary"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad_stats.csv"));
  // shard 2 "cancelled" after one case: its summary and one case gone; merge names it, --resume completes it
  fs::remove(dir_ / "shards" / "summary_shard_2_of_3.csv");
  fs::remove(dir_ / "shards" / "case_0004.csv");
  fs::remove(dir_ / "shards" / "case_0004.summary.csv");
  const Result miss = sim("merge shards -o m2.csv");
  EXPECT_EQ(miss.code, 2);
  EXPECT_NE(miss.err.find("missing shard summary summary_shard_2_of_3.csv"), std::string::npos) << miss.err;
  EXPECT_FALSE(fs::exists(dir_ / "m2.csv"));
  const Result res = sim("sweep mc.yaml -d shards --shard 2/3 --resume");
  ASSERT_EQ(res.code, 0) << res.err;
  EXPECT_NE(res.out.find("3 cases (2 already done, skipped), 1 run"), std::string::npos) << res.out;
  ASSERT_EQ(sim("merge shards -o m2.csv").code, 0);
  EXPECT_EQ(file("m2.csv"), summary);
}
#endif
