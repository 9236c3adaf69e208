// The estimator (daemon/estimation): options, the static start-up gate, the anchoring of the VIO
// frame in the world, the take-off readiness.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "common/camera/camera_model.h"
#include "daemon/estimation/estimator.h"

namespace kestrel::estimation {
namespace {

using time_ns = int64_t;
constexpr time_ns kMs = 1'000'000;

// The simulated ZR300's mount (calib/params/zr300_sim.yaml): camera looking down, x_c = -y_b.
Transform sim_T_b_v() {
  Eigen::Matrix3d R;
  R << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  return Transform(Eigen::Quaterniond(R), Eigen::Vector3d(0.1, 0.0, 0.106)) *
         Transform(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.009, 0.0, 0.0));
}

struct Rig {
  explicit Rig(EstimatorOptions options = {}, vio::VioOptions vio_options = {})
      : est(options, vio_options, fusion::FusionOptions{}, camera::zr300_fisheye_intrinsics(), T_b_v,
            Transform(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.009, 0.0, 0.0))) {}
  Transform T_b_v = sim_T_b_v();
  Eigen::Quaterniond q_w_b{Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ())};
  Estimator est;
  std::vector<uint8_t> pixels = std::vector<uint8_t>(640 * 480, 128);
  Eigen::Vector3d accel_bias_v_mps2 = Eigen::Vector3d::Zero();  // the VI IMU's (uncalibrated)

  // A still VI IMU (200 Hz) from t0 to t1; with `shake`, a gyro that swings +-0.2 rad/s at 2 Hz.
  void vi_imu(time_ns t0, time_ns t1, bool shake = false) {
    const Eigen::Vector3d f_v =
        T_b_v.rotation().conjugate() * Eigen::Vector3d(0, 0, 9.81) + accel_bias_v_mps2;
    for (time_ns t = t0; t <= t1; t += 5 * kMs) {
      vio::ImuSample s;
      s.t_ns = t;
      s.accel_mps2 = f_v;
      if (shake) s.gyro_radps = Eigen::Vector3d(0.2 * std::sin(2 * M_PI * 2.0 * t * 1e-9), 0, 0);
      est.add_vi_imu(s);
    }
  }
  void body_imu(time_ns t) {
    fusion::ImuSample u;
    u.t_ns = t;
    u.accel_b_mps2 = Eigen::Vector3d(0, 0, 9.81);
    est.add_body_imu(u, q_w_b);
  }
  std::optional<vio::FrameReport> image(time_ns t) {
    vio::ImageView v;
    v.t_ns = t;
    v.width_px = 640;
    v.height_px = 480;
    v.stride_bytes = 640;
    v.pixels = pixels.data();
    return est.add_image(v);
  }
};

// GIVEN options text with every key, and one with an unknown key / a bad value
// WHEN parsed
// THEN the values are read, errors name the key
TEST(EstimatorOptions, ParseAndErrors) {
  const EstimatorOptions o = parse_estimator_options(
      "static: {window_s: 0.5, block_s: 0.05, gyro_radps: 0.02, accel_mps2: 0.2}\n"
      "health: {min_tracked_features: 5, max_pose_age_s: 0.3, max_recent_nis: 40}\n"
      "initial_p_w_b_m: [1, 2, 0]\nbody_imu_buffer: 50\nanchor_tilt_from_autopilot: true\n"
      "vio_tilt_from_autopilot_rad: 0.003\noutput_pending_poses: true\n");
  EXPECT_DOUBLE_EQ(o.static_window_s, 0.5);
  EXPECT_DOUBLE_EQ(o.static_block_s, 0.05);
  EXPECT_EQ(o.min_tracked_features, 5);
  EXPECT_DOUBLE_EQ(o.max_recent_nis, 40.0);
  EXPECT_EQ(o.initial_p_w_b_m, Eigen::Vector3d(1, 2, 0));
  EXPECT_EQ(o.body_imu_buffer, 50);
  EXPECT_TRUE(o.anchor_tilt_from_autopilot);
  EXPECT_DOUBLE_EQ(o.vio_tilt_from_autopilot_rad, 0.003);
  EXPECT_TRUE(o.output_pending_poses);
  EXPECT_FALSE(EstimatorOptions{}.output_pending_poses);
  EXPECT_THROW(parse_estimator_options("static: {windw_s: 1}\n"), config::Error);
  EXPECT_THROW(parse_estimator_options("output_pending_poses: 3\n"), config::Error);
  EXPECT_THROW(parse_estimator_options("vio_tilt_from_autopilot_rad: -0.1\n"), config::Error);
  EXPECT_THROW(parse_estimator_options("health: {max_pose_age_s: -1}\n"), config::Error);
  EXPECT_THROW(parse_estimator_options("static: {window_s: 0.1, block_s: 0.2}\n"), std::invalid_argument);
  // Round trip through the writer.
  const EstimatorOptions back = parse_estimator_options(config::to_yaml(o));
  EXPECT_DOUBLE_EQ(back.static_gyro_radps, o.static_gyro_radps);
  EXPECT_TRUE(back.anchor_tilt_from_autopilot);
  EXPECT_DOUBLE_EQ(back.vio_tilt_from_autopilot_rad, 0.003);
  EXPECT_TRUE(back.output_pending_poses);
}

