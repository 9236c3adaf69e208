// The position-control stage in a closed loop with the simulated vehicle, in process: the
// simulator's physics and N1 model at 400 Hz, its ground truth as the odometry (as kestreld
// --odometry sim-truth has it), the stage at 50 Hz, its setpoints through the driver's 0x2A
// conversion straight into the N1 model (no serial link: tests/closedloop/goto_hil_test.cc flies
// the real programs). Seeded scenarios, no wall clock: deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "daemon/control/disturbance_observer.h"
#include "daemon/control/nmpc_options.h"
#include "daemon/flight/position_controller.h"
#include "daemon/n1_driver/n1_driver_options.h"
#include "daemon/n1_driver/setpoint.h"
#include "sim/truth/truth_of_vehicle.h"
#include "sim/vehicle/scenario.h"
#include "sim/vehicle/vehicle.h"

namespace kestrel::flight {
namespace {

std::string source_path(const std::string& rel) { return std::string(KESTREL_SOURCE_DIR) + "/" + rel; }

constexpr int kStepsPerControl = 8;  // 400 Hz physics, 50 Hz control

struct Loop {
  explicit Loop(const std::string& scenario_file, const Eigen::Vector3d& start_w_m)
      : scenario(load(scenario_file, start_w_m)),
        vehicle(scenario, 0),
        driver(daemon::load_n1_driver_options(source_path("config/n1_driver.yaml"))),
        controller(control::load_nmpc_options(source_path("config/nmpc.yaml")),
                   control::load_disturbance_observer_options(source_path("config/disturbance_observer.yaml")),
                   load_actuator_calibration(source_path("config/calibration/m100_sim.yaml")),
                   load_flight_options(source_path("config/flight.yaml")), driver) {
    vehicle.set_onboard_in_control(true);
  }
  static sim::Scenario load(const std::string& file, const Eigen::Vector3d& start) {
    sim::Scenario s = sim::load_scenario(source_path(file));
    s.initial.position_w_m = start;
    return s;
  }
  Odometry odometry() const {
    const sim::TruthSample t = sim::truth_sample(vehicle);
    Odometry o;
    o.stamp_ns = t.t_ns;
    o.p_w_b_m = t.p_w_b_m;
    o.v_w_b_mps = t.v_w_b_mps;
    o.q_w_b = t.q_w_b;
    o.w_b_radps = t.w_b_radps;
    return o;
  }
  // One control period: odometry -> stage -> N1 model, then 8 physics steps.
  void control_period() {
    controller.on_odometry(odometry());
    if (auto out = controller.step(vehicle.now_ns())) {
      const daemon::MovementCommand c = daemon::attitude_command(out->setpoint, driver, nullptr);
      vehicle.movement_control(c.flag, c.x, c.y, c.z, c.yaw, vehicle.now_ns());
    }
    for (int i = 0; i < kStepsPerControl; ++i) vehicle.step();
  }
  template <class F>
  void run_for(double s, F&& each) {
    const int n = static_cast<int>(std::lround(s / 0.02));
    for (int i = 0; i < n; ++i) {
      control_period();
      each(sim::truth_sample(vehicle));
    }
  }
  void run_for(double s) {
    run_for(s, [](const sim::TruthSample&) {});
  }

