// The failsafes' decisions on synthetic inputs: GIVEN a flying vehicle, WHEN a condition holds
// for a while, THEN the configured response, its escalation, the latch and the command gate.
#include <gtest/gtest.h>

#include "common/time/clock.h"
#include "daemon/safety/safety_monitor.h"

namespace kestrel::safety {
namespace {

using time::kNsPerMs;
using time::kNsPerS;

SafetyInputs flying(int64_t now_ns) {
  SafetyInputs in;
  in.now_ns = now_ns;
  in.airborne = true;
  in.on_ground = false;
  in.autopilot_link_up = true;
  in.link_state = "streaming";
  in.in_control = true;
  in.control_wanted = true;
  in.authority_state = "in_control";
  in.rc_valid = true;
  in.broadcast_rate_hz = 50.0;
  in.battery_valid = true;
  in.battery_pct = 80.0;
  in.attitude_valid = true;
  in.position_control = true;
  in.calibration_present = true;
  in.p_w_m = Eigen::Vector3d(1.0, 0.0, 1.2);
  in.height_m = 1.2;
  in.estimator.source = "test";
  in.estimator.initialised = true;
  in.estimator.stamp_ns = now_ns;
  in.estimator.position_std_m = 0.01;
  return in;
}

// Steps at 50 Hz from t0 for duration_s with inputs made by f(now); returns every event.
template <class F>
std::vector<FailsafeEvent> run(SafetyMonitor& m, int64_t t0, double duration_s, F f) {
  std::vector<FailsafeEvent> all;
  for (int64_t t = t0; t < t0 + time::from_s(duration_s); t += 20 * kNsPerMs) {
    for (auto& e : m.step(f(t))) all.push_back(e);
  }
  return all;
}

// GIVEN a loaded calibration that kestreld found stale (daemon/calibration/calibration_age.h)
// THEN the pre-arm checks list it, and take-off is refused with it
TEST(SafetyMonitor, StaleCalibrationFailsPrearm) {
  SafetyMonitor m{SafetyOptions{}};
  m.on_gcs_heartbeat("gcs", false, 0);
  SafetyInputs in = flying(0);
  in.calibration_problems = {"actuator calibration x.yaml is 100.0 days old"};
  m.step(in);
  const std::vector<PrearmFailure> f = m.prearm_failures();
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].category, "calibration");
  EXPECT_EQ(f[0].reason, "stale calibration: actuator calibration x.yaml is 100.0 days old");
  const auto why = m.gate(CommandIntent::kTakeOff, 0);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("stale calibration"), std::string::npos) << *why;
  in.calibration_problems.clear();
  m.step(in);
  EXPECT_TRUE(m.prearm_failures().empty());
}

TEST(SafetyMonitor, HealthyFlightRaisesNothing) {
  SafetyMonitor m{SafetyOptions{}};
  m.on_gcs_heartbeat("gcs", false, 0);
  const auto events = run(m, 0, 2.0, [&](int64_t t) {
    m.on_gcs_heartbeat("gcs", false, t);
    return flying(t);
  });
  EXPECT_TRUE(events.empty());
  EXPECT_EQ(m.state_name(), "none");
  EXPECT_TRUE(m.prearm_failures().empty());
}

TEST(SafetyMonitor, GcsLinkLostHoldsThenLandsAndWaitsForTheOperator) {
  SafetyMonitor m{SafetyOptions{}};
  m.on_gcs_heartbeat("gcs", false, 0);
  const auto events = run(m, 0, 40.0, flying);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].cause, Failsafe::kGcsLink);
  EXPECT_EQ(events[0].action, Action::kHold);
  EXPECT_NEAR(time::to_s(events[0].stamp_ns), 3.0, 0.05);
  EXPECT_EQ(events[1].action, Action::kLand);
  EXPECT_NEAR(time::to_s(events[1].stamp_ns), 30.0, 0.05);
  // Still lost: a goto is refused, land is fine.
  EXPECT_TRUE(m.gate(CommandIntent::kMove, 40 * kNsPerS).has_value());
  EXPECT_FALSE(m.gate(CommandIntent::kLand, 40 * kNsPerS).has_value());
  EXPECT_EQ(m.state_name(), "land");
  // The link returns: the latch stays until the operator's command confirms.
  m.on_gcs_heartbeat("gcs", false, 41 * kNsPerS);
  EXPECT_TRUE(m.step(flying(41 * kNsPerS)).empty());
  EXPECT_EQ(m.state_name(), "land");
  EXPECT_FALSE(m.gate(CommandIntent::kMove, 41 * kNsPerS).has_value());
  EXPECT_EQ(m.state_name(), "none");
}

