// Tests of common/math/frames.h: conversions between the paper's FLU body / z-up world and the
// autopilot's FRD body / NED ground frames, and the N1 setpoint sign rules on concrete cases.
#include "common/math/frames.h"

#include <gtest/gtest.h>

#include "tests/common/math_test_util.h"

namespace kestrel::math {
namespace {

using testing::kRandomCount;
using testing::kSeed;
using testing::random_quat;

constexpr double kG_mps2 = 9.81;

TEST(Frames, FixedRotationsAreRxPi) {
  const Mat3 expected = Eigen::Vector3d(1, -1, -1).asDiagonal();
  EXPECT_EQ(R_b_d(), expected);
  EXPECT_EQ(R_w_n(), expected);
  EXPECT_LT((q_b_d().toRotationMatrix() - expected).norm(), 1e-15);
  EXPECT_LT((q_w_n().toRotationMatrix() - expected).norm(), 1e-15);
  EXPECT_LT((exp_mat(Vec3(kPi, 0, 0)) - expected).norm(), 1e-15);
}

TEST(Frames, VectorsConcrete) {
  // NED velocity 1 m/s north, 2 m/s east, 3 m/s down -> world (north, west, up).
  EXPECT_EQ(world_from_ned(Vec3(1, 2, 3)), Vec3(1, -2, -3));
  // At rest the accelerometer reads the specific force, upwards: -g along FRD z, +g along FLU z.
  EXPECT_EQ(body_from_frd(Vec3(0, 0, -kG_mps2)), Vec3(0, 0, kG_mps2));
  // A right turn (FRD yaw rate +0.2 rad/s) is a negative FLU yaw rate.
  EXPECT_EQ(body_from_frd(Vec3(0.1, 0, 0.2)), Vec3(0.1, 0, -0.2));
  for (const Vec3& v : {Vec3(1, 2, 3), Vec3(-0.5, 4, -7)}) {
    EXPECT_EQ(frd_from_body(body_from_frd(v)), v);
    EXPECT_EQ(ned_from_world(world_from_ned(v)), v);
    EXPECT_EQ(body_from_frd(v), R_b_d() * v);
    EXPECT_EQ(world_from_ned(v), R_w_n() * v);
  }
}

TEST(Frames, QuaternionRoundTripAndDefinition) {
  std::mt19937_64 rng(kSeed);
  for (int i = 0; i < kRandomCount; ++i) {
    const Quat q_n_d = random_quat(rng);
    const Quat q_w_b = q_w_b_from_q_n_d(q_n_d);
    EXPECT_GE(q_w_b.w(), 0.0);
    EXPECT_TRUE(same_rotation(q_n_d_from_q_w_b(q_w_b), q_n_d, 1e-15));
    // R_w_b = R_w_n R_n_d R_d_b.
    const Mat3 R = R_w_n() * q_n_d.toRotationMatrix() * R_b_d().transpose();
    EXPECT_LT((q_w_b.toRotationMatrix() - R).norm(), 1e-14);
    // A vector measured in d, expressed in w, either way round.
    const Vec3 v_d(0.3, -1.2, 2.0);
    EXPECT_LT((q_w_b * body_from_frd(v_d) - world_from_ned(q_n_d * v_d)).norm(), 1e-14);
  }
}

TEST(Frames, EulerSignRulesMatchQuaternionConversion) {
  std::mt19937_64 rng(kSeed + 1);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> pitch(-1.5, 1.5);
  for (int i = 0; i < kRandomCount; ++i) {
    const EulerZyx e_n_d{angle(rng), pitch(rng), angle(rng)};
    const EulerZyx e_w_b = euler_from_quat(q_w_b_from_q_n_d(quat_from_euler(e_n_d)));
    const EulerZyx rule = euler_w_b_from_euler_n_d(e_n_d);
    EXPECT_NEAR(e_w_b.roll_rad, rule.roll_rad, 1e-12);
    EXPECT_NEAR(e_w_b.pitch_rad, rule.pitch_rad, 1e-12);
    EXPECT_NEAR(wrap_pi(e_w_b.yaw_rad - rule.yaw_rad), 0.0, 1e-12);
    const EulerZyx back = euler_n_d_from_euler_w_b(rule);
    EXPECT_EQ(back.roll_rad, e_n_d.roll_rad);
    EXPECT_EQ(back.pitch_rad, e_n_d.pitch_rad);
    EXPECT_EQ(back.yaw_rad, e_n_d.yaw_rad);
  }
}

TEST(Frames, NoseUpIsNegativePitchInTheBodyFrame) {
  // Nose 5 deg up, as the autopilot reports it: positive FRD pitch.
  const Quat q_n_d = quat_from_euler({0.0, rad_from_deg(5.0), 0.0});
  EXPECT_LT((q_n_d * Vec3::UnitX()).z(), 0.0);  // forward axis points up = negative down
  const Quat q_w_b = q_w_b_from_q_n_d(q_n_d);
  EXPECT_GT((q_w_b * Vec3::UnitX()).z(), 0.0);  // forward axis points up in the z-up world
  EXPECT_NEAR(euler_from_quat(q_w_b).pitch_rad, rad_from_deg(-5.0), 1e-15);
}

TEST(Frames, HeadingEastOfNorth) {
  // Heading 30 deg east of north: NED yaw +30 deg; in the north-west-up world, yaw -30 deg.
  const Quat q_n_d = quat_from_euler({0.0, 0.0, rad_from_deg(30.0)});
  const Quat q_w_b = q_w_b_from_q_n_d(q_n_d);
  const Vec3 forward_w = q_w_b * Vec3::UnitX();
  EXPECT_NEAR(forward_w.x(), std::cos(rad_from_deg(30.0)), 1e-15);  // north
  EXPECT_NEAR(forward_w.y(), -0.5, 1e-15);                          // west < 0: east
  EXPECT_NEAR(euler_from_quat(q_w_b).yaw_rad, rad_from_deg(-30.0), 1e-15);
}

TEST(Frames, RightWingDownIsPositiveRollInBoth) {
  const Quat q_n_d = quat_from_euler({rad_from_deg(10.0), 0.0, 0.0});
  EXPECT_GT((q_n_d * Vec3::UnitY()).z(), 0.0);  // right wing (FRD +y) points down (NED +z)
  const Quat q_w_b = q_w_b_from_q_n_d(q_n_d);
  EXPECT_GT((q_w_b * Vec3::UnitY()).z(), 0.0);  // left wing (FLU +y) points up
  EXPECT_NEAR(euler_from_quat(q_w_b).roll_rad, rad_from_deg(10.0), 1e-15);
}

TEST(Frames, N1SetpointSignRules) {
  // roll_deg = roll, pitch_deg = -pitch, yawrate = -yawrate (n1-protocol.md, flag 0x2A).
  const N1AttitudeSetpoint sp =
      n1_setpoint_from_body(rad_from_deg(5.0), rad_from_deg(3.0), rad_from_deg(-10.0));
  EXPECT_NEAR(sp.roll_deg, 5.0, 1e-13);
  EXPECT_NEAR(sp.pitch_deg, -3.0, 1e-13);
  EXPECT_NEAR(sp.yawrate_dps, 10.0, 1e-13);
  // The protocol's example frame content (roll 5, pitch -3, yaw rate 10 deg/s) back to the body.
  const Vec3 body = body_from_n1_setpoint({5.0, -3.0, 10.0});
  EXPECT_NEAR(body.x(), rad_from_deg(5.0), 1e-15);
  EXPECT_NEAR(body.y(), rad_from_deg(3.0), 1e-15);
  EXPECT_NEAR(body.z(), rad_from_deg(-10.0), 1e-15);
  // Consistent with the attitude conversion: a body attitude command (roll, pitch) becomes the
  // FRD attitude with the same rotation.
  const EulerZyx cmd_w_b{0.2, -0.1, 0.0};
  const N1AttitudeSetpoint s = n1_setpoint_from_body(cmd_w_b.roll_rad, cmd_w_b.pitch_rad, 0.0);
  const EulerZyx e_n_d = euler_from_quat(q_n_d_from_q_w_b(quat_from_euler(cmd_w_b)));
  EXPECT_NEAR(rad_from_deg(s.roll_deg), e_n_d.roll_rad, 1e-14);
  EXPECT_NEAR(rad_from_deg(s.pitch_deg), e_n_d.pitch_rad, 1e-14);
  // Yaw rate in the body frame is the z body rate: omega_d = R_d_b omega_b.
  const N1AttitudeSetpoint r = n1_setpoint_from_body(0, 0, 0.5);
  EXPECT_NEAR(rad_from_deg(r.yawrate_dps), frd_from_body(Vec3(0, 0, 0.5)).z(), 1e-15);
}

}  // namespace
}  // namespace kestrel::math
