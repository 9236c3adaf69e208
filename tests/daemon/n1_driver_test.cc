// The N1 driver against a scripted N1 peer on a simulated clock (no timed assertions: time is a
// ManualClock advanced in 2.5 ms steps, the 400 Hz loop of kestreld).
#include "daemon/n1_driver/n1_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "common/time/clock.h"
#include "tests/daemon/scripted_n1.h"

namespace kestrel::daemon {
namespace {

using testing::ScriptedN1;
constexpr int64_t kStepNs = 2'500'000;  // 400 Hz loop
constexpr int64_t kMs = 1'000'000;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

class N1DriverTest : public ::testing::Test {
 protected:
  N1DriverTest() : clock(1'000 * kMs) {}

  void make_driver() { driver = std::make_unique<N1Driver>(options, clock); }

  // One loop iteration: autopilot bytes in, driver tick, driver bytes to the autopilot.
  void step() {
    clock.advance_ns(kStepNs);
    const int64_t now = clock.now_ns();
    const n1::Bytes from_n1 = peer.take_output(now);
    if (!from_n1.empty()) driver->on_bytes(from_n1);
    const std::vector<uint8_t> to_n1 = driver->tick(now);
    peer.on_bytes(to_n1, now);
  }
  void run_for(int64_t duration_ns) {
    const int64_t end = clock.now_ns() + duration_ns;
    while (clock.now_ns() < end) step();
  }
  // Runs until `pred` holds (at most `limit_ns`); true when it did.
  template <typename Pred>
  bool run_until(Pred pred, int64_t limit_ns = 10'000 * kMs) {
    const int64_t end = clock.now_ns() + limit_ns;
    while (clock.now_ns() < end) {
      if (pred()) return true;
      step();
    }
    return pred();
  }
  bool in_control_and_streaming() {
    return driver->link_state() == LinkState::kStreaming && driver->authority_state() == AuthorityState::kInControl;
  }

  N1DriverOptions options;
  time::ManualClock clock;
  ScriptedN1 peer;
  std::unique_ptr<N1Driver> driver;
};

TEST_F(N1DriverTest, HandshakeReachesStreamingAndControl) {
  make_driver();
  EXPECT_EQ(driver->link_state(), LinkState::kDisconnected);
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs)) << driver->status().text;

  // One of each handshake request, in order, and the two-request rule for control.
  ASSERT_GE(peer.frames.size(), 5u);
  EXPECT_EQ(peer.frames[0].id, n1::cmd::kGetVersion);
  EXPECT_EQ(peer.frames[1].id, n1::cmd::kActivate);
  EXPECT_EQ(peer.frames[2].id, n1::cmd::kSetBroadcastFrequency);
  EXPECT_EQ(peer.count(n1::cmd::kGetVersion), 1u);
  EXPECT_EQ(peer.count(n1::cmd::kActivate), 1u);
  EXPECT_EQ(peer.count(n1::cmd::kSetBroadcastFrequency), 1u);
  EXPECT_EQ(peer.count(n1::cmd::kControlAuthority), 2u);  // "in progress", then "obtained"
  for (const auto& f : peer.frames) {
    if (f.id != n1::cmd::kMovementControl) {
      EXPECT_GE(f.header.session, 2) << n1::command_name(f.id);
    }
  }

  const auto activate = n1::decode<n1::ActivateRequest>(peer.frames[1].data);
  ASSERT_TRUE(activate.ok()) << activate.message();
  EXPECT_EQ(activate->app_id, 1040678u);
  EXPECT_EQ(activate->api_level, 2u);
  EXPECT_EQ(activate->firmware_version, 0x03010A00u);
  const auto freq = n1::decode<n1::SetBroadcastFrequencyRequest>(peer.frames[2].data);
  ASSERT_TRUE(freq.ok());
  for (size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(freq->rates[i], i < 12 ? n1::BroadcastRate::k50Hz : n1::BroadcastRate::kOff) << i;
  }

  const N1Status& s = driver->status();
  EXPECT_EQ(s.version_name, "SDK-v1.0 BETA M100-03.01.10.00");
  EXPECT_EQ(s.firmware_version, 0x03010A00u);
  EXPECT_EQ(s.layout, std::string(n1::layout_name(n1::BroadcastLayout::kM100)));
  ASSERT_TRUE(s.activation_code.has_value());
  EXPECT_EQ(*s.activation_code, 0);
  EXPECT_NE(s.text.find("streaming, in_control"), std::string::npos) << s.text;

