// Initialisation from the IMU, static detection and zero-velocity updates, outlier rejection,
// removal and replacement of features, feature detection (seeded synthetic scenes,
// GIVEN/WHEN/THEN), and the VI-sensor input adapter.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <set>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "common/math/so3.h"
#include "daemon/vio/vi_input.h"
#include "daemon/vio/vio_filter.h"
#include "tests/vio/test_scene.h"

namespace kestrel::vio {
namespace {

constexpr double kG = 9.81;
constexpr int64_t kImuPeriod_ns = 5'000'000;
constexpr int64_t kCameraPeriod_ns = 50'000'000;

// A still camera (= IMU) above the textured plane, with seeded IMU noise.
struct StillScene {
  camera::CameraIntrinsics cam = test::small_radtan_camera();
  test::TexturedPlane plane{31};
  test::Renderer renderer{cam};
  Quat q_o_v = Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX())) *
               Quat(Eigen::AngleAxisd(0.1, Vec3(1, 1, 0).normalized()));
  Vec3 p_o_v{0.1, -0.2, 1.2};
  Vec3 gyro_bias{0.003, -0.002, 0.001};
  std::mt19937 rng{5};
  std::normal_distribution<double> noise{0.0, 1.0};
  int64_t t_imu = 0;

  void feed_imu(VioFilter* f, int64_t until_ns) {
    for (; t_imu <= until_ns; t_imu += kImuPeriod_ns) {
      ImuSample s;
      s.t_ns = t_imu;
      s.gyro_radps = gyro_bias + 1e-3 * Vec3(noise(rng), noise(rng), noise(rng));
      s.accel_mps2 =
          q_o_v.conjugate() * Vec3(0, 0, kG) + 1e-2 * Vec3(noise(rng), noise(rng), noise(rng));
      f->add_imu(s);
    }
  }
};

TEST(VioInit, GravityAlignedFromTheAccelerometerAndGyroBiasFromTheGyro) {
  // GIVEN a still, tilted IMU with a gyroscope bias
  StillScene s;
  VioFilter f(VioOptions{}, s.cam);
  f.set_extrinsics(Quat::Identity(), Vec3::Zero());
  const std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
  const ImageView view{200'000'000, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()};
  // WHEN the first image arrives before any IMU sample, THEN it does not initialise
  EXPECT_FALSE(f.add_image(view).initialised);
  // WHEN the IMU has run for the static window
  s.feed_imu(&f, 300'000'000);
  ImageView v2 = view;
  v2.t_ns = 300'000'000;
  const FrameReport rep = f.add_image(v2);
  // THEN gravity is along -z_o (roll and pitch of the truth), the bias is the mean rate
  ASSERT_TRUE(rep.initialised);
  ASSERT_TRUE(f.initialised());
  const Vec3 down_est = f.state().q_o_v.conjugate() * Vec3(0, 0, -1);
  const Vec3 down_true = s.q_o_v.conjugate() * Vec3(0, 0, -1);
  EXPECT_LT(std::acos(std::min(1.0, down_est.dot(down_true))), 2e-3);
  EXPECT_LT((f.state().bg_v_radps - s.gyro_bias).norm(), 1e-3);
  EXPECT_EQ(f.state().v_v_mps, Vec3::Zero());
  // The attitude covariance is the options' tilt only: o's yaw (about g_v) is a gauge, its
  // variance zero; the tilt keeps the options' variance (VioOptions{}: 0.1 rad^2 per axis).
  EXPECT_LT(f.health().yaw_sigma_rad, 1e-9);
  const Vec3 g_v = f.state().q_o_v.conjugate() * Vec3::UnitZ();
  const Vec3 t1 = g_v.unitOrthogonal();
  const Eigen::Matrix3d P_att = f.covariance().block<3, 3>(StateIndex::kAtt, StateIndex::kAtt);
  EXPECT_NEAR(t1.dot(P_att * t1), f.options().init_attitude_var_rad2.x(), 1e-9);
  // Features detected on the first frame.
  EXPECT_EQ(rep.active_features, f.options().max_features);
}

