// YAML configuration loader: defaults, error messages (key path, line, suggestion), overrides,
// validation ranges, inputs.file resolution and the dump/load round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "flexarm/io/config_loader.hpp"

using namespace flexarm;
namespace fs = std::filesystem;

namespace {

fs::path make_temp_dir() { return test_support::make_temp_dir("config"); }
using test_support::write_file;

ConfigError expect_error(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  try {
    load_config_string(yaml, overrides, "cfg.yaml");
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << yaml;
  return ConfigError("");
}

}  // namespace

TEST(ConfigDefaults, EqualThePapersTable3AndSection5) {
  const SimulationConfig c = load_config_string("");
  // Table 3
  EXPECT_EQ(c.plant.rho_A, 2.34);
  EXPECT_EQ(c.plant.EI, 4.5e3);
  EXPECT_EQ(c.plant.length, 1.0);
  EXPECT_EQ(c.plant.tip_mass, 2.0);
  EXPECT_EQ(c.plant.hub_inertia, 0.01);
  EXPECT_EQ(c.plant.gravity, 9.81);
  // Section 5: reference and PDS gains
  EXPECT_EQ(c.reference.type, Reference::Type::Cosine);
  EXPECT_EQ(c.reference.amplitude, 0.62);
  EXPECT_NEAR(c.reference.omega, 0.9 * M_PI, 1e-15);
  EXPECT_EQ(c.controller, ControllerKind::Pds);
  EXPECT_EQ(c.pds.kp, 50000);
  EXPECT_EQ(c.pds.kpw, 50000);
  EXPECT_EQ(c.pds.kd, 2000);
  EXPECT_EQ(c.pds.kdw, 2000);
  EXPECT_EQ(c.pds.ksw, 5);
  EXPECT_EQ(c.pds.ki, 0);
  EXPECT_TRUE(c.pds.continuous);
  // numerics
  EXPECT_EQ(c.discretization.method, SpatialMethod::Chebyshev);
  EXPECT_EQ(c.discretization.nodes, 20);
  EXPECT_EQ(c.integrator.rtol, 1e-8);
  EXPECT_EQ(c.integrator.atol, 1e-10);
  EXPECT_EQ(c.sampling_period, 1e-3);
  EXPECT_EQ(c.t_end, 5.0);
  // an empty document, an empty map and a section without keys are all "defaults"
  EXPECT_EQ(dump_config(load_config_string("{}")), dump_config(c));
  EXPECT_EQ(dump_config(load_config_string("plant:\n")), dump_config(c));
  EXPECT_EQ(dump_config(c), dump_config(SimulationConfig{}));
}

#ifdef FLEXARM_SOURCE_DIR
TEST(ConfigFiles, DefaultYamlSpellsOutEveryKeyWithTheStructDefaults) {
  const std::string path = std::string(FLEXARM_SOURCE_DIR) + "/configs/default.yaml";
  const SimulationConfig c = load_config(path, {});
  EXPECT_EQ(dump_config(c), dump_config(SimulationConfig{}));
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const std::string& key : config_keys()) {
    const std::string leaf = key.substr(key.rfind('.') + 1);
    EXPECT_NE(text.find("  " + leaf + ":"), std::string::npos) << key << " not written out in default.yaml";
  }
}

TEST(ConfigFiles, PaperPdsYamlHasThePaperGains) {
  const SimulationConfig c = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/paper/pds.yaml", {});
  EXPECT_EQ(c.controller, ControllerKind::Pds);
  EXPECT_EQ(c.pds.kp, 50000);
  EXPECT_EQ(c.pds.kpw, 50000);
  EXPECT_EQ(c.pds.kd, 2000);
  EXPECT_EQ(c.pds.kdw, 2000);
  EXPECT_EQ(c.pds.ksw, 5);
  EXPECT_EQ(c.pds.ki, 0);
  EXPECT_TRUE(c.pds.continuous);
  EXPECT_EQ(c.reference.amplitude, 0.62);
  EXPECT_EQ(c.reference.omega, 2.827433388230814);
  EXPECT_EQ(dump_config(c), dump_config(SimulationConfig{}));  // = the nominal scenario
}