TEST(SafetyMonitor, CleanGcsExitDisarms) {
  SafetyMonitor m{SafetyOptions{}};
  m.on_gcs_heartbeat("gcs", false, 0);
  m.on_gcs_heartbeat("gcs", true, kNsPerS);
  EXPECT_TRUE(run(m, 0, 10.0, flying).empty());
}

TEST(SafetyMonitor, UnhealthyEstimatorHoldsForABoundedTimeThenLands) {
  SafetyMonitor m{SafetyOptions{}};
  const int64_t frozen_ns = 2 * kNsPerS;
  const auto events = run(m, 0, 8.0, [&](int64_t t) {
    SafetyInputs in = flying(t);
    in.estimator.stamp_ns = std::min(t, frozen_ns);
    return in;
  });
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].cause, Failsafe::kEstimatorUnhealthy);
  EXPECT_EQ(events[0].action, Action::kHold);
  EXPECT_FALSE(events[0].stop_position_control);  // hold on the fused state
  EXPECT_NEAR(time::to_s(events[0].stamp_ns), 2.2, 0.05);
  EXPECT_EQ(events[1].action, Action::kLand);
  EXPECT_TRUE(events[1].stop_position_control);
  EXPECT_NEAR(time::to_s(events[1].stamp_ns), 5.2, 0.05);
}

TEST(SafetyMonitor, DivergedEstimatorLandsAtOnceWithoutIt) {
  SafetyMonitor m{SafetyOptions{}};
  const auto events = run(m, 0, 2.0, [&](int64_t t) {
    SafetyInputs in = flying(t);
    if (t >= kNsPerS) in.estimator.position_std_m = 5.0;
    return in;
  });
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].cause, Failsafe::kEstimatorDiverged);
  EXPECT_EQ(events[0].action, Action::kLand);
  EXPECT_TRUE(events[0].stop_position_control);
  EXPECT_NE(m.summary().find("diverged"), std::string::npos) << m.summary();
}

TEST(SafetyMonitor, AuthorityLossStopsAndRegainHoldsUntilTheOperator) {
  SafetyMonitor m{SafetyOptions{}};
  const auto events = run(m, 0, 6.0, [&](int64_t t) {
    SafetyInputs in = flying(t);
    if (t >= kNsPerS && t < 3 * kNsPerS) {
      in.in_control = false;
      in.authority_state = "lost";
      in.rc_mode_f = false;
    }
    return in;
  });
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].cause, Failsafe::kAuthority);
  EXPECT_TRUE(events[0].stop_position_control);
  EXPECT_NE(events[0].reason.find("out of F"), std::string::npos) << events[0].reason;
  EXPECT_EQ(m.state_name(), "autopilot_hold");
  EXPECT_FALSE(m.gate(CommandIntent::kMove, 6 * kNsPerS).has_value());  // confirmation
  EXPECT_EQ(m.state_name(), "none");
}

TEST(SafetyMonitor, BatteryEscalatesFromReturnToLand) {
  SafetyMonitor m{SafetyOptions{}};
  double pct = 35.0;
  const auto events = run(m, 0, 25.0, [&](int64_t t) {
    SafetyInputs in = flying(t);
    in.battery_pct = pct;
    pct -= 0.05;  // 2.5 %/s
    return in;
  });
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].cause, Failsafe::kBatteryLow);
  EXPECT_EQ(events[0].action, Action::kReturn);
  EXPECT_EQ(events[1].cause, Failsafe::kBatteryCritical);
  EXPECT_EQ(events[1].action, Action::kLand);
  EXPECT_TRUE(m.gate(CommandIntent::kReturn, 25 * kNsPerS).has_value());
}

TEST(SafetyMonitor, GeofenceAttitudeAndTrackingTakeTheirActions) {
  {
    SafetyMonitor m{SafetyOptions{}};
    const auto events = run(m, 0, 1.0, [&](int64_t t) {
      SafetyInputs in = flying(t);
      in.p_w_m = Eigen::Vector3d(31.0, 0.0, 2.0);
      return in;
    });
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].cause, Failsafe::kGeofence);
    EXPECT_EQ(events[0].action, Action::kLand);
  }
  {
    SafetyMonitor m{SafetyOptions{}};
    const auto events = run(m, 0, 2.0, [&](int64_t t) {
      SafetyInputs in = flying(t);
      in.roll_rad = 0.7;  // 40 deg
      return in;
    });
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].cause, Failsafe::kAttitude);
    EXPECT_NEAR(time::to_s(events[0].stamp_ns), 0.5, 0.05);
  }
  {
    SafetyMonitor m{SafetyOptions{}};
    const auto events = run(m, 0, 3.0, [&](int64_t t) {
      SafetyInputs in = flying(t);
      in.reference_p_w_m = Eigen::Vector3d(3.0, 0.0, 1.2);
      return in;
    });
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].cause, Failsafe::kTracking);
    EXPECT_EQ(events[0].action, Action::kHold);
  }
}

