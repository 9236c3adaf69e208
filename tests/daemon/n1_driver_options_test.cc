// N1 driver options: the shipped file loads, and bad files give errors naming file, line and key.
#include "daemon/n1_driver/n1_driver_options.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace kestrel::daemon {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    parse_n1_driver_options(yaml, "test.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// Replaces the line starting with `key:` in the defaults' YAML.
std::string with_line(const std::string& key, const std::string& replacement) {
  std::string yaml = N1DriverOptions{}.to_yaml();
  const size_t at = yaml.find(key + ":");
  EXPECT_NE(at, std::string::npos) << key;
  const size_t end = yaml.find('\n', at);
  return yaml.substr(0, at) + replacement + yaml.substr(end);
}

TEST(N1DriverOptions, DefaultsAreValidAndRoundTrip) {
  N1DriverOptions defaults;
  EXPECT_NO_THROW(defaults.validate());
  const N1DriverOptions back = parse_n1_driver_options(defaults.to_yaml(), "defaults");
  EXPECT_EQ(back.to_yaml(), defaults.to_yaml());
}

TEST(N1DriverOptions, ShippedConfigHasTheFlownValues) {
  const N1DriverOptions o = load_n1_driver_options(std::string(KESTREL_SOURCE_DIR) + "/config/n1_driver.yaml");
  EXPECT_EQ(o.app_id, 1040678u);
  EXPECT_EQ(o.app_key_hex, "a41335b074411eb3408029cd0955324df2d3b84e5c0d80ed8344ae5c34e05cb2");
  EXPECT_FALSE(o.encryption);
  EXPECT_DOUBLE_EQ(o.thrust_offset_pct, 8.945);
  EXPECT_DOUBLE_EQ(o.thrust_gain_pct_per_N, 0.7389);
  EXPECT_DOUBLE_EQ(o.max_tilt_deg, 30.0);
  EXPECT_DOUBLE_EQ(o.setpoint_rate_hz, 50.0);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(o.broadcast_frequency_codes[i], 3) << i;
  EXPECT_EQ(o.authority_timeout_ns, 500'000'000);
  EXPECT_EQ(o.setpoint_stale_ns, 100'000'000);
  EXPECT_EQ(o.link_loss_timeout_ns, 500'000'000);
  EXPECT_EQ(o.authority_sends, 2);
}

TEST(N1DriverOptions, UnknownKeyNamesFileLineAndKey) {
  const std::string yaml = N1DriverOptions{}.to_yaml() + "bogus_key: 3\n";
  const int line = static_cast<int>(std::count(yaml.begin(), yaml.end(), '\n'));
  const std::string err = error_of(yaml);
  EXPECT_NE(err.find("test.yaml:" + std::to_string(line)), std::string::npos) << err;
  EXPECT_NE(err.find("bogus_key"), std::string::npos) << err;
  EXPECT_NE(err.find("unknown"), std::string::npos) << err;
}

TEST(N1DriverOptions, MissingKeyIsNamed) {
  std::string yaml = N1DriverOptions{}.to_yaml();
  const size_t at = yaml.find("setpoint_rate_hz:");
  yaml.erase(at, yaml.find('\n', at) - at + 1);
  const std::string err = error_of(yaml);
  EXPECT_NE(err.find("setpoint_rate_hz"), std::string::npos) << err;
  EXPECT_NE(err.find("missing"), std::string::npos) << err;
}

TEST(N1DriverOptions, WrongTypeNamesLineAndKey) {
  const std::string err = error_of(with_line("max_tilt_deg", "max_tilt_deg: steep"));
  EXPECT_NE(err.find("max_tilt_deg"), std::string::npos) << err;
  EXPECT_NE(err.find("expected a number"), std::string::npos) << err;
  EXPECT_NE(err.find("test.yaml:"), std::string::npos) << err;
}

TEST(N1DriverOptions, OutOfRangeNamesKey) {
  const std::string yaml = with_line("max_tilt_deg", "max_tilt_deg: 45");
  const int line = 1 + static_cast<int>(std::count(yaml.begin(), yaml.begin() + yaml.find("max_tilt_deg:"), '\n'));
  std::string err = error_of(yaml);
  EXPECT_NE(err.find("test.yaml:" + std::to_string(line) + ":1: max_tilt_deg"), std::string::npos) << err;
  EXPECT_NE(err.find("(0, 30]"), std::string::npos) << err;
  err = error_of(with_line("app_key_hex", "app_key_hex: \"abc\""));
  EXPECT_NE(err.find("app_key_hex"), std::string::npos) << err;
  err = error_of(with_line("version_timeout_s", "version_timeout_s: 0.001"));
  EXPECT_NE(err.find("version_timeout_s"), std::string::npos) << err;
  err = error_of(with_line("broadcast_frequency_codes", "broadcast_frequency_codes: [3, 3]"));
  EXPECT_NE(err.find("16 codes"), std::string::npos) << err;
  err = error_of(with_line("broadcast_frequency_codes", "broadcast_frequency_codes: [3, 3, 9, 3, 3, 3, 3, 3, 3, 3, 3, 3, 0, 0, 0, 0]"));
  EXPECT_NE(err.find("broadcast_frequency_codes"), std::string::npos) << err;
}

TEST(N1DriverOptions, MissingFileIsNamed) {
  try {
    load_n1_driver_options("/nonexistent/n1.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/n1.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace kestrel::daemon
