// Scenario files: the shipped files load, default.yaml lists the built-in defaults, the effective
// configuration round-trips, and every kind of mistake is reported with file, line and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sim/vehicle/scenario.h"

namespace kestrel::sim {
namespace {

const std::string kScenarioDir = std::string(KESTREL_SOURCE_DIR) + "/sim/scenarios/";

std::string write_temp(const std::string& name, const std::string& text) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "kestrel-scenario-test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& path) {
  try {
    load_scenario(path);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

// A full file: the built-in defaults as YAML.
std::string full_yaml() { return Scenario{}.to_yaml(); }

// Replaces the first occurrence of `from` in `text`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

int line_of(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

TEST(Scenario, ShippedFilesLoad) {
  for (const char* name : {"default", "hover_indoor", "fan_indoor", "outdoor_wind"}) {
    const Scenario s = load_scenario(kScenarioDir + name + ".yaml");
    EXPECT_EQ(s.name, name);
  }
  EXPECT_EQ(load_scenario(kScenarioDir + "fan_indoor.yaml").wind.preset, "fan");
  EXPECT_TRUE(load_scenario(kScenarioDir + "fan_indoor.yaml").wind.fan_enabled);
  EXPECT_EQ(load_scenario(kScenarioDir + "outdoor_wind.yaml").wind.mean_w_mps.x(), 5.5);
  EXPECT_TRUE(load_scenario(kScenarioDir + "outdoor_wind.yaml").n1.gps_available);
  EXPECT_EQ(load_scenario(kScenarioDir + "hover_indoor.yaml").seed, 11u);
}

TEST(Scenario, DefaultFileIsTheBuiltInDefault) {
  Scenario file = load_scenario(kScenarioDir + "default.yaml");
  file.source_file.clear();
  EXPECT_EQ(file.to_yaml(), Scenario{}.to_yaml());
}

TEST(Scenario, EffectiveConfigurationRoundTrips) {
  const Scenario a = load_scenario(kScenarioDir + "outdoor_wind.yaml");
  const Scenario b = load_scenario(write_temp("roundtrip.yaml", a.to_yaml()));
  EXPECT_EQ(a.to_yaml(), b.to_yaml());
}

// GIVEN a scenario whose texts hold a backslash and a double quote (a scripted mission's path;
//       found by fuzz_scenario: the writer did not escape them, so its output did not load)
// WHEN it is written and loaded again
// THEN it loads, with the same texts
TEST(Scenario, TextsWithBackslashesAndQuotesRoundTrip) {
  const Scenario a = load_scenario_text(
      "extends: default.yaml\nname: \"a \\\"b\\\" c\"\nmotion:\n  mode: scripted\n"
      "  mission: ../../missions/ex\\mple\\..s/hover.yaml\n",
      kScenarioDir + "mem.yaml");
  EXPECT_EQ(a.name, "a \"b\" c");
  EXPECT_NE(a.motion.mission.find("ex\\mple\\..s/hover.yaml"), std::string::npos) << a.motion.mission;
  const Scenario b = load_scenario_text(a.to_yaml(), kScenarioDir + "again.yaml");
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.motion.mission, a.motion.mission);
  EXPECT_EQ(b.to_yaml(), a.to_yaml());
}

// Checks "FILE:LINE:COLUMN: KEY: ...DETAIL..." (common/config's format).
void expect_error(const std::string& path, int line, const std::string& key, const std::string& detail) {
  const std::string e = error_of(path);
  EXPECT_EQ(e.rfind(path + ":" + std::to_string(line) + ":", 0), 0u) << e;
  EXPECT_NE(e.find(": " + key + ": "), std::string::npos) << e;
  EXPECT_NE(e.find(detail), std::string::npos) << e;
}

TEST(Scenario, UnknownKeyNamesFileLineAndKey) {
  // A misspelt key is reported as unknown (not as the missing key it should have been).
  const std::string text = replaced(full_yaml(), "  mass_kg: 3.62", "  mass: 3.62");
  const std::string path = write_temp("unknown.yaml", text);
  expect_error(path, line_of(text, "  mass:"), "vehicle.mass", "unknown key");
}

TEST(Scenario, MissingKeyNamesFileLineAndKey) {
  const std::string text = replaced(full_yaml(), "    damping: 0.62\n", "");
  const std::string path = write_temp("missing.yaml", text);
  expect_error(path, line_of(text, "  attitude:"), "vehicle.attitude.damping", "missing key");
  const std::string no_section = write_temp("missing2.yaml", full_yaml().substr(0, full_yaml().find("wind:")));
  expect_error(no_section, 1, "wind", "missing key");
}

TEST(Scenario, WrongTypeNamesFileLineAndKey) {
  std::string text = replaced(full_yaml(), "  mass_kg: 3.62", "  mass_kg: heavy");
  std::string path = write_temp("type.yaml", text);
  expect_error(path, line_of(text, "mass_kg"), "vehicle.mass_kg", "expected a number, got 'heavy'");
  text = replaced(full_yaml(), "    enabled: true", "    enabled: 3");
  path = write_temp("type2.yaml", text);
  expect_error(path, line_of(text, "enabled: 3"), "quirks.auto_trim.enabled", "expected true or false");
  text = replaced(full_yaml(), "  position_w_m: [0.0, 0.0, 0.0]", "  position_w_m: [0.0, 0.0]");
  path = write_temp("type3.yaml", text);
  expect_error(path, line_of(text, "  position_w_m: [0.0, 0.0]"), "initial.position_w_m", "3");
  text = replaced(full_yaml(), "mode_switch: F", "mode_switch: X");
  path = write_temp("type4.yaml", text);
  expect_error(path, line_of(text, "mode_switch"), "n1.mode_switch", "'X' is not one of: F");
}

TEST(Scenario, OutOfRangeNamesFileLineAndKey) {
  std::string text = replaced(full_yaml(), "  mass_kg: 3.62", "  mass_kg: 100");
  std::string path = write_temp("range.yaml", text);
  expect_error(path, line_of(text, "mass_kg"), "vehicle.mass_kg", "100 is out of range [0.3, 30");
  text = replaced(full_yaml(), "gust_std_mps: [0.05, 0.05, 0.02]", "gust_std_mps: [0.05, -1, 0.02]");
  path = write_temp("range2.yaml", text);
  expect_error(path, line_of(text, "gust_std_mps"), "wind.gust_std_mps[1]", "-1 is out of range");
}

TEST(Scenario, ExtendsOverlaysOnlyTheKeysGiven) {
  const std::string base = write_temp("base.yaml", full_yaml());
  const std::string path = write_temp("overlay.yaml",
                                      "extends: base.yaml\nname: heavy\nvehicle:\n  mass_kg: 4.0\n"
                                      "wind:\n  preset: outdoor\n  gust_std_mps: [2.0, 2.0, 0.5]\n");
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.name, "heavy");
  EXPECT_EQ(s.vehicle.mass_kg, 4.0);
  EXPECT_EQ(s.vehicle.attitude_damping, 0.62);
  EXPECT_EQ(s.wind.mean_w_mps.x(), 5.5);  // from the preset
  EXPECT_EQ(s.wind.gust_std_mps.x(), 2.0);  // overridden
  (void)base;
  // An overlay's mistakes are still reported where they are.
  const std::string bad = write_temp("overlay_bad.yaml", "extends: base.yaml\nvehicle:\n  mas_kg: 4.0\n");
  expect_error(bad, 3, "vehicle.mas_kg", "unknown key");
  const std::string bad_wind = write_temp("overlay_wind.yaml", "extends: base.yaml\nwind:\n  preset: storm\n");
  expect_error(bad_wind, 3, "wind.preset", "unknown preset 'storm' (none, calm, fan, outdoor or custom)");
}

TEST(Scenario, TextLoadsLikeAFile) {
  // load_scenario_text (the fuzz target's entry point): the pseudo path names the text in messages
  // and is the folder `extends` is resolved from.
  const Scenario s = load_scenario_text("extends: default.yaml\nname: from_text\n",
                                        kScenarioDir + "text.yaml");
  EXPECT_EQ(s.name, "from_text");
  EXPECT_EQ(s.vehicle.mass_kg, load_scenario(kScenarioDir + "default.yaml").vehicle.mass_kg);
  try {
    load_scenario_text("name: x\nvehicle:\n  mas_kg: 4.0\n", "mem.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("mem.yaml:3:", 0), 0u) << e.what();
  }
}

TEST(Scenario, CrossFieldRulesAreChecked) {
  const std::string text = replaced(full_yaml(), "max_thrust_N: 72.0", "max_thrust_N: 30.0");
  const std::string path = write_temp("weak.yaml", text);
  EXPECT_NE(error_of(path).find("max_thrust_N is below the hover thrust"), std::string::npos);
  EXPECT_NE(error_of("/nonexistent/x.yaml").find("/nonexistent/x.yaml"), std::string::npos);
  EXPECT_NE(error_of("/nonexistent/x.yaml").find("cannot open"), std::string::npos);
  const std::string syntax = write_temp("syntax.yaml", "name: [unclosed\n");
  EXPECT_EQ(error_of(syntax).rfind(syntax + ":", 0), 0u) << error_of(syntax);
}

}  // namespace
}  // namespace kestrel::sim
