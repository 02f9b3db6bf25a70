// Fuzz target: the YAML configuration loader (load_config_string + validation).
// Properties: any input either loads or throws ConfigError (nothing else escapes, no crash, no
// hang); a loaded config round-trips through dump_config bit-identically (what
// `flexarm-sim validate` prints reads back to the same configuration).
#include <cstdint>
#include <string>

#include "flexarm/io/config_loader.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  flexarm::SimulationConfig cfg;
  try {
    cfg = flexarm::load_config_string(text, {}, "fuzz.yaml");
  } catch (const flexarm::ConfigError&) {
    return 0;  // the expected outcome for nearly every input
  }
  const std::string dumped = flexarm::dump_config(cfg);
  std::string again;
  try {
    again = flexarm::dump_config(flexarm::load_config_string(dumped, {}, "dump.yaml"));
  } catch (const flexarm::ConfigError& e) {
    flexarm_fuzz::property_failed(e.what());
  }
  if (again != dumped) flexarm_fuzz::property_failed("dump_config does not round-trip");
  return 0;
}
