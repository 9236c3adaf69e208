// libFuzzer target: the simulator's scenario loader (sim/vehicle/scenario.h) on text in memory.
// A scenario that loads is written out with to_yaml() and must load again. Only ScenarioError may
// come out. The pseudo path is in sim/scenarios, so `extends: default.yaml` finds the real base.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sim/vehicle/scenario.h"

using namespace kestrel::sim;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario s;
  try {
    s = load_scenario_text(text, KESTREL_SOURCE_DIR "/sim/scenarios/fuzz.yaml");
  } catch (const ScenarioError&) {
    return 0;
  }
  try {
    (void)load_scenario_text(s.to_yaml(), KESTREL_SOURCE_DIR "/sim/scenarios/again.yaml");
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "fuzz_scenario: the writer's output does not load: %s\n", e.what());
    std::abort();  // a loaded scenario must survive its own writer
  }
  return 0;
}
