// Tests of `kestrel watch` against running simulated vehicles (kestrel-sim + kestreld over a pty,
// DDS on loopback): a fleet of two is discovered without --vehicle, --vehicle narrows it, --once
// --json gives the documented fields with unpublished topics as null, the text frame shows "n/a"
// for them, and an absent vehicle times out with exit code 3.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "gcs/client/sim_runner.h"
#include "tests/support/kestrel_cli.h"

namespace kestrel::gcs {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kNsPerS = 1'000'000'000;

class WatchFleet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = fs::temp_directory_path() / ("kestrel-watch-test-" + std::to_string(getpid()));
    fs::create_directories(scratch_);
    for (int i = 0; i < 2; ++i) {
      const std::string v = "watch" + std::to_string(i) + "_" + std::to_string(getpid());
      SimOptions options;
      options.vehicle = v;
      options.bin_dir = KESTREL_BIN_DIR;
      options.log_to_files = true;
      // The second vehicle publishes odometry (the simulator's true state, issue 5's stand-in).
      if (i == 1) options.daemon_args = {"--odometry", "sim-truth"};
      options.sim_nice = i == 0 ? 10 : 0;  // kestrel-sim --nice
      auto runner = std::make_unique<SimRunner>(options);
      runner->start();
      vehicles_.push_back(v);
      runners_.push_back(std::move(runner));
    }
    dds::Participant participant;
    for (const std::string& v : vehicles_) {
      dds::Reader<msgs::AutopilotState> state(participant,
                                              dds::topic_name(v, msgs::topics::kAutopilotState),
                                              msgs::QosProfile::kSensorData);
      ASSERT_TRUE(state.take(15 * kNsPerS).has_value()) << "no autopilot/state of " << v;
    }
  }
  static void TearDownTestSuite() {
    for (auto& r : runners_) r->stop();
    runners_.clear();
    std::error_code ec;
    fs::remove_all(scratch_, ec);
  }

  static const nlohmann::json* find(const nlohmann::json& frame, const std::string& v) {
    for (const auto& x : frame.at("vehicles")) {
      if (x.at("vehicle") == v) return &x;
    }
    return nullptr;
  }

  static inline fs::path scratch_;
  static inline std::vector<std::string> vehicles_;
  static inline std::vector<std::unique_ptr<SimRunner>> runners_;
};

// The niceness of every thread of a process (/proc/PID/task/TID/stat, field 19).
std::vector<int> thread_niceness(pid_t pid) {
  std::vector<int> out;
  for (const auto& task : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    std::ifstream in(task.path() / "stat");
    std::string line;
    std::getline(in, line);
    const size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream fields(line.substr(close + 2));  // from field 3 (state) on
    std::string f;
    for (int i = 3; i <= 19 && (fields >> f); ++i) {
      if (i == 19) out.push_back(std::stoi(f));
    }
  }
  return out;
}

// GIVEN a vehicle started with sim_nice 10 (kestrel-sim --nice 10) and one without
// THEN every thread of the first's simulator runs 10 nicer than its daemon, so the stand-in
// hardware does not take the CPU from the daemon whose latency is measured; the second's as nice
// as its daemon.
TEST_F(WatchFleet, ANicerSimulatorYieldsTheCpuToTheDaemon) {
  for (size_t i = 0; i < runners_.size(); ++i) {
    const std::vector<int> daemon = thread_niceness(runners_[i]->daemon_pid());
    const std::vector<int> sim = thread_niceness(runners_[i]->sim_pid());
    ASSERT_FALSE(daemon.empty());
    ASSERT_FALSE(sim.empty());
    for (int n : sim) EXPECT_EQ(n, daemon.front() + (i == 0 ? 10 : 0)) << "vehicle " << i;
  }
}

