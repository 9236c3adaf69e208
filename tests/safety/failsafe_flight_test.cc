// Each failsafe end to end: kestrel-sim (with a fault injected on its control socket) and
// kestreld --odometry sim-truth --safety-config data/fast.yaml in lockstep, as fast as possible,
// through the shared harness (tests/support/sim_flight.h).
// Every flight takes off, flies to a point, gets its fault, and must end on the ground or in hover,
// never out of the geofence (ground truth watched throughout). Each test writes its row of the
// README's failsafe table to <build>/tests/failsafe_table/<test>.md.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/dds/names.h"
#include "gcs/client/sim_control.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "common/time/clock.h"
#include "gcs/client/command.h"
#include "gcs/client/heartbeat.h"
#include "gcs/client/sim_runner.h"
#include "sim/truth/truth_page.h"
#include "tests/support/sim_flight.h"

namespace kestrel {
namespace {

using time::kNsPerMs;
using time::kNsPerS;
using Status = msgs::VehicleStatus;

constexpr double kFenceHeight_m = 2.0;    // data/fast.yaml
constexpr double kFenceDistance_m = 5.0;
constexpr double kFenceMargin_m = 0.15;   // a breach is seen, then acted on: this much overshoot

using test::source_path;
std::string str(const char* s) { return s ? std::string(s) : std::string(); }

// The fields of a VehicleStatus the tests look at (samples themselves are move-only).
struct Snap {
  std::string failsafe, reason, prearm, controller;
  int flight_status = 0;
  float setpoint_rate_hz = 0.0f;
};
Snap snap(const msgs::VehicleStatus& s) {
  return {str(s.failsafe_state), str(s.failsafe_reason), str(s.prearm), str(s.controller_state), s.flight_status,
          s.setpoint_rate_hz};
}


bool landed(const Status& s) {
  return s.flight_status == kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_STANDBY ||
         s.flight_status == kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_FINISHED_LANDING;
}
bool in_control(const Status& s) {
  return s.link_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP &&
         s.authority_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED;
}

class FailsafeFlight : public ::testing::Test {
 protected:
  // vio: the estimator flies (VIO + fusion on the simulated ZR300) instead of the ground truth.
  void start(std::vector<std::string> daemon_args = {}, bool calibration = true, double max_speed = 0.0,
             bool vio = false) {
    test::FlightOptions o("fs");
    o.scenario = source_path(vio ? "sim/scenarios/hover_indoor_vio.yaml" : "sim/scenarios/hover_indoor.yaml");
    o.seed = 11;
    o.lockstep = true;
    o.lockstep_max_speed = max_speed;
    for (const std::string& a : vio ? test::vio_stack_args() : test::sim_truth_stack_args()) {
      if (!calibration && (a == "--calibration" || a.find("config/calibration/") != std::string::npos)) continue;
      o.daemon_args.push_back(a);
    }
    if (std::find(daemon_args.begin(), daemon_args.end(), "--safety-config") == daemon_args.end()) {
      o.daemon_args.insert(o.daemon_args.end(), {"--safety-config", source_path("tests/safety/data/fast.yaml")});
    }
    o.daemon_args.insert(o.daemon_args.end(), daemon_args.begin(), daemon_args.end());
    flight_ = std::make_unique<test::SimFlight>(o);
    flight_->start();
    vehicle_ = flight_->vehicle();
    runner_ = &flight_->runner();
    status_ = std::make_unique<dds::Reader<Status>>(flight_->participant(),
                                                    dds::topic_name(vehicle_, msgs::topics::kStatus),
                                                    msgs::QosProfile::kLatched);
    commands_ = &flight_->commands();
    truth_ = std::make_unique<sim::TruthReader>(flight_->truth_path());
    watch_truth_ = std::make_unique<sim::TruthReader>(flight_->truth_path());
    control_ = std::make_unique<gcs::SimControlClient>(gcs::default_sim_control_path(vehicle_));
    watcher_ = std::thread([this] {
      while (watching_) {
        if (auto t = watch_truth_->read()) {
          max_height_m_ = std::max(max_height_m_.load(), t->p_w_b_m.z());
          max_distance_m_ = std::max(max_distance_m_.load(), t->p_w_b_m.head<2>().norm());
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }
  void TearDown() override {
    watching_ = false;
    if (watcher_.joinable()) watcher_.join();
    heartbeat_.reset();
    control_.reset();
    watch_truth_.reset();
    truth_.reset();
    status_.reset();
    if (flight_) flight_->stop();
  }

  // The next status satisfying `pred` (nothing when none did within timeout_s of wall time).
  std::optional<Snap> wait_status(const std::function<bool(const Status&)>& pred, double timeout_s = 30.0) {
    const int64_t give_up = time::monotonic_ns() + time::from_s(timeout_s);
    while (time::monotonic_ns() < give_up) {
      auto s = status_->take(50 * kNsPerMs);
      if (!s) continue;
      last_status_ = snap(**s);
      if (pred(**s)) return last_status_;
    }
    return std::nullopt;
  }
  std::string last_status_text() const {
    if (!last_status_) return "(no status)";
    const Snap& s = *last_status_;
    return "failsafe " + s.failsafe + " (" + s.reason + "), prearm '" + s.prearm + "', controller " +
           s.controller + ", flight " + std::to_string(s.flight_status) + "; logs " + runner_->run_dir();
  }

  gcs::CommandResult command(uint8_t kind, bool until_done = true) {
    gcs::CommandRequest r;
    r.kind = kind;
    return commands_->run(r, until_done, 120 * kNsPerS);
  }
  gcs::CommandResult go_to(double x, double y, double z, bool until_done = true) {
    gcs::CommandRequest r;
    r.kind = kestrel_msgs_msg_dds__Command_Constants_KIND_GOTO;
    r.x_w_m = x;
    r.y_w_m = y;
    r.z_w_m = z;
    r.yaw_w_rad = 0.0;
    return commands_->run(r, until_done, 120 * kNsPerS);
  }
  // Ready (in control, pre-arm passed), take-off task, then a goto to (x, 0, 1.2).
  void fly_to(double x) {
    ASSERT_TRUE(wait_status([](const Status& s) { return in_control(s) && str(s.prearm).empty(); }))
        << last_status_text();
    auto up = command(kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF);
    ASSERT_EQ(up.outcome, gcs::CommandOutcome::kDone) << up.reason << "; " << last_status_text();
    auto there = go_to(x, 0.0, 1.2);
    ASSERT_EQ(there.outcome, gcs::CommandOutcome::kDone) << there.reason << "; " << last_status_text();
  }
  void fault(const std::string& what) {
    const auto reply = control_->request("fault " + what);
    ASSERT_TRUE(reply.is_object() && reply.value("ok", false)) << reply.dump();
  }
  // On the ground (status) or hovering (ground truth at rest), and never out of the fence.
  void expect_safe_end(bool on_ground) {
    if (on_ground) {
      EXPECT_TRUE(wait_status(landed, 60.0)) << last_status_text();
    } else {
      auto a = truth_->read();
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      auto b = truth_->read();
      ASSERT_TRUE(a && b);
      EXPECT_GT(b->p_w_b_m.z(), 0.5) << "not hovering";
      EXPECT_LT(b->v_w_b_mps.norm(), 0.3) << "not at rest";
    }
    EXPECT_LE(max_height_m_.load(), kFenceHeight_m + kFenceMargin_m);
    EXPECT_LE(max_distance_m_.load(), kFenceDistance_m);
  }
  void row(const std::string& fault, const std::string& expected, const std::string& observed) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::filesystem::path dir = std::filesystem::path(KESTREL_BIN_DIR) / ".." / "tests" / "failsafe_table";
    std::filesystem::create_directories(dir);
    std::ofstream out(dir / (std::string(info->name()) + ".md"));
    out << "| " << fault << " | " << expected << " | " << observed << " | "
        << (::testing::Test::HasFailure() ? "FAIL" : "pass") << " |\n";
    std::printf("| %s | %s | %s |\n", fault.c_str(), expected.c_str(), observed.c_str());
  }
  std::string reason_of(const std::optional<Snap>& s) const {
    return s ? s->failsafe + ": " + s->reason : "(not seen)";
  }

  std::string vehicle_;
  std::unique_ptr<test::SimFlight> flight_;
  gcs::SimRunner* runner_ = nullptr;
  std::unique_ptr<dds::Reader<Status>> status_;
  gcs::CommandClient* commands_ = nullptr;
  std::unique_ptr<sim::TruthReader> truth_, watch_truth_;
  std::unique_ptr<gcs::SimControlClient> control_;
  std::unique_ptr<gcs::GcsHeartbeat> heartbeat_;
  std::optional<Snap> last_status_;
  std::thread watcher_;
  std::atomic<bool> watching_{true};
  std::atomic<double> max_height_m_{0.0}, max_distance_m_{0.0};
};

auto failsafe_is(const std::string& state, const std::string& cause) {
  return [state, cause](const Status& s) {
    return str(s.failsafe_state) == state && str(s.failsafe_reason).find(cause) != std::string::npos;
  };
}

// GIVEN a ground station sending heartbeats, the vehicle at (1, 0, 1.2)
// WHEN the station vanishes without a goodbye
// THEN the vehicle holds after 2 s, lands after 6 s, and ends on the ground inside the fence
TEST_F(FailsafeFlight, GcsLinkLostHoldsThenLands) {
  // Heartbeats are sent on the wall clock: simulated time may not outrun it much here.
  start({}, true, /*max_speed=*/2.0);
  heartbeat_ = std::make_unique<gcs::GcsHeartbeat>(flight_->participant(), vehicle_);
  fly_to(1.0);
  for (int i = 0; i < 200 && !heartbeat_->linked(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const uint64_t linked_at = heartbeat_->sent();
  while (heartbeat_->sent() < linked_at + 3) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_TRUE(wait_status(failsafe_is("none", ""), 5.0)) << last_status_text();
  heartbeat_->abandon();
  auto hold = wait_status(failsafe_is("hold", "gcs_link_lost"));
  EXPECT_TRUE(hold) << last_status_text();
  auto land = wait_status(failsafe_is("land", "gcs_link_lost"));
  EXPECT_TRUE(land) << last_status_text();
  expect_safe_end(true);
  row("ground-station link lost (heartbeats stop)", "hold after 2 s, land after 6 s",
      (hold ? "hold, then " : "no hold, then ") + reason_of(land) + "; landed");
}

// WHEN the remote's mode switch goes to P for 3 s (the pilot takes over)
// THEN the daemon stops streaming, reports authority_lost, re-obtains control when the switch is
//      back in F and leaves the vehicle hovering on the autopilot until the operator commands
TEST_F(FailsafeFlight, AuthorityLossStopsSetpointsAndReacquires) {
  start();
  fly_to(1.0);
  fault("mode_switch mode=P duration_s=3");
  auto lost = wait_status(failsafe_is("autopilot_hold", "authority_lost"));
  EXPECT_TRUE(lost) << last_status_text();
  auto quiet = wait_status([](const Status& s) { return s.setpoint_rate_hz == 0.0f; });
  EXPECT_TRUE(quiet) << "setpoints still streamed: " << last_status_text();
  auto back = wait_status([](const Status& s) {
    return in_control(s) && s.mode_switch == kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_F;
  });
  EXPECT_TRUE(back) << last_status_text();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  expect_safe_end(false);
  auto hold = command(kestrel_msgs_msg_dds__Command_Constants_KIND_HOLD);  // the operator confirms
  EXPECT_EQ(hold.outcome, gcs::CommandOutcome::kDone) << hold.reason;
  EXPECT_TRUE(wait_status(failsafe_is("none", ""))) << last_status_text();
  row("remote mode switch F -> P for 3 s", "stop setpoints, report, re-acquire, hover",
      reason_of(lost) + "; setpoints " + (quiet ? "stopped" : "NOT stopped") + "; " +
          (back ? "re-acquired" : "not re-acquired") + ", hovering");
}

// WHEN the N1 falls silent for 1.5 s (serial silence)
// THEN the link loss is reported, the position controller stops, the driver re-acquires the link
//      and control, and the vehicle hovers
TEST_F(FailsafeFlight, AutopilotSilenceIsReportedAndReacquired) {
  start();
  fly_to(1.0);
  fault("serial_silence duration_s=1.5");
  auto lost = wait_status(failsafe_is("autopilot_hold", "autopilot_link_lost"));
  EXPECT_TRUE(lost) << last_status_text();
  auto back = wait_status(in_control);
  EXPECT_TRUE(back) << last_status_text();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  expect_safe_end(false);
  row("N1 serial silence 1.5 s", "report, stop setpoints, re-acquire, hover",
      reason_of(lost) + "; " + (back ? "re-acquired" : "not re-acquired") + ", hovering");
}

// WHEN 1 % of the serial bytes are corrupted (both directions) for 5 s
// THEN no failsafe engages: the CRCs reject the bad frames and the vehicle keeps its position
TEST_F(FailsafeFlight, OnePercentCorruptionRidesThrough) {
  start();
  fly_to(1.0);
  fault("serial_corrupt rate=0.01 duration_s=5");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  auto after = wait_status([](const Status&) { return true; });
  ASSERT_TRUE(after);
  const auto faults = control_->request("fault list");
  const uint64_t corrupted = faults["counters"].value("bytes_corrupted", uint64_t{0});
  EXPECT_GT(corrupted, 0u) << faults.dump();
  auto truth = truth_->read();
  ASSERT_TRUE(truth);
  EXPECT_LT((truth->p_w_b_m - Eigen::Vector3d(1.0, 0.0, 1.2)).norm(), 0.3);
  EXPECT_EQ(after->failsafe, "none") << last_status_text();
  expect_safe_end(false);
  row("1 % of serial bytes corrupted, 5 s", "no failsafe, CRCs reject bad frames, position kept",
      "failsafe " + after->failsafe + ", " + std::to_string(corrupted) +
          " bytes corrupted, truth within 0.3 m");
}

// WHEN the battery sags to ~26 %
// THEN battery_low's action (return: the N1's go-home, which lands here without GPS), on the ground
TEST_F(FailsafeFlight, BatterySagReturns) {
  start();
  fly_to(1.0);
  fault("battery_sag drop_pct=74");
  auto ret = wait_status(failsafe_is("return", "battery_low"));
  EXPECT_TRUE(ret) << last_status_text();
  expect_safe_end(true);
  row("battery sag 100 -> 26 %", "return (go home; lands in place without GPS)", reason_of(ret) + "; landed");
}

// WHEN a goto climbs to 2.5 m through the 2 m geofence ceiling
// THEN geofence_breach lands the vehicle, which never goes more than 0.15 m beyond the fence
TEST_F(FailsafeFlight, GeofenceBreachLands) {
  start();
  fly_to(1.0);
  go_to(1.0, 0.0, 2.5, /*until_done=*/false);
  auto land = wait_status(failsafe_is("land", "geofence_breach"));
  EXPECT_TRUE(land) << last_status_text();
  expect_safe_end(true);
  char observed[160];
  std::snprintf(observed, sizeof observed, "%s; max height %.2f m; landed", reason_of(land).c_str(),
                max_height_m_.load());
  row("goto through the 2 m geofence ceiling", "land, within 0.15 m of the fence", observed);
}

// WHEN the odometry stops (the ground-truth page freezes for 8 s: the estimator stand-in goes stale)
// THEN estimator_unhealthy holds (the autopilot's hold: nothing is flown on stale odometry) for
//      2 s, then lands
TEST_F(FailsafeFlight, StaleEstimatorHoldsThenLands) {
  start();
  fly_to(1.0);
  fault("truth_freeze duration_s=8");
  auto hold = wait_status(failsafe_is("hold", "estimator_unhealthy"));
  EXPECT_TRUE(hold) << last_status_text();
  auto land = wait_status(failsafe_is("land", "estimator_unhealthy"));
  EXPECT_TRUE(land) << last_status_text();
  expect_safe_end(true);
  row("odometry stale (truth page frozen 8 s)", "hold at most 2 s, then land",
      (hold ? "hold, then " : "no hold, then ") + reason_of(land) + "; landed");
}

// GIVEN the estimator flying the vehicle (VIO + fusion on the simulated ZR300) at (1, 0, 1.2)
// WHEN the camera goes black for 20 s (no feature can be tracked)
// THEN the estimator reports degraded tracking, the vehicle holds on the fused state for at most
//      2 s, then lands, on the ground inside the fence
TEST_F(FailsafeFlight, VioTrackingLostHoldsThenLands) {
  start({}, true, 0.0, /*vio=*/true);
  fly_to(1.0);
  if (HasFatalFailure()) return;
  fault("camera_blackout duration_s=20");
  auto hold = wait_status(failsafe_is("hold", "estimator_unhealthy"), 60.0);
  EXPECT_TRUE(hold) << last_status_text();
  auto land = wait_status(failsafe_is("land", "estimator_unhealthy"), 60.0);
  EXPECT_TRUE(land) << last_status_text();
  expect_safe_end(true);
  row("VIO tracking lost (camera black 20 s)", "hold at most 2 s on the fused state, then land",
      (hold ? "hold, then " : "no hold, then ") + reason_of(land) + "; landed");
}

// GIVEN a mission flying a 3 m line inside its own narrow polygon fence (0.3 m either side,
//       breach action hold), well inside the configured 5 m cylinder
// WHEN a 15 m/s side gust pushes the vehicle out of the polygon
// THEN the mission's fence and action apply: geofence_breach holds (naming the mission), the
//      mission is paused (it does not fly on), and the vehicle ends hovering inside the fence
TEST_F(FailsafeFlight, MissionGeofenceBreachTakesTheMissionsAction) {
  start();
  ASSERT_TRUE(wait_status([](const Status& s) { return in_control(s) && str(s.prearm).empty(); }))
      << last_status_text();
  const auto up = flight_->kestrel({"mission", "upload", source_path("tests/safety/data/fenced_line.yaml"), "--json"});
  ASSERT_EQ(up.code, 0) << up.out << up.err;
  const auto go = flight_->kestrel({"mission", "start", "--json"});
  ASSERT_EQ(go.code, 0) << go.out << go.err;
  ASSERT_TRUE(test::wait_until(
      [&] {
        auto t = truth_->read();
        return t && t->p_w_b_m.x() > 0.6 && t->p_w_b_m.z() > 1.0;
      },
      60 * kNsPerS))
      << last_status_text();
  fault("wind_gust duration_s=3 wind_w_mps=[0,15,0]");
  auto hold = wait_status(failsafe_is("hold", "geofence_breach"), 60.0);
  ASSERT_TRUE(hold) << last_status_text();
  EXPECT_NE(hold->reason.find("mission 'fenced_line' fence"), std::string::npos) << hold->reason;
  // Where along the line the hold began depends on when this test saw x > 0.6 m (wall time,
  // while the lockstep simulation runs as fast as it can), so the pause is judged from there: at
  // the mission's 0.3 m/s and 0.5 m/s^2 the hold stops within 0.1 m, flying on would cover
  // 0.9 m in the next 3 s.
  const auto t_hold = truth_->read();
  ASSERT_TRUE(t_hold);
  std::this_thread::sleep_for(std::chrono::seconds(3));  // the gust is over; holding
  expect_safe_end(false);
  const auto t = truth_->read();
  ASSERT_TRUE(t);
  EXPECT_LT(t->p_w_b_m.x(), t_hold->p_w_b_m.x() + 0.3)
      << "the mission went on instead of pausing (hold began at x " << t_hold->p_w_b_m.x() << " m)";
  EXPECT_LT(t->p_w_b_m.x(), 3.0) << "the mission reached its waypoint";
  const auto progress = flight_->kestrel({"mission", "status", "--json"});
  EXPECT_NE(progress.out.find("\"paused\""), std::string::npos) << progress.out << progress.err;
  row("mission fence (0.3 m polygon) breached by a 15 m/s side gust", "the mission's breach action (hold), mission paused",
      reason_of(hold) + "; mission paused, hovering at x = " + std::to_string(t->p_w_b_m.x()).substr(0, 4) + " m");
}

// GIVEN the vehicle holding at (1, 0, 1.2) with a tight tracking failsafe (0.25 m for 0.3 s: hold)
//       or a tight attitude failsafe (10 deg for 0.3 s: land), data/tracking.yaml, attitude.yaml
// WHEN a 15 m/s side gust hits it for 3 s
// THEN the configured action is taken with its reason, and the flight ends hovering or landed
TEST_F(FailsafeFlight, TrackingErrorTakesItsAction) {
  start({"--safety-config", source_path("tests/safety/data/tracking.yaml")});
  fly_to(1.0);
  if (HasFatalFailure()) return;
  fault("wind_gust duration_s=3 wind_w_mps=[0,15,0]");
  auto hold = wait_status(failsafe_is("hold", "tracking_error"), 60.0);
  ASSERT_TRUE(hold) << last_status_text();
  std::this_thread::sleep_for(std::chrono::seconds(4));  // the gust is over; holding
  expect_safe_end(false);
  row("tracking error (15 m/s side gust, limit 0.25 m for 0.3 s)", "hold", reason_of(hold) + "; hovering");
}

TEST_F(FailsafeFlight, ExcessiveAttitudeTakesItsAction) {
  start({"--safety-config", source_path("tests/safety/data/attitude.yaml")});
  fly_to(1.0);
  if (HasFatalFailure()) return;
  fault("wind_gust duration_s=3 wind_w_mps=[0,15,0]");
  auto land = wait_status(failsafe_is("land", "attitude_excessive"), 60.0);
  ASSERT_TRUE(land) << last_status_text();
  expect_safe_end(true);
  row("excessive attitude (15 m/s side gust, limit 10 deg for 0.3 s)", "land", reason_of(land) + "; landed");
}

// WHEN kestreld is killed (SIGKILL) while the vehicle hovers at (1, 0, 1.2)
// THEN the N1 (no setpoints: it keeps the last for 0.5 s, then hovers) holds the vehicle on its
//      own; a restarted kestreld re-acquires the link and control, and lands it on command
TEST_F(FailsafeFlight, KilledDaemonLeavesTheVehicleHoveringAndARestartReacquires) {
  start();
  fly_to(1.0);
  const pid_t pid = runner_->daemon_pid();
  ASSERT_GT(pid, 0);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  auto before = truth_->read();
  ASSERT_TRUE(before);
  while (runner_->check() == std::nullopt) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  runner_->restart_daemon();
  // The new daemon's first status: the handshake under way, the N1 alone.
  auto back = wait_status(in_control);
  ASSERT_TRUE(back) << last_status_text();
  std::this_thread::sleep_for(std::chrono::seconds(2));  // several simulated seconds, no commands
  auto later = truth_->read();
  ASSERT_TRUE(later);
  const double drift_m = (later->p_w_b_m - before->p_w_b_m).norm();
  EXPECT_LT(drift_m, 0.5);
  EXPECT_GT(later->p_w_b_m.z(), 0.8);
  expect_safe_end(false);
  auto land = command(kestrel_msgs_msg_dds__Command_Constants_KIND_LAND);
  EXPECT_EQ(land.outcome, gcs::CommandOutcome::kDone) << land.reason;
  expect_safe_end(true);
  char observed[200];
  std::snprintf(observed, sizeof observed,
                "N1 hovered alone (drift %.2f m, %.2f s simulated); restarted daemon in control; landed",
                drift_m, time::to_s(later->t_ns - before->t_ns));
  row("kill -9 of kestreld mid-flight", "N1 hovers on its own; a restart re-acquires", observed);
}

// GIVEN kestreld without an actuator calibration
// WHEN a take-off is asked
// THEN it is refused with the pre-arm reasons listed
TEST_F(FailsafeFlight, PrearmRefusesTakeOffWithItsReasons) {
  start({}, /*calibration=*/false);
  ASSERT_TRUE(wait_status(in_control)) << last_status_text();
  auto up = command(kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF);
  EXPECT_EQ(up.outcome, gcs::CommandOutcome::kRejected);
  EXPECT_NE(up.reason.find("pre-arm checks failed"), std::string::npos) << up.reason;
  EXPECT_NE(up.reason.find("no actuator calibration"), std::string::npos) << up.reason;
  expect_safe_end(true);
  row("take-off without an actuator calibration", "refused, reasons listed", "rejected: " + up.reason);
}

}  // namespace
}  // namespace kestrel