// GIVEN a still, tilted IMU whose accelerometer has a turn-on bias (noise-free readings) and
//       options.tilt_from_gravity
// WHEN the filter initialises from the accelerometer mean
// THEN the initial tilt error is the bias seen through gravity, dtheta = [u]x dba / g, and the
//      covariance says so: the regression of the attitude on the bias, P_att,ba P_ba^-1, maps the
//      true bias onto the true tilt error (the sign and the scale of the correlation), the tilt
//      covariance is [u]x (P_ba + Q_n) [u]x^T / g^2 with no yaw component, and with a bias of zero
//      the tilt error is zero
// Feeds `f` 0.3 s of a still IMU (the scene's attitude, its gyro bias, the accelerometer biased by
// ba_true, noise-free) and then one image of the scene: the filter initialises from gravity.
bool initialise_still_biased(StillScene& s, const Vec3& ba_true, VioFilter* f) {
  int64_t t_last = 0;
  for (int64_t t = 0; t <= 300'000'000; t += kImuPeriod_ns) {
    ImuSample m;
    m.t_ns = t;
    m.gyro_radps = s.gyro_bias;
    m.accel_mps2 = s.q_o_v.conjugate() * Vec3(0, 0, kG) + ba_true;
    f->add_imu(m);
    t_last = t;
  }
  const std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
  const ImageView view{t_last, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()};
  return f->add_image(view).initialised;
}

TEST(VioInit, TiltFromGravityIsCorrelatedWithTheAccelerometerBias) {
  for (const Vec3& ba_true : {Vec3(0.06, -0.04, 0.02), Vec3(-0.03, 0.05, -0.01)}) {
    StillScene s;
    VioOptions o;
    o.tilt_from_gravity = true;
    o.init_accel_bias_var_m2ps4 = Vec3(9e-4, 4e-4, 1e-4);
    VioFilter f(o, s.cam);
    f.set_extrinsics(Quat::Identity(), Vec3::Zero());
    ASSERT_TRUE(initialise_still_biased(s, ba_true, &f));
    using I = StateIndex;
    const Eigen::MatrixXd& P = f.covariance();
    const Eigen::Matrix3d P_ba = P.block<3, 3>(I::kAccBias, I::kAccBias);
    const Eigen::Matrix3d P_tb = P.block<3, 3>(I::kAtt, I::kAccBias);
    // The true gravity direction in v against its prediction from the true bias error (the
    // estimate starts at zero, so dba = ba_true) through the correlation: R_true^T e_z = u + u x
    // dtheta (yaw-free: o's yaw is FromTwoVectors' gauge).
    const Vec3 u = f.state().q_o_v.conjugate() * Vec3::UnitZ();
    const Vec3 g_true = s.q_o_v.conjugate() * Vec3::UnitZ();
    const Vec3 dtheta = P_tb * P_ba.inverse() * ba_true;
    EXPECT_GT((g_true - u).norm(), 3e-3);  // the bias tilts the estimate by ~ |ba| / g
    // Second order: |dba / g|^2 ~ 5e-5 rad against a 5e-3 rad error.
    EXPECT_LT((g_true - (u + u.cross(dtheta))).norm(), 1e-4)
        << (g_true - u).transpose() << " vs " << u.cross(dtheta).transpose();
    // |a| = |R^T g e_z + ba|, the measured specific force the filter divides by.
    const double a_norm = (s.q_o_v.conjugate() * Vec3(0, 0, kG) + ba_true).norm();
    const Eigen::Matrix3d J = math::hat(u) / a_norm;
    const Eigen::Matrix3d P_att = P.block<3, 3>(I::kAtt, I::kAtt);
    EXPECT_LT((P_att * u).norm(), 1e-15);  // no yaw
    // The mean's white noise: 21 samples in the 0.1 s window, span 21 periods = 0.105 s.
    const Eigen::Matrix3d Q_n = (o.process_noise.accel_m2ps3 / 0.105).asDiagonal();
    EXPECT_LT((P_att - J * (P_ba + Q_n) * J.transpose()).norm(), 1e-12);
    EXPECT_LT((P_tb - J * P_ba).norm(), 1e-12);
    // The joint covariance of (tilt, bias) stays positive semi-definite (rank 5 of 6: yaw).
    Eigen::Matrix<double, 6, 6> Pj;
    Pj << P_att, P_tb, P_tb.transpose(), P_ba;
    using Solver = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>;
    const Eigen::Matrix<double, 6, 1> eig = Solver(Pj).eigenvalues();
    EXPECT_GT(eig(1), 0.0);
  }
}