// GIVEN a flown mission whose geofence is a 2 m x 1 m polygon around its line, breach action hold
// WHEN the vehicle drifts out of the polygon (well inside the configured 30 m cylinder)
// THEN geofence_breach engages the mission's action (hold), naming the mission; without the
//      mission the same position raises nothing
TEST(SafetyMonitor, TheFlownMissionsGeofenceAndBreachActionApply) {
  missions::Geofence fence;
  fence.max_height_m = 3.0;
  fence.max_distance_m = 10.0;
  fence.polygon_w_m = {{-0.5, -0.5}, {2.5, -0.5}, {2.5, 0.5}, {-0.5, 0.5}};
  fence.breach_action = missions::BreachAction::kHold;
  auto drifting = [](int64_t t) {
    SafetyInputs in = flying(t);
    in.p_w_m = Eigen::Vector3d(1.0, t < kNsPerS / 2 ? 0.0 : 0.8, 1.2);
    return in;
  };
  {
    SafetyMonitor m{SafetyOptions{}};
    m.set_mission_fence(&fence, Eigen::Vector2d::Zero(), "line");
    const auto events = run(m, 0, 1.0, drifting);
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].cause, Failsafe::kGeofence);
    EXPECT_EQ(events[0].action, Action::kHold);
    EXPECT_NE(events[0].reason.find("mission 'line' fence"), std::string::npos) << events[0].reason;
    EXPECT_NEAR(time::to_s(events[0].stamp_ns), 0.5, 0.03);
  }
  {
    SafetyMonitor m{SafetyOptions{}};
    m.set_mission_fence(&fence, Eigen::Vector2d::Zero(), "line");
    m.set_mission_fence(nullptr, Eigen::Vector2d::Zero(), "");
    EXPECT_TRUE(run(m, 0, 1.0, drifting).empty());
  }
  {  // Height and distance from the mission's home.
    SafetyMonitor m{SafetyOptions{}};
    fence.polygon_w_m.clear();
    fence.breach_action = missions::BreachAction::kLand;
    m.set_mission_fence(&fence, Eigen::Vector2d(5.0, 0.0), "far");
    const auto events = run(m, 0, 0.2, [](int64_t t) { return flying(t); });  // 4 m from home: inside
    EXPECT_TRUE(events.empty());
    const auto up = run(m, kNsPerS, 0.2, [](int64_t t) {
      SafetyInputs in = flying(t);
      in.p_w_m = Eigen::Vector3d(1.0, 0.0, 3.5);
      return in;
    });
    ASSERT_EQ(up.size(), 1u);
    EXPECT_EQ(up[0].action, Action::kLand);
    EXPECT_NE(up[0].reason.find("height 3.50 m > 3.00 m"), std::string::npos) << up[0].reason;
  }
}

TEST(SafetyMonitor, NothingEngagesOnTheGround) {
  SafetyMonitor m{SafetyOptions{}};
  const auto events = run(m, 0, 2.0, [&](int64_t t) {
    SafetyInputs in = flying(t);
    in.airborne = false;
    in.on_ground = true;
    in.battery_pct = 10.0;
    return in;
  });
  EXPECT_TRUE(events.empty());
  EXPECT_TRUE(m.is_active(Failsafe::kBatteryCritical));
}

TEST(SafetyMonitor, PrearmListsEveryReason) {
  SafetyMonitor m{SafetyOptions{}};
  SafetyInputs in = flying(kNsPerS);
  in.airborne = false;
  in.on_ground = true;
  in.broadcast_rate_hz = 12.0;
  in.battery_pct = 35.0;
  in.calibration_present = false;
  in.estimator.initialised = false;
  m.step(in);
  const auto why = m.gate(CommandIntent::kTakeOff, kNsPerS);
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("pre-arm checks failed"), std::string::npos);
  EXPECT_NE(why->find("12.0 Hz < 40.0 Hz"), std::string::npos) << *why;
  EXPECT_NE(why->find("battery 35 % < 40 %"), std::string::npos) << *why;
  EXPECT_NE(why->find("no actuator calibration"), std::string::npos) << *why;
  EXPECT_NE(why->find("estimator: test not initialised"), std::string::npos) << *why;
  const std::vector<PrearmFailure> f = m.prearm_failures();
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].category, "autopilot");
  EXPECT_EQ(f[1].category, "battery");
  EXPECT_EQ(f[2].category, "calibration");
  EXPECT_EQ(f[3].category, "estimator");
}

}  // namespace
}  // namespace kestrel::safety