TEST(ConfigFiles, PaperNominalYamlIsSection5) {
  const SimulationConfig c = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/paper/nominal.yaml", {});
  EXPECT_EQ(c.controller, ControllerKind::Mpoc);
  EXPECT_EQ(c.mpoc.settings.lambda_theta, 5);
  EXPECT_EQ(c.mpoc.settings.lambda_omega, 5);
  EXPECT_EQ(c.mpoc.settings.c_f, 0.05);
  EXPECT_EQ(c.mpoc.settings.c_delta1, 0.95);
  EXPECT_EQ(c.mpoc.settings.c_delta2, 0.9);
  EXPECT_EQ(c.w_tip_hat0, 0.10);
  EXPECT_EQ(c.reference.amplitude, 0.62);
  EXPECT_EQ(c.observer.type, ObserverKind::Pde);
  EXPECT_FALSE(c.mpoc.settings.adaptation.enabled);  // off in the nominal scenario
  EXPECT_EQ(c.uncertainty.percent, 0);
  const SimulationConfig u = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/paper/uncertainty.yaml", {});
  EXPECT_TRUE(u.mpoc.settings.adaptation.enabled);  // on under uncertainty
  EXPECT_GT(u.uncertainty.percent, 0);
  // --set overrides the MPOC keys like any key
  const SimulationConfig o = load_config(std::string(FLEXARM_SOURCE_DIR) + "/configs/paper/nominal.yaml",
                                         {"controller.mpoc.zeta1=0.2", "controller.mpoc.regularization=tanh"});
  EXPECT_EQ(o.mpoc.settings.zeta1, 0.2);
  EXPECT_EQ(o.mpoc.settings.regularization, Regularization::Tanh);
}
#endif

struct MalformedCase {
  const char* name;
  std::string yaml;
  std::vector<std::string> overrides;
  std::vector<std::string> expected;  ///< substrings of what()
  int line;                           ///< expected 1-based line (0: not from the file)
};

// readable parameter names in test listings (ctest shows GetParam())
void PrintTo(const MalformedCase& c, std::ostream* os) { *os << c.name; }

class ConfigMalformed : public ::testing::TestWithParam<MalformedCase> {};