// GIVEN a still camera 1.2 m over the plane and the start depth set to 1.2 m (the vehicle's
//       camera height on its legs, in kestreld)
// WHEN the filter initialises
// THEN the first features start at that depth along the optical axis (rho0 = mu_z / 1.2 m), not
//      at the options' initial inverse distance (0.5 / m: 2 m, for the flight height)
TEST(VioTilt, TiltJacobianMatchesNumericDifferentiation) {
  // GIVEN attitudes from level to 80 deg of tilt and a measured up direction
  const Vec3 up(0.05, -0.03, 1.0);
  for (const Quat& q : {Quat::Identity(), Quat(Eigen::AngleAxisd(0.4, Vec3(1, 2, 0.5).normalized())),
                        Quat(Eigen::AngleAxisd(1.4, Vec3::UnitY()))}) {
    const Eigen::Matrix<double, 3, 2> B = tilt_basis(q.conjugate() * Vec3::UnitZ());
    // THEN B is orthonormal and normal to the predicted up direction
    EXPECT_LT((B.transpose() * B - Eigen::Matrix2d::Identity()).norm(), 1e-12);
    EXPECT_LT((B.transpose() * (q.conjugate() * Vec3::UnitZ())).norm(), 1e-12);
    // AND the hand-derived Jacobian matches central differences of the right perturbation
    const Eigen::Matrix<double, 2, 3> J = tilt_jacobian(q, B);
    Eigen::Matrix<double, 2, 3> Jn;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = h * Vec3::Unit(k);
      Jn.col(k) = (tilt_residual(q * math::exp_quat(d), up, B) - tilt_residual(q * math::exp_quat(-d), up, B)) /
                  (2 * h);
    }
    EXPECT_LT((J - Jn).norm(), 1e-8) << J << "\nvs\n" << Jn;
    // AND yaw (about the up direction) does not change the residual
    EXPECT_LT((J * (q.conjugate() * Vec3::UnitZ())).norm(), 1e-12);
  }
}

TEST(VioTilt, AnotherSensorsTiltCorrectsTheTiltAndTheAccelerometerBias) {
  // GIVEN a still filter initialised with tilt_from_gravity from a biased, noise-free
  // accelerometer (the filter told so: the gravity window's own noise would take its share of the
  // correction, P_ba / (P_ba + Q_n))
  const Vec3 ba_true(0.06, -0.04, 0.02);
  StillScene s;
  VioOptions o;
  o.tilt_from_gravity = true;
  o.process_noise.accel_m2ps3 = Vec3::Constant(1e-9);
  VioFilter f(o, s.cam);
  f.set_extrinsics(Quat::Identity(), Vec3::Zero());
  EXPECT_FALSE(f.tilt_update(Vec3::UnitZ(), 1e-3));  // not initialised: refused
  ASSERT_TRUE(initialise_still_biased(s, ba_true, &f));
  const Vec3 up_true = s.q_o_v.conjugate() * Vec3::UnitZ();
  const Vec3 up_before = f.state().q_o_v.conjugate() * Vec3::UnitZ();
  const Vec3 ba_before = f.state().ba_v_mps2;
  EXPECT_GT((up_true - up_before).norm(), 5e-3);  // the bias tilts the estimate by ~ |ba| / g
  EXPECT_FALSE(f.tilt_update(Vec3(NAN, 0, 1), 1e-3));  // bad input: refused, nothing changed
  EXPECT_FALSE(f.tilt_update(Vec3::UnitZ(), 0.0));
  EXPECT_EQ(f.state().ba_v_mps2, ba_before);
  // WHEN another sensor gives the true up direction to 1e-4 rad
  ASSERT_TRUE(f.tilt_update(up_true, 1e-4));
  // THEN the tilt is the true one to ~1e-4 and the horizontal accelerometer bias moved to the
  // true one through their correlation (the vertical one, which the gravity magnitude fixes, is
  // not the tilt's business)
  const Vec3 up_after = f.state().q_o_v.conjugate() * Vec3::UnitZ();
  EXPECT_LT((up_true - up_after).norm(), 3e-4);
  const Eigen::Matrix<double, 3, 2> B = tilt_basis(up_true);
  const Eigen::Vector2d ba_err = B.transpose() * (f.state().ba_v_mps2 - ba_true);
  EXPECT_LT(ba_err.norm(), 0.1 * (B.transpose() * ba_true).norm()) << ba_err.transpose();
  // AND the tilt's covariance shrank to the measurement's
  using I = StateIndex;
  const Eigen::Matrix3d P_att = f.covariance().block<3, 3>(I::kAtt, I::kAtt);
  EXPECT_LT(std::sqrt(B.col(0).dot(P_att * B.col(0))), 1.5e-4);
}

