// `kestrel calib show` (gcs/calib_cli/show_cli.h): the values in use, their origin and history, and
// when the calibration is stale (never written by a procedure, or older than the limit).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/flight/actuator_calibration.h"
#include "gcs/calib_cli/show_cli.h"

namespace kestrel::gcs {
namespace {

namespace fs = std::filesystem;

TEST(CalibShow, ReportsOriginHistoryAndStaleness) {
  const fs::path dir = fs::temp_directory_path() / ("kestrel_calib_show_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const flight::ActuatorCalibration v0 =
      flight::load_actuator_calibration(std::string(KESTREL_SOURCE_DIR) + "/config/calibration/m100_sim.yaml");
  flight::ActuatorCalibration next = v0;
  next.trim_roll_deg = -1.25;
  const std::string path = (dir / "m100.yaml").string();
  {
    std::ofstream f(path);
    f << flight::versioned_calibration_text(v0, next, "trim (kestrel calib trim)", "2026-12-01T00:00:00Z");
  }
  CalibShowArgs a;
  a.calibration = path;
  const int64_t dec_11 = 1796947200;  // 2026-12-11T00:00:00Z
  nlohmann::json j = calibration_report(a, dec_11);
  EXPECT_EQ(j["current"]["version"], 1);
  EXPECT_EQ(j["current"]["trim_roll_deg"], -1.25);
  EXPECT_EQ(j["current"]["procedure"], "trim (kestrel calib trim)");
  ASSERT_EQ(j["history"].size(), 1u);
  EXPECT_EQ(j["history"][0]["trim_roll_deg"], v0.trim_roll_deg);
  EXPECT_NEAR(j["age_days"].get<double>(), 10.0, 1e-9);
  EXPECT_FALSE(j["stale"].get<bool>()) << j.dump(2);
  a.max_age_days = 5;
  j = calibration_report(a, dec_11);
  EXPECT_TRUE(j["stale"].get<bool>());
  EXPECT_NE(j["advice"][0].get<std::string>().find("10.0 days old"), std::string::npos) << j.dump(2);
  EXPECT_NE(j["advice"][0].get<std::string>().find("> 5.0 days: redo kestrel calib trim"), std::string::npos) << j.dump(2);
  // The shipped file was never written by a procedure.
  a.calibration = std::string(KESTREL_SOURCE_DIR) + "/config/calibration/m100_sim.yaml";
  a.max_age_days = 1e6;
  EXPECT_TRUE(calibration_report(a, dec_11)["stale"].get<bool>());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace kestrel::gcs
