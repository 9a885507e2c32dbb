// Fuzz target: the scenario parser (config::parse_scenario) on any bytes as YAML text. Expected
// outcomes: a scenario, or ConfigError (bad input, exit 2). Anything else is a finding. A scenario
// that parses must round-trip: its resolved configuration (to_yaml) parses again, and gives the
// same resolved configuration, byte for byte.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "config/scenario.hpp"
#include "fuzz_check.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rins::fuzz::check;
  const std::string text(reinterpret_cast<const char*>(data), size);
  rins::config::Scenario s;
  try {
    s = rins::config::parse_scenario(text, "fuzz.yaml");
  } catch (const rins::config::ConfigError&) {
    return 0;  // bad input, reported with the file and the key
  }
  const std::string resolved = rins::config::to_yaml(s);
  rins::config::Scenario back;
  try {
    back = rins::config::parse_scenario(resolved, "resolved.yaml");
  } catch (const rins::config::ConfigError& e) {
    std::fprintf(stderr, "rins fuzz: the resolved configuration does not parse: %s\n--- resolved:\n%s\n", e.what(),
                 resolved.c_str());
    check(false, "to_yaml(parse_scenario(x)) is not a valid scenario");
  }
  const std::string again = rins::config::to_yaml(back);
  if (again != resolved)
    std::fprintf(stderr, "rins fuzz: round trip differs\n--- first:\n%s\n--- second:\n%s\n", resolved.c_str(),
                 again.c_str());
  check(again == resolved, "to_yaml(parse_scenario(to_yaml(s))) != to_yaml(s)");
  return 0;
}