TEST(VioInit, FirstFeaturesStartAtTheStartDepth) {
  for (const bool from_scene : {false, true}) {
    StillScene s;
    VioOptions o;
    o.init_depth_from_scene = from_scene;
    VioFilter f(o, s.cam);
    f.set_extrinsics(Quat::Identity(), Vec3::Zero());
    f.set_start_scene_depth_m(1.2);
    const std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
    s.feed_imu(&f, 300'000'000);
    const FrameReport rep = f.add_image({300'000'000, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()});
    ASSERT_TRUE(rep.initialised);
    const std::vector<LandmarkOutput> ls = f.landmarks();
    ASSERT_FALSE(ls.empty());
    for (const LandmarkOutput& l : ls) {
      const double mu_z = std::max(0.1, l.bearing_c.z());
      EXPECT_NEAR(l.inverse_distance_per_m, mu_z / 1.2, 1e-9) << "from_scene " << from_scene;
    }
    VioFilter plain(o, s.cam);  // without: the options' initial inverse distance
    plain.set_extrinsics(Quat::Identity(), Vec3::Zero());
    s.t_imu = 0;
    s.feed_imu(&plain, 300'000'000);
    ASSERT_TRUE(plain.add_image({300'000'000, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()}).initialised);
    const LandmarkOutput& l0 = plain.landmarks().front();
    EXPECT_NEAR(l0.inverse_distance_per_m,
                (from_scene ? std::max(0.1, l0.bearing_c.z()) : 1.0) * o.init_inverse_distance_per_m, 1e-9);
  }
}

TEST(VioStatic, StillSceneIsDetectedAndZeroVelocityUpdatesHoldIt) {
  // GIVEN a still camera and a noisy IMU
  StillScene s;
  VioFilter f(VioOptions{}, s.cam);
  f.set_extrinsics(Quat::Identity(), Vec3::Zero());
  const std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
  // WHEN 2.5 s of frames arrive
  int statics = 0, zupts = 0, frames = 0;
  Vec3 p0 = Vec3::Zero();
  for (int64_t t = 200'000'000; t <= 2'700'000'000; t += kCameraPeriod_ns) {
    s.feed_imu(&f, t);
    const FrameReport rep =
        f.add_image({t, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()});
    if (!rep.initialised) continue;
    if (frames++ == 0) p0 = f.state().p_o_v_m;
    statics += rep.is_static ? 1 : 0;
    zupts += rep.zero_velocity_update ? 1 : 0;
  }
  // THEN it is static from the start, applies zero-velocity updates after the minimum time
  // (1 s), and stays put
  EXPECT_GE(statics, frames - 3);
  EXPECT_GE(zupts, frames - 25);
  EXPECT_LT(f.state().v_v_mps.norm(), 0.01);
  EXPECT_LT((f.state().p_o_v_m - p0).norm(), 0.005);
}