// GIVEN two simulated vehicles on the domain
// WHEN `kestrel watch --once --json` runs without --vehicle
// THEN the frame lists both, each with link up, the autopilot/state rate near 50 Hz, a position
// from the autopilot, and the unpublished series (odometry, setpoint, VI sensor) as null.
TEST_F(WatchFleet, OnceJsonShowsEveryVehicle) {
  const auto o = test::run_kestrel({"watch", "--once", "--json", "--timeout", "10"}, scratch_);
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::json frame = nlohmann::json::parse(o.out);
  for (const std::string& v : vehicles_) {
    const nlohmann::json* x = find(frame, v);
    ASSERT_NE(x, nullptr) << v << " missing in " << o.out;
    EXPECT_EQ(x->at("state").at("link"), "up") << x->dump();
    EXPECT_EQ(x->at("state").at("flight_status"), "standby");
    const double rate = x->at("rates_hz").at("autopilot_state").get<double>();
    EXPECT_GT(rate, 35.0);
    EXPECT_LT(rate, 65.0);
    ASSERT_EQ(x->at("position_m").size(), 3u);
    EXPECT_NEAR(x->at("position_m").at(2).get<double>(), 0.0, 0.2);  // on the ground
    ASSERT_EQ(x->at("attitude_deg").size(), 3u);
    EXPECT_TRUE(x->at("battery_pct").is_number());
    EXPECT_TRUE(x->at("link").at("frames_ok").get<std::uint64_t>() > 0);
    EXPECT_TRUE(x->at("setpoint_m").is_null());
    EXPECT_TRUE(x->at("vi_sensor").is_null());
    EXPECT_TRUE(x->at("failsafe").at("link_lost") == false);
  }
  // Without odometry: the autopilot's position, odometry n/a.
  const nlohmann::json* plain = find(frame, vehicles_[0]);
  EXPECT_EQ(plain->at("position_source"), "autopilot");
  EXPECT_TRUE(plain->at("rates_hz").at("odometry").is_null());
  EXPECT_TRUE(plain->at("position_sigma_m").is_null());
  // With odometry: its position and rate, and where it comes from.
  const nlohmann::json* odo = find(frame, vehicles_[1]);
  EXPECT_EQ(odo->at("position_source"), "odometry") << odo->dump();
  EXPECT_EQ(odo->at("odometry_source"), "sim_ground_truth");
  EXPECT_GT(odo->at("rates_hz").at("odometry").get<double>(), 10.0);
  ASSERT_EQ(odo->at("velocity_mps").size(), 3u);
}

// Live mode with --json: one frame per line at --rate until SIGINT, exit 0.
TEST_F(WatchFleet, LiveJsonFramesUntilInterrupted) {
  const test::KestrelChild child =
      test::start_kestrel({"watch", "--json", "--rate", "5", "--vehicle", vehicles_[1]}, scratch_);
  ASSERT_GT(child.pid, 0);
  ::usleep(2'500'000);
  ::kill(child.pid, SIGINT);  // the watcher we started
  const auto o = test::finish_kestrel(child);
  EXPECT_EQ(o.code, 0) << o.err;
  std::istringstream lines(o.out);
  std::string line;
  int frames = 0, with_vehicle = 0;
  while (std::getline(lines, line)) {
    const nlohmann::json f = nlohmann::json::parse(line);
    ++frames;
    if (!f.at("vehicles").empty() && f.at("vehicles").at(0).at("state").is_object()) ++with_vehicle;
  }
  EXPECT_GE(frames, 8);  // 5 Hz for 2.5 s
  EXPECT_LE(frames, 16);
  EXPECT_GE(with_vehicle, 5);
}

TEST_F(WatchFleet, VehicleOptionTextFrameAndTimeout) {
  const std::string& v = vehicles_[0];
  auto o = test::run_kestrel({"watch", "--once", "--json", "--vehicle", v}, scratch_);
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::json frame = nlohmann::json::parse(o.out);
  ASSERT_EQ(frame.at("vehicles").size(), 1u);
  EXPECT_EQ(frame.at("vehicles").at(0).at("vehicle"), v);

  o = test::run_kestrel({"watch", "--once", "--vehicle", v}, scratch_);
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find(v + "  link up"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("(autopilot)"), std::string::npos);
  EXPECT_NE(o.out.find("setpoint  n/a"), std::string::npos);
  EXPECT_NE(o.out.find("VI sensor n/a"), std::string::npos);
  EXPECT_EQ(o.out.find("\033["), std::string::npos);  // no escape codes with --once

  o = test::run_kestrel({"watch", "--once", "--vehicle", "nobody_here", "--timeout", "1"},
                        scratch_);
  EXPECT_EQ(o.code, 3);
  EXPECT_NE(o.err.find("no status of vehicle 'nobody_here'"), std::string::npos) << o.err;
  o = test::run_kestrel({"watch", "--rate", "100"}, scratch_);
  EXPECT_EQ(o.code, 2);
}

}  // namespace
}  // namespace kestrel::gcs