TEST_P(ConfigMalformed, MessageNamesKeyAndLine) {
  const MalformedCase& c = GetParam();
  const ConfigError e = expect_error(c.yaml, c.overrides);
  const std::string msg = e.what();
  for (const std::string& s : c.expected) EXPECT_NE(msg.find(s), std::string::npos) << "'" << s << "' not in: " << msg;
  EXPECT_EQ(e.line(), c.line) << msg;
  if (c.line > 0) {
    EXPECT_EQ(msg.rfind("cfg.yaml:" + std::to_string(c.line) + ":", 0), 0u) << msg;
  } else {
    EXPECT_EQ(msg.find("cfg.yaml:"), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, ConfigMalformed,
    ::testing::Values(
        MalformedCase{"UnknownKey", "plant:\n  EI: 4500\n  EJ: 1\n", {}, {"unknown key 'plant.EJ'", "did you mean 'plant.EI'?"}, 3},
        MalformedCase{"UnknownKeyCase", "plant:\n  rhoA: 2\n", {}, {"plant.rhoA", "did you mean 'plant.rho_A'?"}, 2},
        MalformedCase{"UnknownSection", "plnt:\n  EI: 1\n", {}, {"unknown key 'plnt'", "did you mean 'plant'?"}, 1},
        MalformedCase{"LeafAtTopLevel", "t_end: 4\n", {}, {"unknown key 't_end'", "did you mean 'simulation.t_end'?"}, 1},
        MalformedCase{"UnknownNested", "controller:\n  pds:\n    kq: 1\n", {}, {"controller.pds.kq", "did you mean 'controller.pds."}, 3},
        MalformedCase{"NumberGotString", "plant:\n  rho_A: 2\n  EI: abc\n", {}, {"cfg.yaml:3:7: plant.EI: expected a number, got 'abc'"}, 3},
        MalformedCase{"NumberGotQuoted", "plant:\n  EI: \"4500\"\n", {}, {"plant.EI", "expected a number", "string '4500'"}, 2},
        MalformedCase{"NumberGotList", "plant:\n  EI: [1, 2]\n", {}, {"plant.EI", "expected a number, got a list"}, 2},
        MalformedCase{"NumberEmpty", "plant:\n  EI:\n", {}, {"plant.EI", "expected a number, got an empty value"}, 2},
        MalformedCase{"MapExpected", "\nplant: 5\n", {}, {"plant", "expected a map, got '5'"}, 2},
        MalformedCase{"BoolExpected", "controller:\n  pds:\n    continuous: 3\n", {}, {"controller.pds.continuous", "expected a bool"}, 3},
        MalformedCase{"IntExpected", "discretization:\n  nodes: 20.5\n", {}, {"discretization.nodes", "expected an integer, got '20.5'"}, 2},
        MalformedCase{"StringExpected", "discretization:\n  method: {a: 1}\n", {}, {"discretization.method", "expected a string"}, 2},
        MalformedCase{"NotFinite", "plant:\n  EI: .inf\n", {}, {"plant.EI", "finite"}, 2},
        MalformedCase{"NaN", "initial:\n  theta: .nan\n", {}, {"initial.theta", "finite"}, 2},
        MalformedCase{"NegativeEI", "plant:\n  EI: -1\n", {}, {"plant.EI", "> 0"}, 2},
        MalformedCase{"ZeroTipMass", "plant:\n  tip_mass: 0\n", {}, {"plant.tip_mass", "> 0"}, 2},
        MalformedCase{"NegativeGravity", "plant:\n  gravity: -9.81\n", {}, {"plant.gravity", ">= 0"}, 2},
        MalformedCase{"NodesTooFewCheb", "discretization:\n  nodes: 3\n", {}, {"discretization.nodes", "[4, 64]"}, 2},
        MalformedCase{"NodesTooManyCheb", "discretization:\n  method: chebyshev\n  nodes: 65\n", {}, {"discretization.nodes", "[4, 64]"}, 3},
        MalformedCase{"NodesTooManyFd", "discretization:\n  method: fd\n  nodes: 5000\n", {}, {"discretization.nodes", "[4, 4096]"}, 3},
        MalformedCase{"BadMethod", "discretization:\n  method: spectral\n", {}, {"discretization.method", "'chebyshev' or 'fd'", "spectral"}, 2},
        MalformedCase{"RtolTooLarge", "integrator:\n  rtol: 1\n", {}, {"integrator.rtol", "< 1"}, 2},
        MalformedCase{"AtolZero", "integrator:\n  atol: 0\n", {}, {"integrator.atol", "> 0"}, 2},
        MalformedCase{"MaxOrder", "integrator:\n  max_order: 6\n", {}, {"integrator.max_order", "[1, 5]"}, 2},
        MalformedCase{"MaxSteps", "integrator:\n  max_steps: 0\n", {}, {"integrator.max_steps", ">= 1"}, 2},
        MalformedCase{"VelocityAtolScale", "integrator:\n  velocity_atol_scale: 0\n", {}, {"integrator.velocity_atol_scale", "> 0"}, 2},
        MalformedCase{"ErrorTestBool", "integrator:\n  error_test_positions_only: all\n", {}, {"integrator.error_test_positions_only", "expected a bool"}, 2},
        MalformedCase{"PeriodZero", "sampling:\n  period: 0\n", {}, {"sampling.period", "> 0"}, 2},
        MalformedCase{"TEndNegative", "simulation:\n  t_end: -1\n", {}, {"simulation.t_end", "> 0"}, 2},
        MalformedCase{"PeriodAboveTEnd", "sampling:\n  period: 0.1\nsimulation:\n  t_end: 0.05\n", {}, {"sampling.period", "simulation.t_end"}, 2},
        MalformedCase{"PeriodAboveTEndFromTEnd", "simulation:\n  t_end: 1.0e-4\n", {}, {"sampling.period", "simulation.t_end"}, 2},
        MalformedCase{"OutputEvery", "simulation:\n  output_every: 0\n", {}, {"simulation.output_every", ">= 1"}, 2},
        MalformedCase{"ProfileEvery", "simulation:\n  profile_every: 0\n", {}, {"simulation.profile_every", ">= 1"}, 2},
        MalformedCase{"ReferenceType", "reference:\n  type: sine\n", {}, {"reference.type", "cosine", "quintic"}, 2},
        MalformedCase{"ReferenceDuration", "reference:\n  duration: 0\n", {}, {"reference.duration", "> 0"}, 2},
        MalformedCase{"ControllerType", "controller:\n  type: lqr\n", {}, {"controller.type", "'none', 'pds', 'mpoc' or 'lqg'"}, 2},
        MalformedCase{"MpocRegularization", "controller:\n  type: mpoc\n  mpoc:\n    regularization: sign\n", {},
                      {"controller.mpoc.regularization", "'saturation', 'tanh' or 'none'"}, 4},
        MalformedCase{"MpocNegativeZeta", "controller:\n  mpoc:\n    zeta2: -1\n", {}, {"controller.mpoc.zeta2", ">= 0"}, 3},
        MalformedCase{"MpocReachMaxBelowFloor", "controller:\n  mpoc:\n    reach_max1: 5\n", {},
                      {"controller.mpoc.reach_max1", "0 (unbounded) or >= reach_min1", "(got 5)"}, 3},
        MalformedCase{"MpocTanhNeedsZeta", "controller:\n  mpoc:\n    regularization: tanh\n    zeta1: 0\n", {},
                      {"controller.mpoc.zeta1", "> 0 with regularization 'tanh'"}, 4},
        MalformedCase{"MpocLambdaZero", "controller:\n  mpoc:\n    lambda_theta: 0\n", {}, {"controller.mpoc.lambda_theta", "> 0"}, 3},
        MalformedCase{"MpocAdaptationBounds", "controller:\n  mpoc:\n    adaptation:\n      lower: 1.5\n", {},
                      {"controller.mpoc.adaptation.lower", "(0, 1]"}, 4},
        MalformedCase{"LoopModeNeedsMpoc", "loop:\n  mode: continuous\n", {}, {"loop.mode", "mpoc"}, 2},
        MalformedCase{"LoopModeUnknown", "loop:\n  mode: fast\n", {}, {"loop.mode", "'sampled' or 'continuous'"}, 2},
        MalformedCase{"UncertaintyRange", "uncertainty:\n  percent: -95\n", {}, {"uncertainty.percent", "(-90, 900)"}, 2},
        MalformedCase{"ArmFactorRange", "uncertainty:\n  arm:\n    EI: 0\n", {}, {"uncertainty.arm.EI", "(0.1, 10)"}, 3},
        MalformedCase{"ActuatorNegative", "actuators:\n  tau_max: -1\n", {}, {"actuators.tau_max", ">= 0"}, 2},
        MalformedCase{"DuplicateKey", "plant:\n  EI: 1\n  EI: 2\n", {}, {"plant.EI", "duplicate"}, 3},
        MalformedCase{"SyntaxError", "plant:\n  EI: [1, 2\nsampling: {}\n", {}, {"invalid YAML"}, 3},
        MalformedCase{"TopLevelList", "- 1\n- 2\n", {}, {"top level must be a map"}, 1},
        MalformedCase{"BadOverrideKey", "", {"plant.EJ=3"}, {"--set", "plant.EJ", "did you mean 'plant.EI'?"}, 0},
        MalformedCase{"BadOverrideValue", "", {"plant.EI=abc"}, {"--set", "plant.EI", "expected a number, got 'abc'"}, 0},
        MalformedCase{"OverrideWithoutValue", "", {"plant.EI"}, {"--set", "key=value"}, 0},
        MalformedCase{"OverrideSection", "", {"plant=3"}, {"--set", "plant", "section"}, 0},
        MalformedCase{"OverrideOutOfRange", "plant:\n  EI: 4500\n", {"plant.EI=-4"}, {"--set 'plant.EI=-4'", "plant.EI", "> 0"}, 0},
        MalformedCase{"OverridePeriod", "", {"sampling.period=10"}, {"--set", "sampling.period", "simulation.t_end"}, 0}),
    [](const ::testing::TestParamInfo<MalformedCase>& i) { return std::string(i.param.name); });

TEST(ConfigErrors, KeyAccessorNamesTheKey) {
  const ConfigError e = expect_error("plant:\n  EI: -1\n");
  EXPECT_EQ(e.key(), "plant.EI");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.column(), 7);
}

TEST(ConfigErrors, MissingFileNamesThePath) {
  try {
    load_config("/nonexistent/dir/flexarm.yaml", {});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/flexarm.yaml"), std::string::npos) << e.what();
  }
}

TEST(ConfigErrors, ValidateConfigChecksProgrammaticConfigs) {
  SimulationConfig c;
  EXPECT_NO_THROW(validate_config(c));
  c.plant.EI = NAN;
  try {
    validate_config(c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "plant.EI");
  }
}

TEST(ConfigValues, AcceptedSpellings) {
  const SimulationConfig c = load_config_string(
      "plant: {EI: 5e3, rho_A: 3}\n"
      "discretization: {method: fd, nodes: 100}\n"
      "controller:\n  type: 'none'\n  pds: {continuous: false}\n"
      "reference: {type: quintic, target: -1.5}\n");
  EXPECT_EQ(c.plant.EI, 5000);
  EXPECT_EQ(c.plant.rho_A, 3);
  EXPECT_EQ(c.discretization.method, SpatialMethod::FiniteDifference);
  EXPECT_EQ(c.discretization.nodes, 100);
  EXPECT_EQ(c.controller, ControllerKind::None);
  EXPECT_FALSE(c.pds.continuous);
  EXPECT_EQ(c.reference.type, Reference::Type::Quintic);
  EXPECT_EQ(c.reference.target, -1.5);
  EXPECT_EQ(c.plant.length, 1.0);  // untouched keys keep their defaults
}

TEST(ConfigOverrides, AppliedOnTopOfTheFileInOrder) {
  const std::string yaml = "plant:\n  EI: 5000\n  rho_A: 3\ndiscretization:\n  nodes: 12\n";
  const SimulationConfig c = load_config_string(
      yaml, {"plant.EI=6000", "discretization.method=fd", "controller.pds.continuous=false", "plant.EI=7000",
             "discretization.nodes = 16", "inputs.file=table.csv"});
  EXPECT_EQ(c.plant.EI, 7000);  // the last --set wins
  EXPECT_EQ(c.plant.rho_A, 3);  // the file's value where no --set
  EXPECT_EQ(c.discretization.method, SpatialMethod::FiniteDifference);
  EXPECT_EQ(c.discretization.nodes, 16);
  EXPECT_FALSE(c.pds.continuous);
  EXPECT_EQ(c.inputs.file, "table.csv");  // --set paths stay relative to the working directory
  // the file itself is unchanged without overrides
  EXPECT_EQ(load_config_string(yaml).plant.EI, 5000);
  // an override can make an otherwise invalid file valid (validation runs after the overrides)
  EXPECT_EQ(load_config_string("plant:\n  EI: -1\n", {"plant.EI=1"}).plant.EI, 1);
}

TEST(ConfigDump, RoundTripsExactlyAndWritesEveryKey) {
  SimulationConfig c;
  c.plant.EI = 0.1 + 0.2;
  c.plant.rho_A = 1.0 / 3.0;
  c.plant.gravity = 0;
  c.discretization = {SpatialMethod::FiniteDifference, 123};
  c.integrator.rtol = 3.3e-9;
  c.integrator.max_steps = 1234567;
  c.integrator.max_order = 4;
  c.integrator.velocity_atol_scale = 0.01;
  c.integrator.error_test_positions_only = false;
  c.sampling_period = 2.5e-4;
  c.t_end = 0.75;
  c.output_every = 3;
  c.profile_every = 7;
  c.theta0 = -1e-300;
  c.theta_d0 = 6.02214076e23;
  c.reference = {Reference::Type::Quintic, 0.1, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7};  // ..., omega, offset, value, ...
  c.controller = ControllerKind::None;
  c.pds.continuous = false;
  c.pds.ksw = std::nextafter(5.0, 6.0);
  c.inputs.tau = -2;
  c.inputs.F_b = 1e-17;
  c.disturbance = {0.25, -0.125};
  const std::string dumped = dump_config(c);
  for (const std::string& key : config_keys()) {
    const std::string leaf = key.substr(key.rfind('.') + 1);
    EXPECT_NE(dumped.find(leaf + ": "), std::string::npos) << key << "\n" << dumped;
  }
  const SimulationConfig back = load_config_string(dumped);
  EXPECT_EQ(dump_config(back), dumped);
  EXPECT_EQ(back.plant.EI, c.plant.EI);
  EXPECT_EQ(back.plant.rho_A, c.plant.rho_A);
  EXPECT_EQ(back.theta0, c.theta0);
  EXPECT_EQ(back.theta_d0, c.theta_d0);
  EXPECT_EQ(back.pds.ksw, c.pds.ksw);
  EXPECT_EQ(back.integrator.max_steps, c.integrator.max_steps);
  EXPECT_EQ(back.integrator.max_order, 4);
  EXPECT_EQ(back.integrator.velocity_atol_scale, 0.01);
  EXPECT_FALSE(back.integrator.error_test_positions_only);
  EXPECT_EQ(back.discretization.method, SpatialMethod::FiniteDifference);
  EXPECT_EQ(back.reference.duration, 0.7);
  EXPECT_FALSE(back.pds.continuous);
  // strings with YAML-special characters survive (a file under controller pds is not read)
  SimulationConfig s;
  s.inputs.file = "dir with: colon/#hash \"quoted\" \\back.csv";
  EXPECT_EQ(load_config_string(dump_config(s)).inputs.file, s.inputs.file);
}

TEST(ConfigInputsFile, RelativePathResolvesAgainstTheConfigDirectory) {
  const fs::path dir = make_temp_dir();
  fs::create_directories(dir / "sub");
  write_file(dir / "sub" / "table.csv", "t,tau,F_b\n0,1,0\n1,2,0\n");
  write_file(dir / "sub" / "cfg.yaml", "controller:\n  type: none\ninputs:\n  file: table.csv\n");
  const SimulationConfig c = load_config((dir / "sub" / "cfg.yaml").string(), {});
  EXPECT_TRUE(fs::path(c.inputs.file).is_absolute()) << c.inputs.file;
  EXPECT_TRUE(fs::equivalent(c.inputs.file, dir / "sub" / "table.csv")) << c.inputs.file;
  // a bad table is a configuration error naming inputs.file and the table's line
  write_file(dir / "sub" / "bad.csv", "t,tau,F_b\n0,1,0\n0,2,0\n");
  write_file(dir / "sub" / "cfg2.yaml", "controller:\n  type: none\ninputs:\n  file: bad.csv\n");
  try {
    load_config((dir / "sub" / "cfg2.yaml").string(), {});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.key(), "inputs.file");
    EXPECT_EQ(e.line(), 4) << msg;
    EXPECT_NE(msg.find("strictly increasing"), std::string::npos) << msg;
  }
  // a missing table as well
  try {
    load_config((dir / "sub" / "cfg.yaml").string(), {"inputs.file=" + (dir / "missing.csv").string()});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "inputs.file");
    EXPECT_NE(std::string(e.what()).find("--set"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// Every enumerated option: each documented word (docs/config.md) becomes its own enum value
// and reads back as the same word; an unknown word fails in the loader naming the key, the
// source line and every accepted word.
TEST(ConfigOptions, EveryWordRoundTripsAndUnknownWordsNameTheChoices) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> options = {
      {"plant.hub", {"free", "prescribed"}},
      {"plant.model", {"full", "modal"}},
      {"discretization.method", {"chebyshev", "fd"}},
      {"integrator.type", {"ida", "generalized_alpha"}},
      {"observer.type", {"pde", "modal", "none"}},
      {"observer.joint_acceleration", {"model", "measured"}},
      {"observer.injection", {"pd", "paper"}},
      {"observer.internal_model", {"plant", "paper", "own"}},
      {"sensors.type", {"exact", "noisy"}},
      {"sensors.w3", {"exact", "strain_gauge", "backward_difference"}},
      {"reference.type", {"cosine", "constant", "quintic", "spin_up"}},
      {"controller.type", {"none", "pds", "mpoc", "lqg"}},
      {"controller.internal_model", {"plant", "paper", "own"}},
      {"controller.mpoc.regularization", {"saturation", "tanh", "none"}},
      {"controller.mpoc.fault_action", {"hold", "zero"}},
      {"controller.mpoc.discretization", {"auto", "explicit", "implicit"}},
      {"loop.mode", {"sampled", "continuous"}},
      {"inputs.type", {"auto", "constant", "file", "chirp", "multisine"}},
      {"identify.loss", {"none", "huber", "cauchy"}},
      {"identify.init", {"frequency", "config"}},
  };
  for (const auto& [key, words] : options) {
    std::vector<std::string> dumps;
    for (const std::string& w : words) {
      SimulationConfig c;
      set_config_value(c, key, w);
      EXPECT_EQ(config_value(c, key), w) << key;
      const std::string d = dump_config(c);
      for (const std::string& other : dumps) EXPECT_NE(d, other) << key << ": two words give the same configuration";
      dumps.push_back(d);
    }
    const std::size_t dot = key.rfind('.');
    std::string yaml;  // the key as a nested map, its value on the last line
    std::size_t start = 0, depth = 0;
    for (std::size_t i; (i = key.find('.', start)) != std::string::npos; start = i + 1, ++depth)
      yaml += std::string(2 * depth, ' ') + key.substr(start, i - start) + ":\n";
    yaml += std::string(2 * depth, ' ') + key.substr(dot + 1) + ": bogus\n";
    const ConfigError e = expect_error(yaml);
    EXPECT_EQ(e.key(), key);
    EXPECT_EQ(e.line(), static_cast<int>(depth) + 1) << e.what();
    const std::string msg = e.what();
    EXPECT_NE(msg.find("(got 'bogus')"), std::string::npos) << msg;
    for (const std::string& w : words) EXPECT_NE(msg.find("'" + w + "'"), std::string::npos) << msg << " lacks " << w;
  }
}

namespace {

// The key tables of docs/config.md ("| key | meaning | unit | default | valid |"): each documented
// key (a row may name several: "`a.b.c`, `.d`" or "`a.b.c`, `d`" is a.b.c and a.b.d) and its
// "valid" cell. Cells split at unescaped '|'.
std::map<std::string, std::string> documented_keys() {
  std::ifstream in(std::string(FLEXARM_SOURCE_DIR) + "/docs/config.md");
  EXPECT_TRUE(in.good()) << "docs/config.md not readable";
  std::map<std::string, std::string> out;
  bool in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| key | meaning | unit | default | valid |", 0) == 0) {
      in_table = true;
      continue;
    }
    if (line.rfind("|", 0) != 0) {
      in_table = false;
      continue;
    }
    if (!in_table || line.rfind("| -", 0) == 0 || line.rfind("|-", 0) == 0) continue;
    std::vector<std::string> cells;
    std::string cur;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|' && line[i - 1] != '\\') {
        cells.push_back(cur);
        cur.clear();
      } else {
        cur += line[i];
      }
    }
    EXPECT_EQ(cells.size(), 5u) << "docs/config.md: a key row without 5 cells: " << line;
    if (cells.size() != 5) continue;
    std::vector<std::string> names;
    for (std::size_t b = cells[0].find('`'); b != std::string::npos; b = cells[0].find('`', b + 1)) {
      const std::size_t e = cells[0].find('`', b + 1);
      names.push_back(cells[0].substr(b + 1, e - b - 1));
      b = e;
    }
    EXPECT_FALSE(names.empty()) << line;
    if (names.empty()) continue;
    const std::string parent = names[0].substr(0, names[0].rfind('.') + 1);
    for (std::size_t i = 0; i < names.size(); ++i) {
      std::string key = names[i];
      if (i > 0) key = parent + (key[0] == '.' ? key.substr(1) : key);
      EXPECT_EQ(out.count(key), 0u) << "docs/config.md documents " << key << " twice";
      out[key] = cells[4];
    }
  }
  return out;
}

