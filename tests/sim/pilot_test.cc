// The simulated remote-control pilot (sim/pilot): it flies the identification excitation on the
// sticks in A, keeps the vehicle near where it began, gives the switch back, stops safely, and the
// attitude it produces carries the hidden stick scale that calib/sysid recovers.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "calib/sysid/sysid.h"
#include "sim/pilot/pilot.h"
#include "sim/vehicle/vehicle.h"

namespace kestrel::sim {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

Scenario hovering(double full_stick_deg) {
  Scenario s;
  s.seed = 5;
  s.initial.position_w_m = Eigen::Vector3d(1.0, -2.0, 2.0);
  s.n1.stick_full_attitude_deg = full_stick_deg;
  s.quirks.dead_zone_enabled = false;
  s.validate();
  return s;
}

PilotOptions short_excitation() {
  PilotOptions o;
  o.excitation.doublet_half_widths_s = {0.3, 0.6};
  o.excitation.chirp_duration_s = 6.0;
  o.excitation.rest_s = 1.0;
  o.settle_s = 1.0;
  return o;
}

// GIVEN a hovering vehicle whose N1 maps full stick to 27 deg (not the nominal 30)
// WHEN the pilot flies the excitation on roll, pitch and yaw
// THEN the switch is in A throughout and back in F at the end, the vehicle stays near where it
//      began (1.5 m horizontally, 0.3 m in height), and the stick scale fitted to the recorded
//      sticks and attitude, through the true attitude model, is 27 deg within 2 % (and the yaw
//      stick's full-stick rate times the yaw gain within 2 %)
TEST(SimPilot, FliesTheExcitationInAAndTheStickScaleIsRecoverable) {
  const Scenario sc = hovering(27.0);
  SimVehicle v(sc);
  v.run_for_s(0.5);
  SimPilot pilot;
  const Eigen::Vector3d p0 = v.truth().p_w_b_m;
  ASSERT_FALSE(pilot.start(short_excitation(), v.truth())) << "refused";
  EXPECT_TRUE(pilot.start(short_excitation(), v.truth()).has_value()) << "a second start must be refused";
  calib::sysid::Series roll, pitch, yaw;
  roll.dt_s = pitch.dt_s = yaw.dt_s = 0.01;
  double max_dist_m = 0.0, max_dz_m = 0.0;
  bool always_a = true;
  int steps = 0;
  while (pilot.active() && steps < 400 * 200) {
    pilot.step(v);
    if (pilot.active()) always_a = always_a && v.mode_switch() == ModeSwitch::kA;
    if (steps % 4 == 0) {  // 100 Hz, as the fit's series
      const TrueState t = v.truth();
      const RcSticks& rc = v.flight_controller().rc_sticks();
      roll.u.push_back(rc.roll * 660.0 + 1024.0);
      roll.y.push_back(t.roll_rad);
      pitch.u.push_back(rc.pitch * 660.0 + 1024.0);
      pitch.y.push_back(t.pitch_rad);
      yaw.u.push_back(-rc.yaw);
      yaw.y.push_back(t.w_b_radps.z());
      max_dist_m = std::max(max_dist_m, (t.p_w_b_m - p0).head<2>().norm());
      max_dz_m = std::max(max_dz_m, std::abs(t.p_w_b_m.z() - p0.z()));
    }
    v.step();
    ++steps;
  }
  EXPECT_EQ(pilot.phase(), SimPilot::Phase::kDone);
  EXPECT_TRUE(always_a);
  EXPECT_EQ(v.mode_switch(), ModeSwitch::kF);
  const nlohmann::json st = pilot.status();
  std::printf("pilot: %.1f s flown of %.1f s, max horizontal excursion %.3f m, height %.3f m\n",
              st["elapsed_s"].get<double>(), st["total_s"].get<double>(), max_dist_m, max_dz_m);
  EXPECT_NEAR(st["elapsed_s"].get<double>(), st["total_s"].get<double>(), 0.05);
  EXPECT_LT(max_dist_m, 1.5);  // measured 1.05 m (the chirp's slow start at 0.15 Hz)
  EXPECT_LT(max_dz_m, 0.3);
  calib::sysid::SecondOrderFit att;
  att.natural_frequency_radps = sc.vehicle.attitude_natural_frequency_radps;
  att.damping = sc.vehicle.attitude_damping;
  att.gain = sc.vehicle.attitude_gain;
  {
    const calib::sysid::FirstOrderFit f = calib::sysid::fit_first_order(yaw);
    std::printf("yaw: full stick x gain %.3f deg/s (truth %.2f), tau %.3f s, VAF %.2f %%\n", f.gain * kRadToDeg,
                sc.n1.stick_full_yaw_rate_degps * sc.vehicle.yaw_rate_gain, f.time_constant_s, f.quality.vaf_pct);
    EXPECT_NEAR(f.gain * kRadToDeg, sc.n1.stick_full_yaw_rate_degps * sc.vehicle.yaw_rate_gain,
                0.02 * sc.n1.stick_full_yaw_rate_degps);
  }
  for (const auto& [name, s] : {std::pair{"roll", &roll}, {"pitch", &pitch}}) {
    const calib::sysid::StickScaleFit f = calib::sysid::fit_stick_scale(*s, att);
    std::printf("%s: full stick %.3f deg (truth 27.0), VAF %.2f %%\n", name, f.full_stick_rad * kRadToDeg,
                f.quality.vaf_pct);
    EXPECT_NEAR(f.full_stick_rad * kRadToDeg, 27.0, 0.02 * 27.0) << name;
    EXPECT_GT(f.quality.vaf_pct, 95.0) << name;
  }
}

// GIVEN the pilot flying the excitation
// WHEN it is stopped, or the vehicle sinks below the minimum height
// THEN the sticks are centred and the switch goes back to F at once, with the reason
TEST(SimPilot, StopsSafelyOnRequestAndOnTheHeightLimit) {
  SimVehicle v(hovering(30.0));
  v.run_for_s(0.5);
  SimPilot pilot;
  ASSERT_FALSE(pilot.start(short_excitation(), v.truth()));
  for (int i = 0; i < 400 * 3; ++i) {
    pilot.step(v);
    v.step();
  }
  EXPECT_EQ(v.mode_switch(), ModeSwitch::kA);
  pilot.stop("test");
  pilot.step(v);
  EXPECT_EQ(v.mode_switch(), ModeSwitch::kF);
  EXPECT_EQ(v.flight_controller().rc_sticks().roll, 0.0);
  EXPECT_EQ(pilot.status()["stop_reason"], "test");

  PilotOptions high = short_excitation();
  high.min_height_m = 2.5;  // above the hover: stops at the first step
  SimPilot p2;
  EXPECT_TRUE(p2.start(high, v.truth()).has_value()) << "below the minimum height: refused";
  high.min_height_m = 1.9;
  ASSERT_FALSE(p2.start(high, v.truth()));
  v.set_mode_switch(ModeSwitch::kA);
  RcSticks down;
  down.throttle = -0.5;  // the vehicle sinks (a stand-in for anything that brings it down)
  for (int i = 0; i < 400 * 5 && p2.active(); ++i) {
    p2.step(v);
    if (p2.active()) v.set_rc_sticks(down);
    v.step();
  }
  EXPECT_EQ(p2.phase(), SimPilot::Phase::kStopped);
  EXPECT_EQ(v.mode_switch(), ModeSwitch::kF);
  EXPECT_NE(p2.status()["stop_reason"].get<std::string>().find("height"), std::string::npos);
}

TEST(SimPilot, CommandsAndBadOptionsSayWhatIsWrong) {
  SimVehicle ground(Scenario{});
  SimPilot pilot;
  auto reply = [&](const std::string& line) { return nlohmann::json::parse(handle_pilot_command(line, pilot, ground.truth())); };
  EXPECT_EQ(reply("pilot")["phase"], "idle");
  EXPECT_NE(reply("pilot excite")["error"].get<std::string>().find("must be flying"), std::string::npos);
  EXPECT_NE(reply("pilot excite axes=roll,heave")["error"].get<std::string>().find("'heave'"), std::string::npos);
  EXPECT_NE(reply("pilot excite amplitude=2")["error"].get<std::string>().find("amplitude"), std::string::npos);
  EXPECT_NE(reply("pilot excite chirp_s=x")["error"].get<std::string>().find("'x' is not a number"), std::string::npos);
  EXPECT_NE(reply("pilot excite colour=red")["error"].get<std::string>().find("'colour': unknown"), std::string::npos);
  EXPECT_NE(reply("pilot stop")["error"].get<std::string>().find("no manoeuvre"), std::string::npos);
  EXPECT_NE(reply("pilot dance")["error"].get<std::string>().find("unknown 'dance'"), std::string::npos);
  const PilotOptions o = parse_pilot_options({"axes=yaw,roll", "amplitude=0.2", "doublets=0.5", "return=P"});
  ASSERT_EQ(o.axes.size(), 2u);
  EXPECT_EQ(o.axes[0], PilotAxis::kYaw);
  EXPECT_DOUBLE_EQ(o.excitation.amplitude, 0.2);
  EXPECT_EQ(o.excitation.doublet_half_widths_s.size(), 1u);
  EXPECT_EQ(o.return_mode, ModeSwitch::kP);
}

}  // namespace
}  // namespace kestrel::sim
