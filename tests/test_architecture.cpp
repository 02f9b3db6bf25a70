// docs/architecture.md, "How to add ...": the page lists where a controller is wired. This test
// keeps that list honest: every repository path the section names exists, the words
// controller.type accepts are exactly the controllers below, and each of them goes through every
// listed step (config word -> SimulationConfig -> realtime_settings() -> RealTimePath's
// alternative, its controller.<word>.* keys, a docs page, a real-time allocation test). A
// controller added without one of the steps, or a step the page no longer matches, fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/assembly.hpp"
#include "flexarm/operators/chebyshev_operator.hpp"
#include "test_support.hpp"

using namespace flexarm;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = FLEXARM_SOURCE_DIR;

std::string how_to_add_section() {
  const std::string page = test_support::read_file(kRoot / "docs" / "architecture.md");
  const auto a = page.find("## How to add");
  const auto b = page.find("\n## ", a + 1);
  return a == std::string::npos ? std::string() : page.substr(a, b - a);
}

// the words of controller.type, from the loader's own message for a bad word
std::set<std::string> controller_words() {
  std::set<std::string> words;
  try {
    (void)load_config_string("controller: {type: not_a_controller}");
  } catch (const std::exception& e) {
    const std::string m = e.what();
    const std::regex quoted("'([a-z_]+)'");
    for (auto it = std::sregex_iterator(m.begin(), m.end(), quoted); it != std::sregex_iterator(); ++it)
      if ((*it)[1] != "not_a_controller") words.insert((*it)[1]);
  }
  return words;
}

struct ControllerRow {
  const char* word;      // controller.type
  ControllerKind kind;   // loop/block_kind.hpp
  const char* doc;       // its docs page
  const char* rt_test;   // what names it in tests/realtime (its allocation test)
  bool has_keys;         // controller.<word>.* settings
};

const ControllerRow kControllers[] = {
    {"none", ControllerKind::None, "docs/config.md", "ControllerKind::None", false},
    {"pds", ControllerKind::Pds, "docs/pds-sampling.md", "ControllerKind::Pds", true},
    {"mpoc", ControllerKind::Mpoc, "docs/mpoc.md", "MpocController", true},
    {"lqg", ControllerKind::Lqg, "docs/lqg.md", "LqgController", true},
};

template <int N>
bool active_block(const RealTimePath<N>& p, ControllerKind k) {
  switch (k) {
    case ControllerKind::None: return p.template controller_if<OpenLoopController>() != nullptr;
    case ControllerKind::Pds: return p.template controller_if<PdsController>() != nullptr;
    case ControllerKind::Mpoc: return p.template controller_if<MpocController<double, N>>() != nullptr;
    case ControllerKind::Lqg: return p.template controller_if<LqgController<double, N>>() != nullptr;
    case ControllerKind::External: return false;
  }
  return false;
}

}  // namespace

TEST(Architecture, HowToAddNamesOnlyFilesThatExist) {
  const std::string section = how_to_add_section();
  ASSERT_FALSE(section.empty()) << "docs/architecture.md has no '## How to add' section";
  const std::regex path_re("`((?:src|include|tests|docs|tools)/[A-Za-z0-9_./-]+)`");
  int named = 0;
  for (auto it = std::sregex_iterator(section.begin(), section.end(), path_re); it != std::sregex_iterator(); ++it) {
    const std::string p = (*it)[1];
    EXPECT_TRUE(fs::exists(kRoot / p)) << "docs/architecture.md, How to add: `" << p << "` does not exist";
    ++named;
  }
  EXPECT_GE(named, 8) << "the section should name the files of each step";
}

TEST(Architecture, EveryControllerGoesThroughTheListedSteps) {
  std::set<std::string> listed;
  for (const ControllerRow& c : kControllers) listed.insert(c.word);
  EXPECT_EQ(controller_words(), listed) << "controller.type's words and this test's table differ: a controller "
                                           "added to the schema needs its row here (docs/architecture.md)";
  const std::vector<std::string> keys = config_keys();
  std::string rt_sources;
  for (const auto& f : fs::directory_iterator(kRoot / "tests" / "realtime"))
    if (f.path().extension() == ".cpp") rt_sources += test_support::read_file(f.path());

  for (const ControllerRow& c : kControllers) {
    SCOPED_TRACE(c.word);
    // the word reaches SimulationConfig and the path's settings (the PDS sampled: by default it
    // runs inside the plant residual, and the path holds ControllerKind::External)
    const std::string pds = c.kind == ControllerKind::Pds ? ", pds: {continuous: false}" : "";
    const SimulationConfig cfg =
        load_config_string(std::string("simulation: {t_end: 0.01}\ncontroller: {type: ") + c.word + pds + "}\n");
    EXPECT_EQ(cfg.controller, c.kind);
    EXPECT_EQ(realtime_settings(cfg).controller, c.kind);
    // the path holds the block and steps it to a finite command
    const ChebyshevOperator<double, 20> op(cfg.plant.length);
    RealTimePath<20> path = make_realtime_path(cfg, op);
    EXPECT_TRUE(active_block(path, c.kind));
    const Eigen::VectorXd w = Eigen::VectorXd::Zero(op.dofs());
    const auto o = path.step(0.0, 0.0, 0.0, w, w, Reference::constant(0.1).evaluate(0.0));
    EXPECT_TRUE(std::isfinite(o.u.tau) && std::isfinite(o.u.F_b));
    // its settings keys, docs page and real-time test
    const std::string prefix = std::string("controller.") + c.word + ".";
    const bool has_keys =
        std::any_of(keys.begin(), keys.end(), [&](const std::string& k) { return k.rfind(prefix, 0) == 0; });
    EXPECT_EQ(has_keys, c.has_keys) << prefix << "*";
    EXPECT_TRUE(fs::exists(kRoot / c.doc)) << c.doc;
    EXPECT_NE(rt_sources.find(c.rt_test), std::string::npos) << "no tests/realtime file names " << c.rt_test;
  }
}