// GIVEN a VI IMU that swings, then stands still
// WHEN frames arrive
// THEN no frame is used while it moves (waiting_static, take-off refused with that reason); after
//      a second of stillness the VIO initialises and o is anchored so that the body starts at
//      initial_p_w_b_m with the autopilot's yaw
TEST(Estimator, WaitsForStillnessThenAnchorsTheVioFrameInTheWorld) {
  Rig r;
  r.vi_imu(0, 2000 * kMs, /*shake=*/true);
  for (time_ns t = 0; t <= 2000 * kMs; t += 20 * kMs) r.body_imu(t);
  EXPECT_FALSE(r.image(2000 * kMs).has_value());
  EXPECT_EQ(r.est.state(), EstimatorState::kWaitingStatic);
  EXPECT_NE(r.est.not_ready_reason().find("still"), std::string::npos) << r.est.not_ready_reason();

  r.vi_imu(2005 * kMs, 3200 * kMs);
  for (time_ns t = 2020 * kMs; t <= 3200 * kMs; t += 20 * kMs) r.body_imu(t);
  const auto report = r.image(3200 * kMs);
  ASSERT_TRUE(report.has_value());
  EXPECT_TRUE(r.est.vio().initialised());
  EXPECT_EQ(r.est.state(), EstimatorState::kInitialising);  // blank image: no features, no fusion yet
  EXPECT_FALSE(r.est.ready());
  const auto T_o_b = r.est.T_o_b();
  ASSERT_TRUE(T_o_b.has_value());
  const Transform T_w_b = r.est.T_w_o() * *T_o_b;
  EXPECT_LT(T_w_b.translation().norm(), 1e-6) << T_w_b.translation().transpose();
  EXPECT_LT(T_w_b.rotation().angularDistance(r.q_w_b), 1e-6);
  // o stays gravity-aligned: T_w_o is a yaw.
  const Eigen::Vector3d z = r.est.T_w_o().rotation() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(z.z(), 1.0, 1e-9);
}