  sim::Scenario scenario;
  sim::SimVehicle vehicle;
  daemon::N1DriverOptions driver;
  PositionController controller;
};

// GIVEN the simulated M100 hovering at 1.2 m in calm indoor air (hover_indoor, seed 11), with
//       the simulator's trim and dead-zone quirks and the calibration file's compensation
// WHEN the stage holds (0, 0, 1.2) for 5 s to settle, then 20 s
// THEN the position RMS against ground truth over the 20 s is <= 0.01 m (paper, indoor hover:
//      0.013 m)
TEST(PositionLoop, HoverAtOnePointTwoMetresInCalmAirHasCentimetreRms) {
  Loop loop("sim/scenarios/hover_indoor.yaml", {0.0, 0.0, 1.2});
  const Eigen::Vector3d hold(0.0, 0.0, 1.2);
  loop.controller.hold_at(hold, 0.0, loop.vehicle.now_ns());
  loop.run_for(5.0);
  double sum2 = 0.0, sx = 0, sy = 0, sz = 0;
  int n = 0;
  loop.run_for(20.0, [&](const sim::TruthSample& t) {
    const Eigen::Vector3d e = t.p_w_b_m - hold;
    sum2 += e.squaredNorm();
    sx += e.x() * e.x();
    sy += e.y() * e.y();
    sz += e.z() * e.z();
    ++n;
  });
  const double rms = std::sqrt(sum2 / n);
  std::printf("hover 20 s (calm): position RMS %.4f m (x %.4f, y %.4f, z %.4f)\n", rms,
              std::sqrt(sx / n), std::sqrt(sy / n), std::sqrt(sz / n));
  EXPECT_LE(rms, 0.01);
}

// GIVEN the vehicle holding at (0, 0, 1.2) in calm air
// WHEN it is sent to (2, 0, 1.2) (a 2 m step, shaped by the goto trajectory)
// THEN it gets within 0.1 m and reports the goal reached, with an overshoot <= 0.1 m
TEST(PositionLoop, TwoMetreStepReachesWithinTenCentimetresWithBoundedOvershoot) {
  Loop loop("sim/scenarios/hover_indoor.yaml", {0.0, 0.0, 1.2});
  loop.controller.hold_at({0.0, 0.0, 1.2}, 0.0, loop.vehicle.now_ns());
  loop.run_for(3.0);
  std::string why;
  ASSERT_TRUE(loop.controller.go_to({2.0, 0.0, 1.2}, 0.0, loop.vehicle.now_ns(), &why)) << why;
  double max_x = -1e9, reached_s = -1, t = 0;
  loop.run_for(12.0, [&](const sim::TruthSample& s) {
    t += 0.02;
    max_x = std::max(max_x, s.p_w_b_m.x());
    if (reached_s < 0 && loop.controller.goal_reached(loop.vehicle.now_ns())) reached_s = t;
  });
  const sim::TruthSample end = sim::truth_sample(loop.vehicle);
  const double final_error = (end.p_w_b_m - Eigen::Vector3d(2.0, 0.0, 1.2)).norm();
  std::printf("2 m step: reached (settled) after %.2f s, final error %.4f m, overshoot %.4f m\n",
              reached_s, final_error, max_x - 2.0);
  EXPECT_GT(reached_s, 0.0);
  EXPECT_LE(final_error, 0.1);
  EXPECT_LE(max_x - 2.0, 0.1);
}

// GIVEN the fan condition (fan_indoor, seed 12: 11.25 m/s at the hover point)
// WHEN the vehicle holds at (0, 0, 1.2) in the jet for 20 s
// THEN over the last 5 s the observer's horizontal force estimate (on the model mass) is within
//      10 % of the simulated mean air force, and the hover error stays small (RMS <= 0.02 m; the
//      paper's hover in the fan: 0.049 m)
TEST(PositionLoop, ObserverForceMatchesTheFanForceAndHoverStaysBounded) {
  Loop loop("sim/scenarios/fan_indoor.yaml", {0.0, 0.0, 1.2});
  const Eigen::Vector3d hold(0.0, 0.0, 1.2);
  loop.controller.hold_at(hold, 0.0, loop.vehicle.now_ns());
  loop.run_for(15.0);
  Eigen::Vector3d est = Eigen::Vector3d::Zero(), truth = Eigen::Vector3d::Zero();
  double sum2 = 0;
  int n = 0;
  loop.run_for(5.0, [&](const sim::TruthSample& s) {
    est += loop.controller.external_force_w_N();
    truth += s.air_force_w_N;
    sum2 += (s.p_w_b_m - hold).squaredNorm();
    ++n;
  });
  est /= n;
  truth /= n;
  const double rms = std::sqrt(sum2 / n);
  const double rel = (est.head<2>() - truth.head<2>()).norm() / truth.head<2>().norm();
  std::printf("fan: mean air force (%.3f, %.3f) N, observer (%.3f, %.3f) N: %.1f %% off; hover RMS %.4f m\n",
              truth.x(), truth.y(), est.x(), est.y(), 100 * rel, rms);
  EXPECT_GT(truth.head<2>().norm(), 3.0);  // the fan is really blowing
  EXPECT_LE(rel, 0.10);
  EXPECT_LE(rms, 0.02);
}

// GIVEN the vehicle sent on the 2 m step in calm air, the stage fed odometry every physics step
// WHEN besides its 50 Hz steps it steps at once on every "camera pose" (30 Hz, step_now), the
//      setpoint applied when computed
// THEN the periodic steps restart a period after each extra one (every step within 20 ms of the
//      previous, about 60 steps a second), and the flight is as good as on the 50 Hz steps alone:
//      reached, final error <= 0.1 m, overshoot <= 0.1 m, hover RMS afterwards <= 0.01 m
TEST(PositionLoop, ExtraStepsOnCameraPosesKeepTheScheduleAndTheFlight) {
  Loop loop("sim/scenarios/hover_indoor.yaml", {0.0, 0.0, 1.2});
  loop.controller.hold_at({0.0, 0.0, 1.2}, 0.0, loop.vehicle.now_ns());
  loop.run_for(3.0);
  std::string why;
  ASSERT_TRUE(loop.controller.go_to({2.0, 0.0, 1.2}, 0.0, loop.vehicle.now_ns(), &why)) << why;
  const int64_t start_ns = loop.vehicle.now_ns();
  int64_t next_pose_ns = start_ns, last_step_ns = -1, max_gap_ns = 0;
  int steps = 0, extra = 0;
  double max_x = -1e9, sum2 = 0.0;
  int n = 0;
  bool reached = false;
  const int64_t end_ns = start_ns + 20'000'000'000LL;
  while (loop.vehicle.now_ns() < end_ns) {
    const int64_t now = loop.vehicle.now_ns();
    loop.controller.on_odometry(loop.odometry());
    const bool pose = now >= next_pose_ns;
    if (pose) next_pose_ns += 33'333'333;
    if (auto out = pose ? loop.controller.step_now(now) : loop.controller.step(now)) {
      const daemon::MovementCommand c = daemon::attitude_command(out->setpoint, loop.driver, nullptr);
      loop.vehicle.movement_control(c.flag, c.x, c.y, c.z, c.yaw, now);
      if (last_step_ns >= 0) max_gap_ns = std::max(max_gap_ns, now - last_step_ns);
      last_step_ns = now;
      ++steps;
      extra += pose;
    }
    loop.vehicle.step();
    const sim::TruthSample t = sim::truth_sample(loop.vehicle);
    max_x = std::max(max_x, t.p_w_b_m.x());
    reached = reached || loop.controller.goal_reached(loop.vehicle.now_ns());
    if (loop.vehicle.now_ns() >= end_ns - 5'000'000'000LL) {
      sum2 += (t.p_w_b_m - Eigen::Vector3d(2.0, 0.0, 1.2)).squaredNorm();
      ++n;
    }
  }
  const sim::TruthSample end = sim::truth_sample(loop.vehicle);
  const double final_error = (end.p_w_b_m - Eigen::Vector3d(2.0, 0.0, 1.2)).norm();
  const double rms = std::sqrt(sum2 / n);
  std::printf("2 m step with steps on 30 Hz poses: %d steps in 20 s (%d on poses), largest gap %.1f ms, "
              "final error %.4f m, overshoot %.4f m, last 5 s RMS %.4f m\n",
              steps, extra, max_gap_ns * 1e-6, final_error, max_x - 2.0, rms);
  EXPECT_LE(max_gap_ns, 20'000'000);
  EXPECT_GE(extra, 590);
  EXPECT_GE(steps, 20 * 55);
  EXPECT_LE(steps, 20 * 70);
  EXPECT_TRUE(reached);
  EXPECT_LE(final_error, 0.1);
  EXPECT_LE(max_x - 2.0, 0.1);
  EXPECT_LE(rms, 0.01);
}

// GIVEN the stage holding
// WHEN the odometry stops (no new sample for longer than odometry_timeout_s)
// THEN it stops producing setpoints and reports the odometry stale
TEST(PositionLoop, StaleOdometryProducesNoSetpoint) {
  Loop loop("sim/scenarios/hover_indoor.yaml", {0.0, 0.0, 1.2});
  loop.controller.hold_at({0.0, 0.0, 1.2}, 0.0, loop.vehicle.now_ns());
  loop.run_for(1.0);
  EXPECT_TRUE(loop.controller.odometry_fresh(loop.vehicle.now_ns()));
  for (int i = 0; i < 48; ++i) loop.vehicle.step();  // 120 ms without odometry
  EXPECT_FALSE(loop.controller.odometry_fresh(loop.vehicle.now_ns()));
  EXPECT_FALSE(loop.controller.step(loop.vehicle.now_ns()).has_value());
}

}  // namespace
}  // namespace kestrel::flight
