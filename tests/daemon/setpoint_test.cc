// Setpoint conversion: frames, signs, thrust map and clamping to the N1's limits.
#include "daemon/n1_driver/setpoint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "common/n1/commands.h"
#include "common/n1/frame.h"

namespace kestrel::daemon {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

TEST(Setpoint, FlagsAreTheProtocolsBytes) {
  EXPECT_EQ(kFlagAttitudeThrust, 0x2A);
  EXPECT_EQ(kFlagVelocityGround, 0x48);
}

// n1-protocol.md's example frame: roll 5 deg, pitch -3 deg, thrust 42.5 %, yaw rate 10 deg/s (FRD).
// In the paper's FLU body frame that is roll 5 deg, pitch +3 deg, yaw rate -10 deg/s.
TEST(Setpoint, ExampleFrameSigns) {
  N1DriverOptions options;
  AttitudeThrustSetpoint sp;
  sp.roll_rad = 5.0 * kRadPerDeg;
  sp.pitch_rad = 3.0 * kRadPerDeg;
  sp.yaw_rate_radps = -10.0 * kRadPerDeg;
  sp.thrust_N = (42.5 - 8.945) / 0.7389;
  ClampFlags clamped;
  const MovementCommand cmd = attitude_command(sp, options, &clamped);
  EXPECT_EQ(cmd.flag, 0x2A);
  EXPECT_FLOAT_EQ(cmd.x, 5.0f);
  EXPECT_FLOAT_EQ(cmd.y, -3.0f);
  EXPECT_FLOAT_EQ(cmd.z, 42.5f);
  EXPECT_FLOAT_EQ(cmd.yaw, 10.0f);
  EXPECT_FALSE(clamped.any());
}

// The same setpoint, encoded as a session-0 frame with SEQ 0x42, is n1-protocol.md's example byte
// for byte.
TEST(Setpoint, ExampleFrameBytes) {
  AttitudeThrustSetpoint sp;
  sp.roll_rad = 5.0 * kRadPerDeg;
  sp.pitch_rad = 3.0 * kRadPerDeg;
  sp.yaw_rate_radps = -10.0 * kRadPerDeg;
  sp.thrust_N = (42.5 - 8.945) / 0.7389;
  const MovementCommand cmd = attitude_command(sp, N1DriverOptions{});
  n1::MovementControl mc;
  mc.flag = cmd.flag;
  mc.x = cmd.x;
  mc.y = cmd.y;
  mc.z = cmd.z;
  mc.yaw = cmd.yaw;
  const n1::DataBuffer data = n1::encoded(mc);
  const auto frame = n1::encode_frame(n1::FrameParams{0, false, 0x42}, data.bytes());
  ASSERT_TRUE(frame.ok()) << frame.message();
  const std::vector<uint8_t> expected = {0xaa, 0x23, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x42, 0x00, 0x47, 0x1f,
                                         0x01, 0x03, 0x2a, 0x00, 0x00, 0xa0, 0x40, 0x00, 0x00, 0x40, 0xc0, 0x00,
                                         0x00, 0x2a, 0x42, 0x00, 0x00, 0x20, 0x41, 0x1b, 0x7f, 0x76, 0x00};
  EXPECT_EQ(*frame, expected);
}

TEST(Setpoint, ThrustMapOfTheFlownVehicle) {
  N1DriverOptions options;
  EXPECT_DOUBLE_EQ(thrust_pct_from_N(0.0, options), 8.945);
  // Hover at about 28.4 N is 29.93 %.
  EXPECT_NEAR(thrust_pct_from_N(28.4, options), 8.945 + 0.7389 * 28.4, 1e-12);
  EXPECT_NEAR(thrust_N_from_mass_normalised(9.81, options), 2.895 * 9.81, 1e-12);
  // Different coefficients from the options are used.
  options.thrust_offset_pct = 10.0;
  options.thrust_gain_pct_per_N = 1.0;
  EXPECT_DOUBLE_EQ(thrust_pct_from_N(20.0, options), 30.0);
}

TEST(Setpoint, ClampsToTheAutopilotLimits) {
  N1DriverOptions options;
  AttitudeThrustSetpoint sp;
  sp.roll_rad = 40.0 * kRadPerDeg;
  sp.pitch_rad = 40.0 * kRadPerDeg;
  sp.yaw_rate_radps = 150.0 * kRadPerDeg;
  sp.thrust_N = 200.0;  // 156.7 %
  ClampFlags clamped;
  MovementCommand cmd = attitude_command(sp, options, &clamped);
  EXPECT_FLOAT_EQ(cmd.x, 30.0f);
  EXPECT_FLOAT_EQ(cmd.y, -30.0f);
  EXPECT_FLOAT_EQ(cmd.yaw, -100.0f);
  EXPECT_FLOAT_EQ(cmd.z, 100.0f);
  EXPECT_TRUE(clamped.roll && clamped.pitch && clamped.yaw_rate && clamped.thrust);

  sp.roll_rad = -40.0 * kRadPerDeg;
  sp.thrust_N = 0.0;  // 8.945 % -> 10 %
  cmd = attitude_command(sp, options, &clamped);
  EXPECT_FLOAT_EQ(cmd.x, -30.0f);
  EXPECT_FLOAT_EQ(cmd.z, 10.0f);
  EXPECT_TRUE(clamped.thrust);

  // Just inside: nothing clamped.
  sp = {};
  sp.roll_rad = 29.9 * kRadPerDeg;
  sp.thrust_N = 28.4;
  cmd = attitude_command(sp, options, &clamped);
  EXPECT_NEAR(cmd.x, 29.9f, 1e-5);
  EXPECT_FALSE(clamped.any());

  // Tighter limits from the options (the controller's 28 deg).
  options.max_tilt_deg = 28.0;
  sp.roll_rad = 29.9 * kRadPerDeg;
  cmd = attitude_command(sp, options, &clamped);
  EXPECT_FLOAT_EQ(cmd.x, 28.0f);
  EXPECT_TRUE(clamped.roll);
}

TEST(Setpoint, VelocityInTheGroundFrameNed) {
  N1DriverOptions options;
  VelocitySetpoint sp;
  sp.vx_w_mps = 1.0;   // north
  sp.vy_w_mps = 2.0;   // west -> east -2
  sp.vz_w_mps = 0.5;   // up -> +0.5 (vertical commands are up-positive)
  sp.yaw_rate_radps = 0.1;
  ClampFlags clamped;
  MovementCommand cmd = velocity_command(sp, options, &clamped);
  EXPECT_EQ(cmd.flag, 0x48);
  EXPECT_FLOAT_EQ(cmd.x, 1.0f);
  EXPECT_FLOAT_EQ(cmd.y, -2.0f);
  EXPECT_FLOAT_EQ(cmd.z, 0.5f);
  EXPECT_NEAR(cmd.yaw, -0.1 * 180.0 / std::numbers::pi, 1e-5);
  EXPECT_FALSE(clamped.any());

  // 12 m/s at 3-4-5 direction -> 10 m/s keeping direction; 6 m/s up -> 4.
  sp = {};
  sp.vx_w_mps = 7.2;
  sp.vy_w_mps = -9.6;
  sp.vz_w_mps = 6.0;
  cmd = velocity_command(sp, options, &clamped);
  EXPECT_NEAR(cmd.x, 6.0f, 1e-5);
  EXPECT_NEAR(cmd.y, 8.0f, 1e-5);
  EXPECT_FLOAT_EQ(cmd.z, 4.0f);
  EXPECT_TRUE(clamped.horizontal_speed && clamped.vertical_speed);
}

}  // namespace
}  // namespace kestrel::daemon
