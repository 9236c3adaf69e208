// Whether a calibration is current (daemon/calibration/calibration_age.h), and what kestreld's
// pre-arm check and `kestrel preflight` make of it.
#include <gtest/gtest.h>

#include "daemon/calibration/calibration_age.h"
#include "gcs/client/preflight.h"

namespace kestrel::calibration {
namespace {

constexpr int64_t kDec11 = 1796947200;  // 2026-12-11T00:00:00Z

flight::ActuatorCalibration written(const std::string& date) {
  flight::ActuatorCalibration c;
  c.source = "/cal/m100.yaml";
  c.version = 2;
  c.date = date;
  c.procedure = "trim (kestrel calib trim)";
  return c;
}

TEST(CalibrationAge, DatesAndAgesFromTheProceduresDate) {
  EXPECT_EQ(parse_utc_date("2026-12-11T00:00:00Z"), kDec11);
  EXPECT_EQ(parse_utc_date("yesterday"), -1);
  EXPECT_NEAR(actuator_calibration_age_days(written("2026-12-01T00:00:00Z"), 0, kDec11), 10.0, 1e-9);
  flight::ActuatorCalibration shipped;
  EXPECT_NEAR(actuator_calibration_age_days(shipped, kDec11 - 86400, kDec11), 1.0, 1e-9) << "file time";
}

// GIVEN calibrations written 10 and 100 days ago, shipped values, and an identified model
// THEN only the old one, the shipped one when a procedure is required, and the old model are
//      problems, each naming what is stale and what to run
TEST(CalibrationAge, ProblemsNameWhatIsStaleAndWhatToRedo) {
  CalibrationAgeOptions o;  // 90 days
  EXPECT_TRUE(calibration_problems(written("2026-12-01T00:00:00Z"), 0, std::nullopt, kDec11, o).empty());
  const auto old = calibration_problems(written("2026-09-02T00:00:00Z"), 0, std::nullopt, kDec11, o);
  ASSERT_EQ(old.size(), 1u);
  EXPECT_NE(old[0].find("/cal/m100.yaml is 100.0 days old (written 2026-09-02T00:00:00Z by trim"), std::string::npos)
      << old[0];
  EXPECT_NE(old[0].find("> 90.0 days: redo kestrel calib trim"), std::string::npos) << old[0];
  flight::ActuatorCalibration shipped;
  shipped.source = "config/calibration/m100_sim.yaml";
  EXPECT_TRUE(calibration_problems(shipped, 0, std::nullopt, kDec11, o).empty())
      << "shipped values have no date: no age";
  o.require_procedure = true;
  const auto s = calibration_problems(shipped, 0, std::nullopt, kDec11, o);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NE(s[0].find("never written by a procedure"), std::string::npos) << s[0];
  const auto p = calibration_problems(written("2026-12-01T00:00:00Z"), 0, kDec11 - 120 * 86400, kDec11, o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("identified vehicle model is 120.0 days old"), std::string::npos) << p[0];
  o.max_age_days = 0.0;  // no limit
  EXPECT_TRUE(calibration_problems(written("2020-01-01T00:00:00Z"), 0, 0, kDec11, o).empty());
}

// `kestrel preflight` groups kestreld's pre-arm failures.
TEST(CalibrationAge, PreflightGroupsThePrearmFailures) {
  const auto checks = gcs::preflight_checks(
      "battery 20 % < 40 %; stale calibration: actuator calibration x.yaml is 100.0 days old; "
      "estimator: not initialised; no N1 telemetry; no actuator calibration loaded (kestreld --calibration)");
  ASSERT_EQ(checks.size(), 5u);
  EXPECT_EQ(checks[0].category, "battery");
  EXPECT_EQ(checks[1].category, "calibration");
  EXPECT_EQ(checks[1].reason, "stale calibration: actuator calibration x.yaml is 100.0 days old");
  EXPECT_EQ(checks[2].category, "estimator");
  EXPECT_EQ(checks[3].category, "autopilot");
  EXPECT_EQ(checks[4].category, "calibration");
  EXPECT_TRUE(gcs::preflight_checks("").empty());
}

// The daemon's own categories win over the words of the reasons (a failsafe whose reason says
// "battery" stays a failsafe); lists that do not pair up fall back to the words.
TEST(CalibrationAge, PreflightTakesTheDaemonsCategories) {
  const std::string prearm = "battery_critical: battery 8 % < 10 %; no N1 telemetry";
  const auto checks = gcs::preflight_checks(prearm, "failsafe; autopilot");
  ASSERT_EQ(checks.size(), 2u);
  EXPECT_EQ(checks[0].category, "failsafe");
  EXPECT_EQ(checks[0].reason, "battery_critical: battery 8 % < 10 %");
  EXPECT_EQ(checks[1].category, "autopilot");
  const auto unpaired = gcs::preflight_checks(prearm, "failsafe");
  ASSERT_EQ(unpaired.size(), 2u);
  EXPECT_EQ(unpaired[1].category, "autopilot");
}

}  // namespace
}  // namespace kestrel::calibration