// GIVEN the vehicle level on the ground (autopilot attitude: level, yaw 0.5 rad) and a VI-sensor
//       accelerometer with a 0.06 m/s^2 bias across its gravity (the VIO's gravity tilted 0.35 deg)
// WHEN the VIO initialises and o is anchored, with the tilt from the VIO and from the autopilot
// THEN from the VIO: o is gravity-aligned and the body starts tilted by bias / g; from the
//      autopilot (MSF's q_wv from the core IMU): the body starts at the autopilot's attitude
TEST(Estimator, AnchorsTheTiltFromTheAutopilotWhenAsked) {
  double tilt_deg[2] = {0.0, 0.0};
  for (const bool from_autopilot : {false, true}) {
    EstimatorOptions o;
    o.anchor_tilt_from_autopilot = from_autopilot;
    Rig r(o);
    r.accel_bias_v_mps2 = Eigen::Vector3d(0.06, 0.0, 0.0);
    r.vi_imu(0, 1200 * kMs);
    for (time_ns t = 0; t <= 1200 * kMs; t += 20 * kMs) r.body_imu(t);
    ASSERT_TRUE(r.image(1200 * kMs).has_value());
    ASSERT_TRUE(r.est.vio().initialised());
    const auto T_o_b = r.est.T_o_b();
    ASSERT_TRUE(T_o_b.has_value());
    const Transform T_w_b = r.est.T_w_o() * *T_o_b;
    // The body at the start point; with the VIO's tilt, off by the lever arm (0.1 m) x the tilt.
    EXPECT_LT(T_w_b.translation().norm(), from_autopilot ? 1e-6 : 1e-3) << T_w_b.translation().transpose();
    tilt_deg[from_autopilot] = T_w_b.rotation().angularDistance(r.q_w_b) * 180.0 / M_PI;
    const Eigen::Vector3d z = r.est.T_w_o().rotation() * Eigen::Vector3d::UnitZ();
    if (from_autopilot) {
      EXPECT_GT(1.0 - z.z(), 1e-6);  // o is tilted in w by the VIO's gravity error
    } else {
      EXPECT_NEAR(z.z(), 1.0, 1e-9);
    }
  }
  std::printf("body's initial attitude error: tilt from the VIO %.3f deg, from the autopilot %.6f deg\n",
              tilt_deg[0], tilt_deg[1]);
  EXPECT_NEAR(tilt_deg[0], std::atan(0.06 / 9.81) * 180.0 / M_PI, 0.05);
  EXPECT_LT(tilt_deg[1], 1e-4);
}

// GIVEN the vehicle level on the ground, the VI-sensor accelerometer biased by 0.06 m/s^2 across
//       its gravity, a VIO set with the tilt-bias correlation (tilt_from_gravity) and the
//       autopilot's tilt as a measurement of the VIO's (vio_tilt_from_autopilot_rad)
// WHEN the VIO initialises
// THEN the VIO's own gravity is the autopilot's (o gravity-aligned in w to the measurement's
//      accuracy, where without the measurement it is off by bias / g) and its accelerometer bias
//      estimate took up the bias; a VIO set without the correlation is left alone
TEST(Estimator, GivesTheVioTheAutopilotsTiltWhenAsked) {
  for (const bool correlated : {true, false}) {
    EstimatorOptions o;
    o.anchor_tilt_from_autopilot = true;
    o.vio_tilt_from_autopilot_rad = 1e-4;
    vio::VioOptions v;
    v.tilt_from_gravity = correlated;
    v.process_noise.accel_m2ps3 = Eigen::Vector3d::Constant(1e-9);  // a noise-free accelerometer
    Rig r(o, v);
    r.accel_bias_v_mps2 = Eigen::Vector3d(0.06, 0.0, 0.0);
    r.vi_imu(0, 1200 * kMs);
    for (time_ns t = 0; t <= 1200 * kMs; t += 20 * kMs) r.body_imu(t);
    ASSERT_TRUE(r.image(1200 * kMs).has_value());
    ASSERT_TRUE(r.est.vio().initialised());
    const Eigen::Vector3d z = r.est.T_w_o().rotation() * Eigen::Vector3d::UnitZ();
    const double o_tilt_rad = std::acos(std::min(1.0, z.z()));
    const double ba_x = r.est.vio().state().ba_v_mps2.x();
    std::printf("tilt_from_gravity %d: o tilted %.5f rad in w, VIO accel bias x %.4f m/s^2\n",
                correlated ? 1 : 0, o_tilt_rad, ba_x);
    if (correlated) {
      EXPECT_LT(o_tilt_rad, 3e-4);          // bias / g = 6.1e-3 rad without the measurement
      EXPECT_NEAR(ba_x, 0.06, 0.006);
    } else {
      EXPECT_NEAR(o_tilt_rad, std::atan(0.06 / 9.81), 3e-4);  // not applied
      EXPECT_NEAR(ba_x, 0.0, 1e-9);
    }
  }
}

}  // namespace
}  // namespace kestrel::estimation
