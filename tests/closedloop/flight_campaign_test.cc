// The flight campaign through the programs (gcs/client/flight_campaign.h): kestrel-sim + kestreld
// in lockstep per experiment, missions over DDS, every flight recorded, tables from the logs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "gcs/client/flight_campaign.h"

namespace kestrel::gcs {
namespace {

namespace fs = std::filesystem;

FlightCampaignOptions quick_options(const std::string& out) {
  FlightCampaignOptions o;
  o.root_dir = KESTREL_SOURCE_DIR;
  o.bin_dir = KESTREL_BIN_DIR;
  o.out_dir = out;
  o.quick = true;
  o.odometry = "sim-truth";  // the campaign's machinery (the full stack: kestrel demo --quick, ~4 min)
  o.seed = 3;
  o.jobs = 2;
  return o;
}

std::string temp_dir(const std::string& name) {
  const std::string d = (fs::temp_directory_path() / ("kestrel_" + name + "_" + std::to_string(getpid()))).string();
  fs::remove_all(d);
  return d;
}

// GIVEN the quick campaign (every task x condition and the square, shortened), seed 3
// WHEN it is flown, then two of its flights are flown again with the same seed
// THEN the JSON has the documented shape ({"control": {TASK: {COND: {AXIS: rms}}}, "estimation":
//      ..., "drift_percent": v}) with a finite position figure in every cell, every flight left a
//      log, and the repeated flights give exactly the same figures
TEST(FlightCampaign, QuickCampaignHasTheDocumentedShapeAndIsReproducible) {
  const std::string out = temp_dir("campaign");
  const FlightCampaignResult r = run_flight_campaign(quick_options(out), nullptr);
  for (const ExperimentResult& e : r.experiments) EXPECT_EQ(e.error, "") << e.name;
  ASSERT_TRUE(r.ok());
  const nlohmann::json j = to_json(r);
  std::printf("%s", format_flight_campaign(r).c_str());
  ASSERT_TRUE(j.contains("control") && j.contains("estimation") && j.contains("drift_percent"));
  EXPECT_TRUE(j["drift_percent"].is_number());
  EXPECT_EQ(j["odometry"], "sim-truth");
  for (const char* table : {"control", "estimation"}) {
    EXPECT_EQ(j[table].size(), 3u) << table;
    for (const char* task : {"hover", "step", "trajectory"}) {
      EXPECT_EQ(j[table][task].size(), 3u) << table << "/" << task;
      for (const char* cond : {"indoor", "indoor_wind", "outdoor"}) {
        const nlohmann::json& c = j[table][task][cond];
        EXPECT_EQ(c.size(), 7u) << table << "/" << task << "/" << cond;
        for (const char* axis : {"pose", "x", "y", "z", "yaw"}) {
          EXPECT_TRUE(c[axis].is_number()) << table << "/" << task << "/" << cond << "/" << axis;
        }
        for (const char* axis : {"roll", "pitch"}) EXPECT_TRUE(c.contains(axis));
      }
    }
  }
  for (const ExperimentResult& e : r.experiments) EXPECT_TRUE(fs::exists(e.log)) << e.log;
  // The calm hover on ground truth, through the whole stack.
  EXPECT_LE(j["control"]["hover"]["indoor"]["pose"].get<double>(), 0.01);

  FlightCampaignOptions again = quick_options(temp_dir("campaign_again"));
  again.only = {"hover/indoor_wind", "trajectory/indoor_wind"};
  const FlightCampaignResult r2 = run_flight_campaign(again, nullptr);
  ASSERT_TRUE(r2.ok());
  const nlohmann::json j2 = to_json(r2);
  for (const char* table : {"control", "estimation"}) {
    for (const char* cond : {"indoor_wind"}) {
      EXPECT_EQ(j2[table]["hover"][cond].dump(), j[table]["hover"][cond].dump()) << table;
      EXPECT_EQ(j2[table]["trajectory"][cond].dump(), j[table]["trajectory"][cond].dump()) << table;
    }
  }
  fs::remove_all(out);
  fs::remove_all(again.out_dir);
}

// GIVEN the fan (indoor_wind) hover flown through the programs in lockstep
// WHEN the disturbance observer's force (control/external_wrench) and the simulator's aerodynamic
//      force (sim/air_force) are averaged over the hover window of the recorded log
// THEN the observer's mean horizontal force is within 10 % of the simulated one
TEST(FlightCampaign, ObserverForceSettlesWithinTenPercentOfTheFanForce) {
  FlightCampaignOptions o = quick_options(temp_dir("observer"));
  o.only = {"hover/indoor_wind"};
  const FlightCampaignResult r = run_flight_campaign(o, nullptr);
  ASSERT_TRUE(r.ok()) << (r.experiments.empty() ? "" : r.experiments.front().error);
  const ExperimentResult& e = r.experiments.front();
  std::printf("fan hover: observer %.3f N, simulated %.3f N over %.1f s\n", e.air_force_observer_N,
              e.air_force_true_N, e.window_s);
  ASSERT_TRUE(std::isfinite(e.air_force_true_N) && std::isfinite(e.air_force_observer_N));
  EXPECT_GT(e.air_force_true_N, 1.0);  // the fan blows
  EXPECT_NEAR(e.air_force_observer_N, e.air_force_true_N, 0.1 * e.air_force_true_N);
  fs::remove_all(o.out_dir);
}

}  // namespace
}  // namespace kestrel::gcs