// options.rest_zero_rotation (daemon/vio/README.md, session 7): before take-off every image
// interval of a rest is a zero rotation whose mean gyro reading z measures the bias with variance
// q / T. With the bias's random walk off, the sequential updates are the closed-form fusion of the
// initialisation's estimate (its window's mean, variance prior + q / span) with the mean of every
// later sample (information T_total / q); the attitude and the bearings do not take the readings'
// noise (no gyro process noise, no bias coupling). A rotating IMU is not a rest.
TEST(VioStatic, RestBeforeTakeOffMeasuresTheGyroBiasWithEveryReading) {
  for (const bool rotating : {false, true}) {
    // GIVEN a still camera over the plane, a gyro bias and white noise of density sqrt(q)
    // (0.01 rad/s per 5 ms sample), the filter told that density, no bias random walk
    StillScene s;
    VioOptions opt;
    opt.rest_zero_rotation = true;
    constexpr double kSampleStd = 1e-2;
    const double q = kSampleStd * kSampleStd * kImuPeriod_ns * 1e-9;
    opt.process_noise.gyro_rad2ps = Vec3::Constant(q);
    opt.process_noise.gyro_bias_rad2ps3.setZero();
    VioFilter f(opt, s.cam);
    f.set_extrinsics(Quat::Identity(), Vec3::Zero());
    const std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
    std::vector<std::pair<int64_t, Vec3>> gyro;  // every reading fed
    int rests = 0, frames = 0;
    Vec3 bg0 = Vec3::Zero(), P0 = Vec3::Zero();
    int64_t t_init = 0;
    Eigen::Matrix3d P_att0 = Eigen::Matrix3d::Zero();
    // WHEN 2.5 s of still frames arrive (rotating: the IMU turns at 0.05 rad/s about its z,
    // five times the interval mean's noise, while the image stays still)
    for (int64_t t = 200'000'000; t <= 2'700'000'000; t += kCameraPeriod_ns) {
      for (; s.t_imu <= t; s.t_imu += kImuPeriod_ns) {
        ImuSample m;
        m.t_ns = s.t_imu;
        m.gyro_radps =
            s.gyro_bias + kSampleStd * Vec3(s.noise(s.rng), s.noise(s.rng), s.noise(s.rng));
        if (rotating && s.t_imu > 1'000'000'000) m.gyro_radps.z() += 0.05;
        m.accel_mps2 = s.q_o_v.conjugate() * Vec3(0, 0, kG);
        gyro.push_back({m.t_ns, m.gyro_radps});
        f.add_imu(m);
      }
      const FrameReport rep =
          f.add_image({t, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()});
      if (!rep.initialised) continue;
      if (frames++ == 0) {
        t_init = t;
        bg0 = f.state().bg_v_radps;
        P0 = f.covariance().block<3, 3>(StateIndex::kGyroBias, StateIndex::kGyroBias).diagonal();
        P_att0 = f.covariance().block<3, 3>(StateIndex::kAtt, StateIndex::kAtt);
        continue;
      }
      rests += rep.zero_rotation_update ? 1 : 0;
      if (!rotating) {
        ASSERT_TRUE(rep.is_static) << t;
      }
    }
    const Vec3 bg = f.state().bg_v_radps;
    if (rotating) {
      // THEN the rotating part is not a rest (its frames are predicted with the readings)
      EXPECT_GE(rests, 10);
      EXPECT_LE(rests, 18);
      continue;
    }
    // THEN every interval after the first image is a rest, and the bias is the closed-form fusion
    // of the initial estimate with the mean of all later readings, its variance 1 / (1/P0 + T/q)
    EXPECT_EQ(rests, frames - 1);
    Vec3 sum = Vec3::Zero();
    int n = 0;
    for (const auto& [t, w] : gyro) {
      if (t <= t_init) continue;
      sum += w;
      ++n;
    }
    const double T = n * kImuPeriod_ns * 1e-9;
    for (int k = 0; k < 3; ++k) {
      const double info = 1.0 / P0[k] + T / q;
      const double expected = (bg0[k] / P0[k] + (T / q) * (sum[k] / n)) / info;
      EXPECT_NEAR(bg[k], expected, 1e-9) << k;
      EXPECT_NEAR(f.covariance()(StateIndex::kGyroBias + k, StateIndex::kGyroBias + k), 1.0 / info,
                  1e-12)
          << k;
      // and within 4 sigma of the truth (sigma ~ 0.0015 rad/s: the window's 0.1 s alone ~0.01)
      EXPECT_LT(std::abs(bg[k] - s.gyro_bias[k]), 4.0 * std::sqrt(1.0 / info)) << k;
    }
    // The rest adds no gyro noise to the attitude: its covariance did not grow.
    const Eigen::Matrix3d P_att = f.covariance().block<3, 3>(StateIndex::kAtt, StateIndex::kAtt);
    EXPECT_LE(P_att.trace(), P_att0.trace() + 1e-12);
  }
}

TEST(VioOutliers, OccludedFeaturesAreRejectedRemovedAndReplaced) {
  // GIVEN a still camera whose image gets a different texture over its left third from 0.5 s on
  StillScene s;
  VioOptions opt;
  opt.zero_velocity_update = false;  // the image alone must hold the estimate
  VioFilter f(opt, s.cam);
  f.set_extrinsics(Quat::Identity(), Vec3::Zero());
  const std::vector<uint8_t> clean = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
  const test::TexturedPlane other(77);
  const std::vector<uint8_t> occluder = s.renderer.render(other, s.q_o_v, s.p_o_v);
  std::vector<uint8_t> occluded = clean;
  const int w = s.cam.width_px;
  for (int y = 0; y < s.cam.height_px; ++y)
    for (int x = 0; x < w / 3; ++x) occluded[y * w + x] = occluder[y * w + x];

  std::set<int64_t> ids_left_before;
  int rejected = 0, removed = 0, added_after = 0, min_tracked_end = 1000;
  Vec3 p0 = Vec3::Zero();
  bool have_p0 = false;
  for (int64_t t = 200'000'000; t <= 2'000'000'000; t += kCameraPeriod_ns) {
    s.feed_imu(&f, t);
    const bool occ = t >= 500'000'000;
    const std::vector<uint8_t>& img = occ ? occluded : clean;
    if (occ && ids_left_before.empty()) {
      for (int i = 0; i < f.state().slots(); ++i) {
        // Whole patch (with border) inside the occluder on the coarsest level used (2: 4 px/px).
        const double margin_px = (0.5 * opt.patch_size_px + 1.0) * (1 << opt.start_level);
        if (f.state().landmarks[i].active && f.tracks()[i].last_uv_px.x() < w / 3 - margin_px) {
          ids_left_before.insert(f.tracks()[i].id);
        }
      }
    }
    const FrameReport rep = f.add_image({t, s.cam.width_px, s.cam.height_px, w, img.data()});
    if (!rep.initialised) continue;
    if (!have_p0) {
      p0 = f.state().p_o_v_m;
      have_p0 = true;
    }
    if (occ) {
      rejected += rep.outliers + rep.lost;
      removed += rep.removed;
      added_after += rep.added;
    }
    if (t >= 1'500'000'000) min_tracked_end = std::min(min_tracked_end, rep.tracked);
  }
  // THEN the occluded features fail the gate, are removed and replaced; the estimate holds
  ASSERT_FALSE(ids_left_before.empty());
  EXPECT_GE(rejected, static_cast<int>(ids_left_before.size()));
  EXPECT_GE(removed, static_cast<int>(ids_left_before.size()));
  EXPECT_GT(added_after, 0);
  for (int i = 0; i < f.state().slots(); ++i) {
    if (f.state().landmarks[i].active) {
      EXPECT_EQ(ids_left_before.count(f.tracks()[i].id), 0u)
          << "id " << f.tracks()[i].id << " at " << f.tracks()[i].last_uv_px.transpose()
          << " tracked " << f.tracks()[i].tracked_frames << " age " << f.tracks()[i].age_frames;
    }
  }
  EXPECT_GE(min_tracked_end, 15);
  EXPECT_LT((f.state().p_o_v_m - p0).norm(), 0.01);
}

TEST(VioDetection, NewFeaturesAreSpreadAndApart) {
  StillScene s;
  VioFilter f(VioOptions{}, s.cam);
  s.feed_imu(&f, 200'000'000);
  const std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
  const FrameReport rep =
      f.add_image({200'000'000, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()});
  ASSERT_TRUE(rep.initialised);
  EXPECT_EQ(rep.added, f.options().max_features);
  std::vector<Vec2> uv;
  std::set<int> quadrants;
  for (int i = 0; i < f.state().slots(); ++i) {
    if (!f.state().landmarks[i].active) continue;
    const FeatureTrack& tr = f.tracks()[i];
    EXPECT_GE(tr.shi_tomasi, f.options().min_absolute_shi_tomasi);
    uv.push_back(tr.last_uv_px);
    quadrants.insert((tr.last_uv_px.x() > s.cam.width_px / 2 ? 1 : 0) +
                     (tr.last_uv_px.y() > s.cam.height_px / 2 ? 2 : 0));
    EXPECT_NEAR(f.state().landmarks[i].rho_per_m, f.options().init_inverse_distance_per_m, 0.0);
    const int o = StateIndex::landmark(i);
    EXPECT_DOUBLE_EQ(f.covariance()(o + 2, o + 2),
                     f.options().init_inverse_distance_rel_var *
                         std::pow(f.options().init_inverse_distance_per_m, 2));
    EXPECT_EQ(f.covariance().block(o, 0, 3, StateIndex::kImuDim).norm(), 0.0);
  }
  EXPECT_EQ(quadrants.size(), 4u);
  for (size_t a = 0; a < uv.size(); ++a)
    for (size_t b = a + 1; b < uv.size(); ++b)
      EXPECT_GE((uv[a] - uv[b]).norm(), f.options().min_feature_distance_px);
}

// GIVEN a textured scene with sensor noise (sd 2 grey levels, as the simulated ZR300's)
// WHEN the first frame detects its features with a FAST pre-pass at a higher threshold (20, 50,
//      and 255, where the pre-pass finds nothing and every bucket runs again on its own window)
// THEN the features, their pixels and the covariance are those of one pass at fast_threshold
TEST(VioDetection, PrepassGivesTheFeaturesOfOnePass) {
  StillScene s;
  std::vector<uint8_t> img = s.renderer.render(s.plane, s.q_o_v, s.p_o_v);
  std::mt19937 rng(11);
  std::normal_distribution<double> grey(0.0, 2.0);
  for (uint8_t& p : img) p = static_cast<uint8_t>(std::clamp(std::lround(p + grey(rng)), 0L, 255L));
  const auto detect = [&](int prepass) {
    VioOptions o;
    o.fast_prepass_threshold = prepass;
    auto f = std::make_unique<VioFilter>(o, s.cam);
    StillScene imu;  // the same seeded IMU for every run
    imu.feed_imu(f.get(), 200'000'000);
    const FrameReport rep =
        f->add_image({200'000'000, s.cam.width_px, s.cam.height_px, s.cam.width_px, img.data()});
    EXPECT_TRUE(rep.detected);
    EXPECT_GE(rep.added, 20) << "prepass " << prepass;
    return f;
  };
  const auto one_pass = detect(VioOptions{}.fast_threshold);
  for (int prepass : {20, 50, 255}) {
    const auto two_pass = detect(prepass);
    ASSERT_EQ(two_pass->landmarks().size(), one_pass->landmarks().size()) << "prepass " << prepass;
    for (int i = 0; i < one_pass->state().slots(); ++i) {
      EXPECT_EQ(two_pass->tracks()[i].last_uv_px, one_pass->tracks()[i].last_uv_px)
          << "prepass " << prepass << " slot " << i;
      EXPECT_EQ(two_pass->tracks()[i].shi_tomasi, one_pass->tracks()[i].shi_tomasi);
    }
    EXPECT_EQ(two_pass->covariance(), one_pass->covariance()) << "prepass " << prepass;
  }
}

TEST(VioInput, AdaptsTheViSensorTypes) {
  vi_sensor::ImuSample s;
  s.t_ns = 42;
  s.gyro_v_radps = Vec3(1, 2, 3);
  s.accel_v_mps2 = Vec3(4, 5, 6);
  const ImuSample m = to_vio(s);
  EXPECT_EQ(m.t_ns, 42);
  EXPECT_EQ(m.gyro_radps, s.gyro_v_radps);
  EXPECT_EQ(m.accel_mps2, s.accel_v_mps2);
  auto raw = std::make_shared<vi::RawImage>();
  raw->width_px = 4;
  raw->height_px = 2;
  raw->stride_bytes = 8;
  raw->pixels.assign(16, 7);
  vi_sensor::SyncedImage im;
  im.t_ns = 99;
  im.image = raw;
  const ImageView v = to_vio(im);
  EXPECT_EQ(v.t_ns, 99);
  EXPECT_EQ(v.width_px, 4);
  EXPECT_EQ(v.stride_bytes, 8);
  EXPECT_EQ(v.pixels, raw->pixels.data());
  EXPECT_EQ(to_vio(vi_sensor::SyncedImage{}).pixels, nullptr);
}

}  // namespace
}  // namespace kestrel::vio