// The numbers written in a "valid" cell.
std::vector<double> numbers_in(const std::string& text) {
  std::vector<double> out;
  for (std::size_t i = 0; i < text.size();) {
    const bool starts = std::isdigit(static_cast<unsigned char>(text[i])) ||
                        (text[i] == '-' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1])));
    if (!starts || (i > 0 && (std::isalnum(static_cast<unsigned char>(text[i - 1])) || text[i - 1] == '_'))) {
      ++i;
      continue;
    }
    char* end = nullptr;
    out.push_back(std::strtod(text.c_str() + i, &end));
    i = static_cast<std::size_t>(end - text.c_str());
  }
  return out;
}

}  // namespace

// docs/config.md and the schema agree: the documented keys are the loader's keys, and every
// declared range (config_ranges: the blocks' declarations and the validator's own) appears in
// its key's "valid" cell: its bounds as numbers, a one-sided bound with its operator ("> 0" is
// not ">= 0"), a two-sided one written as an interval with the same brackets.
TEST(ConfigDocs, KeyTablesMatchTheSchemaAndTheDeclaredRanges) {
  const std::map<std::string, std::string> doc = documented_keys();
  const std::vector<std::string> keys = config_keys();
  for (const std::string& k : keys) EXPECT_EQ(doc.count(k), 1u) << k << " is not in docs/config.md's key tables";
  for (const auto& [k, valid] : doc)
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << "docs/config.md documents " << k << ", not a key";

  SimulationConfig fd;
  fd.discretization.method = SpatialMethod::FiniteDifference;
  int checked = 0;
  for (const SimulationConfig& c : {SimulationConfig{}, fd}) {
    for (const auto& [r, value] : config_ranges(c)) {
      const std::string key = r.name();
      EXPECT_TRUE(r.contains(value)) << key << ": the default " << value << " is outside its declared range";
      const auto it = doc.find(key);
      ASSERT_NE(it, doc.end()) << key;
      std::string valid = it->second;
      // the other filter channels' rows say "as theta"
      if (valid.find("as theta") != std::string::npos) {
        const std::size_t b = std::string("sensors.filter.").size(), e = key.find('.', b);
        valid = doc.at("sensors.filter.theta" + key.substr(e));
      }
      const std::vector<double> nums = numbers_in(valid);
      auto has = [&](double x) { return std::find(nums.begin(), nums.end(), x) != nums.end(); };
      const std::string lo = shortest_number(r.lo), hi = shortest_number(r.hi);
      if (r.has_lo()) {
        EXPECT_TRUE(has(r.lo)) << key << ": lower bound " << lo << " not in '" << valid << "'";
      }
      if (r.has_hi()) {
        EXPECT_TRUE(has(r.hi)) << key << ": upper bound " << hi << " not in '" << valid << "'";
      }
      if (r.has_lo() != r.has_hi()) {
        EXPECT_NE(valid.find(range_text(r)), std::string::npos) << key << ": '" << range_text(r) << "' not in '" << valid << "'";
      } else if (!r.has_lo()) {
        EXPECT_NE(valid.find("finite"), std::string::npos) << key << ": 'finite' not in '" << valid << "'";
      } else {
        // an interval in the cell ("[0, 1]", "(0, 1]") has the range's brackets; "0..24" is closed
        const std::size_t at = valid.find(lo + ", " + hi);
        if (at != std::string::npos && at > 0 && (valid[at - 1] == '[' || valid[at - 1] == '(')) {
          EXPECT_EQ(valid[at - 1], r.lo_open ? '(' : '[') << key << ": '" << valid << "' vs " << range_text(r);
          EXPECT_EQ(valid[at + lo.size() + 2 + hi.size()], r.hi_open ? ')' : ']') << key << ": '" << valid << "' vs " << range_text(r);
        }
        if (valid.find(lo + ".." + hi) != std::string::npos) {
          EXPECT_TRUE(!r.lo_open && !r.hi_open) << key << ": '" << valid << "' is closed, the range is " << range_text(r);
        }
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

namespace {
// validate_mpoc_settings' message ("" when the settings are valid)
std::string mpoc_settings_error(const MpocSettings& s) {
  try {
    validate_mpoc_settings(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// A declared range is checked by the block that owns the key as well as by the validator: the
// same range, the same message (the validator's with the file position in front).
TEST(ConfigDocs, BlockAndValidatorReportTheSameDeclaredRange) {
  MpocSettings s;
  s.adaptation.lower = 1.5;
  const std::string block = mpoc_settings_error(s);
  EXPECT_EQ(block, "controller.mpoc.adaptation.lower must be in (0, 1] (a fraction of the nominal value) (got 1.5, not <= 1)");
  const ConfigError e = expect_error("controller:\n  mpoc:\n    adaptation:\n      lower: 1.5\n");
  EXPECT_EQ(std::string(e.what()),
            "cfg.yaml:4:14: controller.mpoc.adaptation.lower: must be in (0, 1] (a fraction of the nominal value) (got 1.5, not <= 1)");
}

// A rule between two keys (visit_mpoc_rules) is one predicate for the block and the validator too.
TEST(ConfigDocs, BlockAndValidatorReportTheSameRuleBetweenKeys) {
  MpocSettings s;
  s.reach_min2 = 20;
  s.reach_max2 = 15;
  const std::string block = mpoc_settings_error(s);
  EXPECT_EQ(block, "controller.mpoc.reach_max2 must be 0 (unbounded) or >= reach_min2 (got 15)");
  const ConfigError e = expect_error("controller:\n  mpoc:\n    reach_min2: 20\n    reach_max2: 15\n");
  EXPECT_NE(std::string(e.what()).find("controller.mpoc.reach_max2: must be 0 (unbounded) or >= reach_min2 (got 15)"),
            std::string::npos)
      << e.what();
  s.reach_max2 = 20;  // equal to the floor, and 0, are allowed
  EXPECT_EQ(mpoc_settings_error(s), "");
  s.reach_max2 = 0;
  EXPECT_EQ(mpoc_settings_error(s), "");
}
