// flexarm-sim serve-arm CONFIG [--port P] [--samples N] [--command-timeout S] [--set key=value]...
// The simulated arm of a configuration served over UDP on 127.0.0.1 (loop/udp_arm.hpp,
// docs/embedding.md "The arm interface"): flexarm-rt --arm udp://127.0.0.1:P runs its controller
// against it. Prints "listening on udp://127.0.0.1:PORT" once bound (--port 0: an ephemeral port)
// and a report at the end.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "flexarm/io/config_loader.hpp"
#include "flexarm/loop/arm_server.hpp"

namespace {

struct ServeArmOptions {
  std::string config;
  std::vector<std::string> overrides;
  flexarm::ArmServerSettings server;
};
ServeArmOptions g_serve;

}  // namespace

CLI::App* add_serve_arm_subcommand(CLI::App& app) {
  CLI::App* c = app.add_subcommand(
      "serve-arm", "Play the simulated arm of a configuration for a control loop in another process, over UDP on 127.0.0.1");
  c->add_option("config", g_serve.config, "YAML configuration file (sampled loop, free hub)")->required();
  c->add_option("--port", g_serve.server.port, "UDP port on 127.0.0.1 (0: an ephemeral one, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  c->add_option("--samples", g_serve.server.samples, "stop after this many samples (0: when the loop stops sending)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  c->add_option("--command-timeout", g_serve.server.command_timeout,
                "how long each sample waits for its command [s] (a missing one: the last command is held)")
      ->check(CLI::Range(1e-6, 60.0))
      ->capture_default_str();
  c->add_option("--start-timeout", g_serve.server.start_timeout, "how long to wait for the loop's hello [s]")
      ->check(CLI::Range(1e-3, 3600.0))
      ->capture_default_str();
  c->add_option("--set", g_serve.overrides, "override a configuration key: --set key=value (repeatable)")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  c->footer("Exit codes: 0 ok, 1 command line error, 2 configuration error, 3 run-time error (socket, no hello, plant).");
  return c;
}

int cmd_serve_arm() {
  const flexarm::SimulationConfig cfg = flexarm::load_config(g_serve.config, g_serve.overrides);
  const flexarm::ArmServerReport r = flexarm::serve_arm(cfg, g_serve.server, [](int port) {
    std::printf("flexarm-sim serve-arm: listening on udp://127.0.0.1:%d\n", port);
    std::fflush(stdout);
  });
  std::printf("flexarm-sim serve-arm: %ld samples, %ld commands, %ld missing (last command held), %ld stale, %ld malformed\n",
              r.samples, r.commands, r.missing, r.stale, r.malformed);
  return 0;
}