  // No setpoint yet: nothing streamed.
  run_for(200 * kMs);
  EXPECT_EQ(peer.count(n1::cmd::kMovementControl), 0u);
  EXPECT_EQ(driver->link_health().retransmissions, 0u);
  EXPECT_EQ(driver->link_health().timeouts, 0u);
}

TEST_F(N1DriverTest, LostVersionRequestsAreRetransmittedIdentically) {
  peer.drop_version_requests = 2;  // the first two sends are lost on the line
  make_driver();
  ASSERT_TRUE(run_until([&] { return driver->link_state() == LinkState::kStreaming; }, 3'000 * kMs))
      << driver->status().text;
  ASSERT_EQ(peer.count(n1::cmd::kGetVersion), 3u);
  // Same session and SEQ each time, 200 ms apart (version_timeout_ns).
  EXPECT_EQ(peer.frames[0].header.seq, peer.frames[1].header.seq);
  EXPECT_EQ(peer.frames[1].header.seq, peer.frames[2].header.seq);
  EXPECT_EQ(peer.frames[0].header.session, peer.frames[2].header.session);
  EXPECT_EQ(peer.frames[1].t_ns - peer.frames[0].t_ns, options.version_timeout_ns);
  EXPECT_EQ(driver->link_health().retransmissions, 2u);
}

TEST_F(N1DriverTest, SilentAutopilotKeepsAskingForTheVersion) {
  peer.answer_version = false;
  make_driver();
  run_for(3'000 * kMs);
  EXPECT_EQ(driver->link_state(), LinkState::kVersion);
  EXPECT_NE(driver->status().text.find("no answer"), std::string::npos) << driver->status().text;
  EXPECT_GE(driver->link_health().timeouts, 2u);
  // Each round: 3 sends 200 ms apart, then 1 s pause: ~1.6 s per round.
  EXPECT_GE(peer.count(n1::cmd::kGetVersion), 6u);
  peer.answer_version = true;
  EXPECT_TRUE(run_until([&] { return in_control_and_streaming(); }, 3'000 * kMs)) << driver->status().text;
}

TEST_F(N1DriverTest, ActivationRefusedWithCode3IsReportedAndRetried) {
  peer.activation_codes = {3, 3};
  make_driver();
  ASSERT_TRUE(run_until([&] { return driver->status().activation_code.has_value(); }, 1'000 * kMs));
  EXPECT_EQ(driver->link_state(), LinkState::kActivating);
  EXPECT_EQ(*driver->status().activation_code, 3);
  const std::string text = driver->status().text;
  EXPECT_NE(text.find("activation refused: code 3"), std::string::npos) << text;
  EXPECT_NE(text.find("DJI app"), std::string::npos) << text;
  EXPECT_NE(driver->status().last_error.find("code 3"), std::string::npos);

  // Retried every activation_retry_period_ns (2 s); the third attempt succeeds.
  run_for(1'500 * kMs);
  EXPECT_EQ(peer.count(n1::cmd::kActivate), 1u);
  EXPECT_EQ(peer.count(n1::cmd::kSetBroadcastFrequency), 0u);
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 6'000 * kMs)) << driver->status().text;
  EXPECT_EQ(peer.count(n1::cmd::kActivate), 3u);
  EXPECT_EQ(*driver->status().activation_code, 0);
}

TEST_F(N1DriverTest, OtherActivationErrorsAreNamed) {
  peer.activation_codes = {6};
  make_driver();
  ASSERT_TRUE(run_until([&] { return driver->status().activation_code.has_value(); }, 1'000 * kMs));
  EXPECT_NE(driver->status().text.find("code 6 (DJI's server refused"), std::string::npos) << driver->status().text;
}

TEST_F(N1DriverTest, AuthorityRefusedThenObtainedWhenTheSwitchReturnsToF) {
  peer.rc_mode = -8000;  // mode P
  make_driver();
  ASSERT_TRUE(run_until([&] { return driver->authority_state() == AuthorityState::kRefused; }, 2'000 * kMs))
      << driver->status().text;
  EXPECT_NE(driver->status().text.find("not in F"), std::string::npos) << driver->status().text;
  const size_t requests_refused = peer.count(n1::cmd::kControlAuthority);
  EXPECT_EQ(requests_refused, 1u);

  // Still in P: one retry per authority_retry_period_ns (2 s).
  run_for(2'100 * kMs);
  EXPECT_EQ(peer.count(n1::cmd::kControlAuthority), 2u);
  EXPECT_EQ(driver->authority_state(), AuthorityState::kRefused);

  // Back to F: re-requested at once (the next broadcast), not after the retry period.
  peer.rc_mode = n1::kRcModeF;
  const int64_t switched_ns = clock.now_ns();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 500 * kMs)) << driver->status().text;
  EXPECT_LT(clock.now_ns() - switched_ns, 100 * kMs);
}

TEST_F(N1DriverTest, AuthorityLostPushStopsTheStreamAndModeFReacquires) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  // Pilot flips to P: the N1 pushes 02/01.
  peer.rc_mode = -8000;
  peer.push_authority_lost();
  ASSERT_TRUE(run_until([&] { return driver->authority_state() == AuthorityState::kLost; }, 100 * kMs));
  EXPECT_NE(driver->status().text.find("02/01"), std::string::npos) << driver->status().text;
  EXPECT_EQ(driver->link_health().authority_losses, 1u);

  // Setpoints are not streamed while lost, and no re-request while the switch is in P.
  const size_t requests = peer.count(n1::cmd::kControlAuthority);
  for (int i = 0; i < 100; ++i) {
    driver->set_attitude_setpoint({0.0, 0.0, 28.4, 0.0});
    step();
  }
  EXPECT_EQ(peer.count(n1::cmd::kMovementControl), 0u);
  run_for(3'000 * kMs);
  EXPECT_EQ(peer.count(n1::cmd::kControlAuthority), requests);

  // Back to F: re-requested and obtained.
  peer.rc_mode = n1::kRcModeF;
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 500 * kMs)) << driver->status().text;
  EXPECT_GT(peer.count(n1::cmd::kControlAuthority), requests);
}

TEST_F(N1DriverTest, ControlDeviceChangeCountsAsLoss) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  run_for(1'100 * kMs);  // past the grace period
  peer.control_device = 0;  // the remote took over without a push
  peer.rc_mode = -8000;
  ASSERT_TRUE(run_until([&] { return driver->authority_state() == AuthorityState::kLost; }, 100 * kMs));
  EXPECT_NE(driver->status().text.find("control device is 0"), std::string::npos) << driver->status().text;
}

TEST_F(N1DriverTest, LinkLossReturnsToVersionAndReacquires) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  peer.broadcasting = false;
  const int64_t stopped_ns = clock.now_ns();
  ASSERT_TRUE(run_until([&] { return driver->link_state() == LinkState::kDisconnected; }, 1'000 * kMs));
  // Lost after link_loss_timeout_ns (500 ms) since the last broadcast, within one broadcast period.
  EXPECT_GE(clock.now_ns() - stopped_ns, options.link_loss_timeout_ns - 20 * kMs);
  EXPECT_LE(clock.now_ns() - stopped_ns, options.link_loss_timeout_ns + 10 * kMs);
  EXPECT_EQ(driver->authority_state(), AuthorityState::kNoAuthority);
  EXPECT_NE(driver->status().text.find("link lost: no broadcast"), std::string::npos) << driver->status().text;
  EXPECT_EQ(driver->link_health().link_losses, 1u);

  // After the reacquire delay it asks for the version again; the autopilot restarted (broadcast
  // off until the frequency is set again).
  ASSERT_TRUE(run_until([&] { return driver->link_state() == LinkState::kVersion; }, 1'000 * kMs));
  peer.control_device = 0;
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs)) << driver->status().text;
  EXPECT_EQ(peer.count(n1::cmd::kGetVersion), 2u);
  EXPECT_EQ(peer.count(n1::cmd::kActivate), 2u);
  EXPECT_EQ(peer.count(n1::cmd::kSetBroadcastFrequency), 2u);
}

TEST_F(N1DriverTest, SetpointStreamIs50HzAndStopsWhenStale) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  // The controller updates at 50 Hz (every 8th loop step) for 2 s.
  AttitudeThrustSetpoint sp{5.0 * kRadPerDeg, 3.0 * kRadPerDeg, (42.5 - 8.945) / 0.7389, -10.0 * kRadPerDeg};
  for (int i = 0; i < 800; ++i) {
    if (i % 8 == 0) {
      ASSERT_TRUE(driver->set_attitude_setpoint(sp));
    }
    step();
  }
  const auto times = peer.movement_times();
  ASSERT_EQ(times.size(), 100u);
  for (size_t i = 1; i < times.size(); ++i) EXPECT_EQ(times[i] - times[i - 1], 20 * kMs) << i;
  EXPECT_DOUBLE_EQ(driver->link_health().setpoint_rate_hz, 50.0);
  const auto cmds = peer.movement_commands();
  EXPECT_EQ(cmds.back().flag, 0x2A);
  EXPECT_FLOAT_EQ(cmds.back().x, 5.0f);
  EXPECT_FLOAT_EQ(cmds.back().y, -3.0f);
  EXPECT_FLOAT_EQ(cmds.back().z, 42.5f);
  EXPECT_FLOAT_EQ(cmds.back().yaw, 10.0f);
  // The frames are the 35-byte session-0 frames of the protocol.
  for (const auto& f : peer.frames) {
    if (f.id == n1::cmd::kMovementControl) {
      EXPECT_EQ(f.header.session, 0);
      EXPECT_EQ(f.header.len, 35);
    }
  }

  // The controller stops: the last setpoint is stale after 100 ms and the stream stops.
  const int64_t last_set_ns = clock.now_ns() - 7 * kStepNs;
  run_for(1'200 * kMs);
  const auto after = peer.movement_times();
  EXPECT_LE(after.back() - last_set_ns, options.setpoint_stale_ns);
  EXPECT_LE(after.size(), 100u + 5u);
  EXPECT_GT(driver->link_health().setpoints_stale, 40u);
  EXPECT_FALSE(driver->status().setpoint_fresh);
  EXPECT_DOUBLE_EQ(driver->link_health().setpoint_rate_hz, 0.0);

  // Fresh again: the stream restarts at once.
  driver->set_attitude_setpoint(sp);
  step();
  EXPECT_EQ(peer.movement_times().size(), after.size() + 1);
}

// GIVEN the 50 Hz stream running
// WHEN a setpoint computed on a fresh camera pose asks to go out at once (30 Hz, between slots)
// THEN it is written in the same loop step, the stream continues one period after it, and no
//      two frames are closer than setpoint_min_interval (a pose 5 ms after a frame waits 5 ms)
TEST_F(N1DriverTest, SendNowWritesAtOnceAndRephasesTheStream) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  const AttitudeThrustSetpoint sp{1.0 * kRadPerDeg, 0.0, 28.4, 0.0};
  ASSERT_TRUE(driver->set_attitude_setpoint(sp));
  run_for(60 * kMs);  // (the setpoint is stale after 100 ms: each phase below sets it again)
  const std::size_t streamed = peer.movement_times().size();
  ASSERT_GT(streamed, 2u);
  ASSERT_TRUE(driver->set_attitude_setpoint(sp));
  ASSERT_TRUE(run_until([&] { return peer.movement_times().size() > streamed; }, 25 * kMs));  // a frame now
  const std::size_t before = peer.movement_times().size();
  const int64_t last_ns = peer.movement_times().back();
  ASSERT_EQ(last_ns, clock.now_ns());
  // 10 ms after the last frame (half a period): sent in this step, not at the slot.
  while (clock.now_ns() < last_ns + 10 * kMs - kStepNs) step();
  ASSERT_EQ(peer.movement_times().size(), before);
  ASSERT_TRUE(driver->set_attitude_setpoint(sp));
  driver->send_setpoint_now();
  step();
  ASSERT_EQ(peer.movement_times().size(), before + 1);
  const int64_t early_ns = peer.movement_times().back();
  EXPECT_EQ(early_ns, last_ns + 10 * kMs);
  // The stream goes on a period after the early frame.
  ASSERT_TRUE(driver->set_attitude_setpoint(sp));
  run_for(45 * kMs);
  const auto times = peer.movement_times();
  ASSERT_GE(times.size(), before + 3);
  EXPECT_EQ(times[before + 1] - early_ns, 20 * kMs);
  EXPECT_EQ(times[before + 2] - times[before + 1], 20 * kMs);
  // 5 ms after a frame: held to the 10 ms minimum interval.
  const int64_t frame_ns = times.back();
  while (clock.now_ns() < frame_ns + 5 * kMs) step();
  const std::size_t n = peer.movement_times().size();
  driver->set_attitude_setpoint(sp);
  driver->send_setpoint_now();
  step();
  EXPECT_EQ(peer.movement_times().size(), n);  // 7.5 ms: not yet
  step();
  ASSERT_EQ(peer.movement_times().size(), n + 1);
  EXPECT_EQ(peer.movement_times().back() - frame_ns, 10 * kMs);
  // Not streaming (no setpoint): nothing is sent.
  driver->clear_setpoint();
  const std::size_t m = peer.movement_times().size();
  driver->send_setpoint_now();
  run_for(50 * kMs);
  EXPECT_EQ(peer.movement_times().size(), m);
}

TEST_F(N1DriverTest, ClampedAndRejectedSetpointsAreCounted) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  EXPECT_TRUE(driver->set_attitude_setpoint({40.0 * kRadPerDeg, 0.0, 28.4, 0.0}));
  run_for(20 * kMs);
  ASSERT_TRUE(driver->last_command().has_value());
  EXPECT_FLOAT_EQ(driver->last_command()->x, 30.0f);
  EXPECT_GE(driver->link_health().setpoints_clamped, 1u);
  EXPECT_FALSE(driver->set_attitude_setpoint({std::nan(""), 0.0, 28.4, 0.0}));
  EXPECT_EQ(driver->link_health().setpoints_rejected, 1u);
  // Mass-normalised thrust: 9.81 m/s^2 * 2.895 kg = 28.40 N -> 29.93 %.
  EXPECT_TRUE(driver->set_attitude_setpoint_mass_normalised(0.0, 0.0, 9.81, 0.0));
  run_for(20 * kMs);
  EXPECT_NEAR(driver->last_command()->z, 8.945 + 0.7389 * 2.895 * 9.81, 1e-4);
}

TEST_F(N1DriverTest, VelocitySetpointUsesTheGroundFrameFlag) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  EXPECT_TRUE(driver->set_velocity_setpoint({0.0, 0.0, 0.0, 0.0}));  // hold
  run_for(20 * kMs);
  const auto cmds = peer.movement_commands();
  ASSERT_FALSE(cmds.empty());
  EXPECT_EQ(cmds.back().flag, 0x48);
  EXPECT_EQ(cmds.back().x, 0.0f);
  driver->set_velocity_setpoint({1.0, 1.0, 1.0, 0.0});
  run_for(20 * kMs);
  EXPECT_FLOAT_EQ(peer.movement_commands().back().y, -1.0f);
  EXPECT_FLOAT_EQ(peer.movement_commands().back().z, 1.0f);  // vertical commands are up-positive
}

TEST_F(N1DriverTest, NoSetpointsWithoutControl) {
  options.obtain_control_on_start = false;
  make_driver();
  ASSERT_TRUE(run_until([&] { return driver->link_state() == LinkState::kStreaming; }, 2'000 * kMs));
  for (int i = 0; i < 100; ++i) {
    driver->set_attitude_setpoint({0.0, 0.0, 28.4, 0.0});
    step();
  }
  EXPECT_EQ(peer.count(n1::cmd::kControlAuthority), 0u);
  EXPECT_EQ(peer.count(n1::cmd::kMovementControl), 0u);
  driver->request_control();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 500 * kMs));
}

TEST_F(N1DriverTest, ReleaseControlTakesTwoRequestsAndIsNotReRequested) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  const size_t before = peer.count(n1::cmd::kControlAuthority);
  driver->release_control();
  ASSERT_TRUE(run_until([&] { return driver->authority_state() == AuthorityState::kNoAuthority; }, 500 * kMs));
  EXPECT_EQ(peer.count(n1::cmd::kControlAuthority), before + 2);  // "in progress" then "released"
  EXPECT_NE(driver->status().text.find("control released"), std::string::npos) << driver->status().text;
  run_for(5'000 * kMs);
  EXPECT_EQ(peer.count(n1::cmd::kControlAuthority), before + 2);
}

TEST_F(N1DriverTest, TasksReportTheirAck) {
  make_driver();
  std::vector<TaskResult> results;
  auto record = [&](const TaskResult& r) { results.push_back(r); };
  // Not in control yet: refused locally, at once.
  EXPECT_FALSE(driver->request_task(N1Task::kTakeOff, record));
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].outcome, TaskOutcome::kNotInControl);

  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  EXPECT_TRUE(driver->request_task(N1Task::kTakeOff, record));
  EXPECT_FALSE(driver->request_task(N1Task::kLand, record));  // busy until the ACK
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[1].outcome, TaskOutcome::kBusy);
  ASSERT_TRUE(run_until([&] { return results.size() == 3; }, 200 * kMs));
  EXPECT_EQ(results[2].task, N1Task::kTakeOff);
  EXPECT_EQ(results[2].outcome, TaskOutcome::kStarted);
  EXPECT_EQ(results[2].code, 2);
  const auto task = [&] {
    for (const auto& f : peer.frames) {
      if (f.id == n1::cmd::kTask) return *n1::decode<n1::TaskRequest>(f.data);
    }
    return n1::TaskRequest{};
  }();
  EXPECT_EQ(task.task, 4);

  peer.task_code = 1;
  EXPECT_TRUE(driver->request_task(N1Task::kLand, record));
  ASSERT_TRUE(run_until([&] { return results.size() == 4; }, 200 * kMs));
  EXPECT_EQ(results[3].task, N1Task::kLand);
  EXPECT_EQ(results[3].outcome, TaskOutcome::kFailed);
  EXPECT_EQ(results[3].code, 1);
}

TEST_F(N1DriverTest, TelemetryOfAKnownBroadcast) {
  // Vehicle rolled 10 deg right and pitched 5 deg nose-up (FRD), heading 30 deg east of north.
  const double roll = 10.0 * kRadPerDeg, pitch = 5.0 * kRadPerDeg, yaw = 30.0 * kRadPerDeg;
  const Eigen::Quaterniond q_n_d = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  n1::Broadcast& b = peer.broadcast_template;
  b.attitude = n1::QuaternionItem{float(q_n_d.w()), float(q_n_d.x()), float(q_n_d.y()), float(q_n_d.z())};
  b.acceleration = n1::Vector3fItem{0.1f, 0.2f, -9.8f};
  b.velocity = n1::VelocityItem{1.0f, 2.0f, 3.0f, 1};
  b.angular_rate_radps = n1::Vector3fItem{0.01f, 0.02f, 0.03f};
  b.position = n1::PositionItem{0.83, 0.15, 420.5f, 1.25f, 5};
  b.remote_control = n1::RemoteControlItem{100, -200, 300, 400, n1::kRcModeF, -1000};
  b.flight_status = 3;
  b.battery_pct = 77;
  make_driver();
  ASSERT_TRUE(run_until([&] { return driver->telemetry().sequence >= 3; }, 2'000 * kMs));
  const N1Telemetry& t = driver->telemetry();
  EXPECT_EQ(t.stamp_ns, clock.now_ns());  // received in this step
  EXPECT_EQ(t.presence, 0x0FFF);
  EXPECT_TRUE(t.time_valid && t.attitude_valid && t.velocity_valid && t.rc_valid && t.battery_valid);
  EXPECT_NEAR(t.q_n_d.angularDistance(q_n_d), 0.0, 1e-6);
  // Paper frames: roll keeps its sign, pitch and yaw flip.
  EXPECT_NEAR(t.euler_w_b_rad.x(), roll, 1e-6);
  EXPECT_NEAR(t.euler_w_b_rad.y(), -pitch, 1e-6);
  EXPECT_NEAR(t.euler_w_b_rad.z(), -yaw, 1e-6);
  EXPECT_TRUE(t.v_n_mps.isApprox(Eigen::Vector3d(1, 2, 3), 1e-6));
  EXPECT_TRUE(t.v_w_mps.isApprox(Eigen::Vector3d(1, -2, -3), 1e-6));
  EXPECT_TRUE(t.w_b_radps.isApprox(Eigen::Vector3d(0.01, -0.02, -0.03), 1e-6));
  EXPECT_TRUE(t.acc_zup.isApprox(Eigen::Vector3d(0.1, -0.2, 9.8), 1e-6));
  EXPECT_DOUBLE_EQ(t.latitude_rad, 0.83);
  EXPECT_FLOAT_EQ(static_cast<float>(t.height_m), 1.25f);
  EXPECT_EQ(t.position_health, 5);
  EXPECT_EQ(t.rc_pitch, -200);
  EXPECT_EQ(t.rc_gear, -1000);
  EXPECT_TRUE(t.rc_mode_f);
  EXPECT_EQ(t.flight_status, 3);
  EXPECT_EQ(t.battery_pct, 77);
  EXPECT_EQ(t.mag_z, 3);
}

TEST_F(N1DriverTest, LinkHealthWithGarbageAndGaps) {
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs));
  run_for(1'000 * kMs);
  const N1LinkHealth h0 = driver->link_health();
  EXPECT_DOUBLE_EQ(h0.broadcast_rate_hz, 50.0);
  EXPECT_EQ(h0.broadcast_gaps, 0u);
  EXPECT_EQ(h0.crc16_errors + h0.crc32_errors, 0u);

  std::mt19937 rng(42);
  std::uniform_int_distribution<int> byte(0, 255);
  const uint64_t seq0 = driver->telemetry().sequence;
  int skipped = 0;
  uint64_t garbage_bytes = 0;
  for (int i = 0; i < 400; ++i) {  // 1 s
    if (i % 8 == 3) {
      // Random garbage, sometimes with SOF bytes, between broadcasts.
      std::vector<uint8_t> junk(20 + i % 30);
      for (auto& c : junk) c = static_cast<uint8_t>(byte(rng));
      junk[0] = 0xAA;
      peer.inject(junk);
      garbage_bytes += junk.size();
    }
    if (i == 100 || i == 200 || i == 300) {
      peer.skip_broadcast_slot();
      ++skipped;
    }
    step();
  }
  // A corrupt broadcast: a byte flipped in the DATA (CRC32 fails).
  peer.broadcasting = false;
  peer.send_broadcast();
  n1::Bytes bad = peer.take_output(clock.now_ns());
  bad[30] ^= 0xFF;
  peer.inject(bad);
  step();
  peer.broadcasting = true;
  run_for(100 * kMs);

  const N1LinkHealth& h = driver->link_health();
  EXPECT_EQ(h.broadcast_gaps, static_cast<uint64_t>(skipped));
  EXPECT_GE(h.crc32_errors, 1u);
  EXPECT_GT(h.crc16_errors + h.crc32_errors + h.invalid_headers, 0u);
  EXPECT_GE(h.discarded_bytes, garbage_bytes);
  // Every valid broadcast still decoded: 50 per second minus the skipped slots.
  EXPECT_GE(driver->telemetry().sequence - seq0, 50u + 5u - skipped - 1u);
  EXPECT_EQ(driver->link_state(), LinkState::kStreaming);
  EXPECT_EQ(driver->authority_state(), AuthorityState::kInControl);
  // 50 slots per second less 3 skipped and 1 corrupt frame in the last second: 46 valid per
  // second, as the mean inter-arrival rate over the window.
  EXPECT_NEAR(h.broadcast_rate_hz, 46.0, 1.0);
  EXPECT_LE(h.last_broadcast_age_ns, 20 * kMs);
  EXPECT_GT(h.rx_bytes, 0u);
  EXPECT_GT(h.tx_bytes, 0u);
  EXPECT_EQ(h.frames_sent, peer.frames.size());
}

TEST_F(N1DriverTest, EncryptedLinkAfterActivation) {
  options.encryption = true;
  peer.cipher = std::make_unique<n1::Aes256Ecb>(*n1::parse_app_key(options.app_key_hex));
  make_driver();
  ASSERT_TRUE(run_until([&] { return in_control_and_streaming(); }, 2'000 * kMs)) << driver->status().text;
  // Version, activation and frequency went plain; control authority encrypted (ENC = 1).
  bool saw_encrypted = false;
  for (const auto& f : peer.frames) {
    const bool plain_only = n1::never_encrypted(f.id);
    EXPECT_EQ(f.header.enc == n1::Encryption::kAes256, !plain_only) << n1::command_name(f.id);
    saw_encrypted |= f.header.enc == n1::Encryption::kAes256;
  }
  EXPECT_TRUE(saw_encrypted);
  driver->set_attitude_setpoint({0.0, 0.0, 28.4, 0.0});
  run_for(40 * kMs);
  ASSERT_FALSE(peer.movement_commands().empty());
  EXPECT_NEAR(peer.movement_commands().back().z, 8.945 + 0.7389 * 28.4, 1e-4);
}

}  // namespace
}  // namespace kestrel::daemon
