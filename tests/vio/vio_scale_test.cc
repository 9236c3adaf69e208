// The scale of the filter on a synthetic translation (regression tests of the moving-flight scale
// error, daemon/vio/README.md "Scale"): the ZR300 fisheye 1 m above the textured plane flies
// 1.53 m in 10 s (minimum jerk, like trajectory_gentle) with exact IMU readings, zero-velocity
// updates off (a pure test of the visual-inertial scale).
//
// OutdoorSetFliesOneSquareSide: the default suite's cheap moving flight (the outdoor set).
//
// The bisection that found the cause, pinned here:
// - IdealBearingUpdate: the filter's prediction, covariance propagation and state (+)/(-) with the
//   true bearings as measurements keep the scale (ratio 1.000): the models are right;
// - TheAlignedPixelsAreUnbiasedButNotAsPreciseAsClaimed: the patch alignment's pixel flow equals
//   the true flow (ratio 1.00), but its error against the truth (0.2 px young, ~0.6 px over a
//   track) is several times the photometric information's claim (~0.1 px);
// - SyntheticTranslationKeepsScale: with that information alone (alignment_noise_px = 0,
//   ROVIO's model) the filter fitted the correlated alignment errors with the weakly observable
//   scale: velocity 18 % low, 0.28 m end error; with alignment_noise_px (indoor set) it holds
//   within the speed sigma the filter claims.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "common/camera/camera_model.h"
#include "common/camera/camera_params.h"
#include "daemon/vio/prediction.h"
#include "daemon/vio/vio_filter.h"
#include "daemon/vio/vio_options.h"
#include "tests/vio/test_scene.h"

namespace kestrel::vio {
namespace {

constexpr double kG = 9.81;

// Still for t0_s, then d_m along o over T_s with the minimum-jerk profile; the camera (= IMU)
// looks down.
struct Line {
  double t0_s = 2.0, T_s = 10.0;
  Vec3 d_m{1.5, 0.3, 0.0};
  Vec3 p0{0.0, 0.0, 1.0};
  Quat q = Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
  // A multirotor's pitch: the camera turned about o's y by atan(tilt_gain a_x / g) toward the
  // acceleration (the gyro reads the true rate, the accelerometer the specific force in the
  // turned frame); 0: no rotation at all (the tests above).
  double tilt_gain = 0.0;
  double theta(double t) const {
    double s0, s1, s2;
    s(t, &s0, &s1, &s2);
    return std::atan(tilt_gain * s2 * d_m.x() / 9.81);
  }
  Quat qt(double t) const { return Quat(Eigen::AngleAxisd(theta(t), Vec3::UnitY())) * q; }
  Vec3 omega_c(double t) const {
    const double h = 1e-4;
    const double dth = (theta(t + h) - theta(t - h)) / (2 * h);
    return qt(t).conjugate() * Vec3(0, dth, 0);
  }
  // position factor s0, its first and second time derivatives
  void s(double t, double* s0, double* s1, double* s2) const {
    const double tau = std::clamp((t - t0_s) / T_s, 0.0, 1.0);
    const bool in = t > t0_s && t < t0_s + T_s;
    *s0 = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    *s1 = in ? 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / T_s : 0.0;
    *s2 = in ? 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (T_s * T_s) : 0.0;
  }
  Vec3 p(double t) const {
    double s0, s1, s2;
    s(t, &s0, &s1, &s2);
    return p0 + s0 * d_m;
  }
};

struct ScaleRun {
  double end_error_m = 0.0;
  double velocity_ratio = 0.0;  // estimated / true speed along the motion, while > 0.1 m/s
  double flow_ratio = 0.0;      // aligned / true pixel flow between frames (least squares)
  double pixel_rms_px = 0.0;    // aligned pixel against the true projection, all tracked
  double young_pixel_rms_px = 0.0;  // ... while the feature is younger than 40 frames
  double velocity_sigma_rel = 0.0;  // the filter's along-motion velocity sigma / speed (mean)
};

// gyro_noise_density [rad/s/sqrt(Hz)]: white noise added to the (otherwise exact) gyroscope
// readings, one seeded draw per IMU sample of std density / sqrt(dt) (as kestrel-sim's ImuStream).
ScaleRun fly(const VioOptions& opt, const Line& line = Line{}, int64_t end_ns = 12'500'000'000,
             double gyro_noise_density = 0.0, uint32_t noise_seed = 1,
             bool periodic_plane = false) {
  std::mt19937 rng(noise_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const camera::CameraIntrinsics cam = camera::zr300_fisheye_intrinsics();
  const test::TexturedPlane plane(7, periodic_plane);
  const test::Renderer renderer(cam);
  VioFilter filter(opt, cam);
  filter.set_extrinsics(Quat::Identity(), Vec3::Zero());
  Mat3 R_o_c = line.q.toRotationMatrix();
  constexpr int64_t kImuPeriod_ns = 5'000'000, kCamPeriod_ns = 33'333'333;
  std::map<int64_t, Vec3> points;                      // landmark id -> its plane point in o
  std::map<int64_t, std::pair<Vec2, Vec2>> previous;  // id -> (aligned, true) pixel
  ScaleRun r;
  double v_est = 0.0, v_true_sum = 0.0, flow_dot = 0.0, flow_sq = 0.0, sigma_rel_sum = 0.0;
  int n_moving = 0;
  double sq = 0.0, sq_young = 0.0;
  int n = 0, n_young = 0;
  int64_t t_imu = 0;
  for (int64_t t_cam = 100'000'000; t_cam <= end_ns; t_cam += kCamPeriod_ns) {
    for (; t_imu <= t_cam; t_imu += kImuPeriod_ns) {
      double s0, s1, s2;
      line.s(t_imu * 1e-9, &s0, &s1, &s2);
      Vec3 gyro = line.omega_c(t_imu * 1e-9);
      if (gyro_noise_density > 0.0) {
        const double sigma = gyro_noise_density / std::sqrt(kImuPeriod_ns * 1e-9);
        for (int k = 0; k < 3; ++k) gyro[k] += sigma * normal(rng);
      }
      filter.add_imu(
          {t_imu, gyro, line.qt(t_imu * 1e-9).conjugate() * (s2 * line.d_m + Vec3(0, 0, kG))});
    }
    double s0, s1, s2;
    line.s(t_cam * 1e-9, &s0, &s1, &s2);
    const Vec3 p_c = line.p(t_cam * 1e-9);
    R_o_c = line.qt(t_cam * 1e-9).toRotationMatrix();
    const std::vector<uint8_t> img = renderer.render(plane, line.qt(t_cam * 1e-9), p_c);
    const FrameReport rep =
        filter.add_image({t_cam, cam.width_px, cam.height_px, cam.width_px, img.data()});
    if (!rep.initialised) continue;
    for (const LandmarkOutput& l : filter.landmarks()) {
      if (l.age_frames == 0) {  // detected in this frame: its point on the plane
        Vec3 b;
        if (!camera::unproject(cam, l.uv_px, &b)) continue;
        const Vec3 d = R_o_c * b;
        points[l.id] = p_c + (-p_c.z() / d.z()) * d;
        continue;
      }
      const auto it = points.find(l.id);
      Vec2 uv_true;
      if (it == points.end() || !l.tracked ||
          !camera::project(cam, R_o_c.transpose() * (it->second - p_c), &uv_true)) {
        continue;
      }
      const double e2 = (l.uv_px - uv_true).squaredNorm();
      sq += e2;
      ++n;
      if (l.age_frames < 40) {
        sq_young += e2;
        ++n_young;
      }
      const auto pv = previous.find(l.id);
      if (pv != previous.end()) {
        const Vec2 ft = uv_true - pv->second.second, fm = l.uv_px - pv->second.first;
        flow_dot += fm.dot(ft);
        flow_sq += ft.squaredNorm();
      }
      previous[l.id] = {l.uv_px, uv_true};
    }
    const State& x = filter.state();
    const Vec3 p_true = x.q_o_v * line.q.conjugate() * (p_c - line.p0);  // o: yaw 0 at the start
    r.end_error_m = (x.p_o_v_m - p_true).norm();
    const Vec3 v_true = line.qt(t_cam * 1e-9).conjugate() * (s1 * line.d_m);
    if (v_true.norm() > 0.1) {
      v_est += x.v_v_mps.dot(v_true.normalized());
      v_true_sum += v_true.norm();
      const Vec3 u = v_true.normalized();
      sigma_rel_sum += std::sqrt(u.dot(filter.covariance().block<3, 3>(StateIndex::kVel,
                                                                        StateIndex::kVel) * u)) /
                       v_true.norm();
      ++n_moving;
    }
  }
  r.velocity_ratio = v_est / v_true_sum;
  r.velocity_sigma_rel = sigma_rel_sum / std::max(1, n_moving);
  r.flow_ratio = flow_dot / flow_sq;
  r.pixel_rms_px = std::sqrt(sq / std::max(1, n));
  r.young_pixel_rms_px = std::sqrt(sq_young / std::max(1, n_young));
  std::printf(
      "alignment_noise_px %.2f: end error %.4f m over %.2f m, velocity ratio %.4f, aligned/true "
      "flow %.4f, aligned pixel error RMS %.3f px (young %.3f px), claimed velocity sigma %.2f %% "
      "of the speed\n",
      opt.alignment_noise_px, r.end_error_m, line.d_m.norm(), r.velocity_ratio, r.flow_ratio,
      r.pixel_rms_px, r.young_pixel_rms_px, 100.0 * r.velocity_sigma_rel);
  return r;
}

VioOptions indoor_without_zupt() {
  VioOptions opt = load_vio_options(KESTREL_SOURCE_DIR "/config/vio_indoor.yaml");
  opt.zero_velocity_update = false;
  return opt;
}

// The noise model of both sets until 2026-12-23 (session 8): ROVIO's accelerometer density
// (4e-5 m^2/s^3) and bearing random walk (1e-5 rad^2/s) with a 1 px alignment noise. The slow-side
// experiments below were measured with it and keep it, so that their findings stay reproducible.
void with_the_earlier_noise_model(VioOptions* o) {
  o->process_noise.accel_m2ps3 = Vec3::Constant(4e-5);
  o->process_noise.bearing_rad2ps = 1e-5;
  o->alignment_noise_px = 1.0;
}

TEST(VioScale, SyntheticTranslationKeepsScale) {
  // GIVEN the indoor set with the noise model this regression was found with (until 2026-12-23:
  // ROVIO's bearing random walk and accelerometer density, 1 px alignment noise) and the same with
  // ROVIO's photometric model alone (alignment noise 0)
  VioOptions opt = indoor_without_zupt();
  with_the_earlier_noise_model(&opt);
  ASSERT_GT(opt.alignment_noise_px, 0.0);
  VioOptions rovio = opt;
  rovio.alignment_noise_px = 0.0;
  // WHEN each flies 1.53 m
  const ScaleRun fixed = fly(opt);
  const ScaleRun before = fly(rovio);
  // THEN the alignment noise keeps the scale (within 3 %, end error within 2.5 % of the distance);
  // the photometric information alone underestimated it (the regression this test pins). The end
  // error was 1.3 %, 2.1 % since re-extraction pauses while static (the slow start of the
  // minimum-jerk profile counts as static) and the initial yaw variance is zero; the velocity
  // ratio stays within 1.2 %.
  EXPECT_NEAR(fixed.velocity_ratio, 1.0, 0.03);
  EXPECT_LT(fixed.end_error_m, 0.025 * 1.53);
  EXPECT_LT(before.velocity_ratio, 0.9);
}

TEST(VioScale, SyntheticTranslationWithTheIndoorSetIsWithinItsClaimedSigma) {
  // GIVEN the indoor set as committed (the noise model measured on the simulator's floor,
  // daemon/vio/README.md "The measured alignment error")
  const VioOptions opt = indoor_without_zupt();
  // WHEN it flies the 1.53 m of SyntheticTranslationKeepsScale
  const ScaleRun r = fly(opt);
  // THEN its speed error is within twice the speed sigma the filter claims. Measured 2026-12-23:
  // ratio 1.057 with a claimed sigma of 7.5 %, end error 0.104 m: on this texture the aligned
  // pixels drift faster than on the simulator's floor (young tracks 0.09 px, 0.53 px over a
  // track), so the set's bearing random walk (1e-6 rad^2/s) is small for it, while the gentle
  // simulated flights' Monte-Carlo NEES passes with it.
  EXPECT_LT(std::abs(r.velocity_ratio - 1.0), 2.0 * r.velocity_sigma_rel);
}

// The cheap moving flight of the default suite (the simulated square and gentle flights need
// exports of minutes of CPU; they run with -DKESTREL_VIO_SIM_MOVING=ON): one side of the 180 m
// square at its speed and height with the outdoor set as it is flown (zero-velocity updates,
// patch warping, re-extraction): still 2 s, 3 m in 6 s (minimum jerk, 0.94 m/s at most), still
// 2.5 s, the camera 1.394 m over the plane (the simulated ZR300 at the paper's 1.288 m) while the
// set's first depth guess is 1.30 m (7 % short, as on the square).
TEST(VioScale, OutdoorSetFliesOneSquareSide) {
  // GIVEN the outdoor set and the flight above (exact IMU, ~2 s of CPU)
  const VioOptions opt = load_vio_options(KESTREL_SOURCE_DIR "/config/vio_outdoor.yaml");
  Line side;
  side.T_s = 6.0;
  side.d_m = Vec3(3.0, 0.0, 0.0);
  side.p0 = Vec3(0.0, 0.0, 1.394);
  // WHEN it flies
  const ScaleRun r = fly(opt, side, 10'500'000'000);
  // THEN the velocity keeps the scale within 3 % and the end error is within 1 % of the side
  // (measured 2026-12-15: ratio 0.986, end error 6.4 mm; 2026-12-23 with the measured noise model:
  // 1.001, 2.5 mm). A guard of the outdoor set on a moving
  // flight, not a pin of the square's causes: 6 s are too short for them (re-extraction at the
  // updated pixel: 0.988 / 5.8 mm; ROVIO's yaw variance: 0.986 / 7.1 mm).
  EXPECT_NEAR(r.velocity_ratio, 1.0, 0.03);
  EXPECT_LT(r.end_error_m, 0.01 * 3.0);
}

// The gyroscope's white noise (the ZR300's density, the outdoor set's assumption) on the side
// above: on the simulated square it lowers the landmarks' distance ratio by 3-4 % in 30 s on
// every seed tried (daemon/vio/README.md, "Gyroscope noise and the scale"); on this synthetic
// side it spreads the scale but does not bias it. What it lacks is not the sensor pipeline but
// the square's weak excitation: the slow side below (DISABLED_GyroNoiseLowersTheScaleOnASlowSide)
// reproduces the loss without the simulator.
TEST(VioScale, GyroNoiseSpreadsButDoesNotBiasTheScaleOnASyntheticSide) {
  // GIVEN the outdoor set, the side of OutdoorSetFliesOneSquareSide and 4 seeds of gyro noise
  const VioOptions opt = load_vio_options(KESTREL_SOURCE_DIR "/config/vio_outdoor.yaml");
  Line side;
  side.T_s = 6.0;
  side.d_m = Vec3(3.0, 0.0, 0.0);
  side.p0 = Vec3(0.0, 0.0, 1.394);
  // WHEN each flies (~2.5 s of CPU each)
  double sum = 0.0;
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    sum += fly(opt, side, 10'500'000'000, 0.0018685, seed).velocity_ratio;
  }
  // THEN the mean velocity ratio is the noise-free one's (0.986) within 3 % (measured 2026-12-15:
  // 1.014, 0.962, 1.019, 1.000, mean 0.999; with a 0.106 m lever arm 1.020, 0.969, 1.028, 1.006;
  // 2026-12-23 with the measured noise model: 0.999, 0.984, 1.011, 1.009, mean 1.001)
  EXPECT_NEAR(sum / 4.0, 1.0, 0.03);
}

// The slow side of the two experiments below: the outdoor set with the true first depth, with the
// rest before take-off as a zero rotation (rest) and without (rovio), and the 15 m side in 30 s at
// the camera's 1.394 m.
struct SlowSide {
  VioOptions rest, rovio;
  Line side;
};
SlowSide slow_side() {
  SlowSide s;
  s.rest = load_vio_options(KESTREL_SOURCE_DIR "/config/vio_outdoor.yaml");
  with_the_earlier_noise_model(&s.rest);
  s.rest.init_inverse_distance_per_m = 1.0 / 1.394;
  s.rest.rest_zero_rotation = true;
  s.rovio = s.rest;
  s.rovio.rest_zero_rotation = false;
  s.side.T_s = 30.0;
  s.side.d_m = Vec3(15.0, 0.0, 0.0);
  s.side.p0 = Vec3(0.0, 0.0, 1.394);
  return s;
}

// The loss of the simulated square without the simulator (daemon/vio/README.md, "Gyroscope noise
// and the scale", "The rest before take-off"): the square's first side as a synthetic flight,
// 15 m in 30 s with the minimum-jerk profile (peak 0.94 m/s, at most 0.1 m/s^2, like the exported
// side's minimum snap) after 2 s at rest, over the periodic textured plane at the camera's
// 1.394 m, the true first depth, exact IMU and then the ZR300's gyro white noise. With ROVIO's
// prediction through the rest the noise lowers the scale (noise-free 0.984, seeds 1-3 0.942 /
// 0.937 / 0.964, 1-9 mean 0.937), which the fast side above (0.48 m/s^2) does not show; with the
// rest as a zero rotation (rest_zero_rotation) it holds (noise-free 0.980, seeds 1-3 0.948 /
// 0.998 / 1.042, 1-9 mean 0.985). Not in the default run (~100 s):
//   build/tests/kestrel_vio_scale_test --gtest_also_run_disabled_tests --gtest_filter='*SlowSide*'
TEST(VioScale, DISABLED_GyroNoiseLowersTheScaleOnASlowSideUnlessTheRestIsAZeroRotation) {
  // GIVEN the outdoor set with the true first depth and the slow 15 m side, with and without the
  // rest as a zero rotation
  const SlowSide slow = slow_side();
  const VioOptions& rest = slow.rest;
  const VioOptions& rovio = slow.rovio;
  Line side = slow.side;
  constexpr int64_t kEnd_ns = 32'500'000'000;
  // WHEN each flies with 3 seeds of the ZR300's gyro white noise, the rest also with an exact IMU
  const double clean = fly(rest, side, kEnd_ns, 0.0, 1, /*periodic_plane=*/true).velocity_ratio;
  double sum_rest = 0.0, sum_rovio = 0.0;
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    sum_rest += fly(rest, side, kEnd_ns, 0.0018685, seed, true).velocity_ratio;
    sum_rovio += fly(rovio, side, kEnd_ns, 0.0018685, seed, true).velocity_ratio;
  }
  // THEN the exact IMU keeps the scale within 3 %; through the rest with ROVIO's prediction the
  // noise lowers it by more than 2 % (measured 2026-12-23: 0.948 against 0.980), as a zero
  // rotation it stays within 2 % (0.996)
  EXPECT_NEAR(clean, 1.0, 0.03);
  EXPECT_LT(sum_rovio / 3.0, clean - 0.02);
  EXPECT_NEAR(sum_rest / 3.0, clean, 0.02);
}

// Why the rest as a zero rotation does not carry over to the exported flights
// (daemon/vio/README.md, "The rest before take-off"): the slow side above with a multirotor's pitch
// toward its acceleration (at most 10 mrad, 3 mrad/s). Pitching forward while translating forward
// moves the image of a downward camera both ways at once, so the static detection (and the 0.2 px
// of the rest) calls the slow start still while the vehicle already turns; the zero-rotation
// prediction misses that turn and the scale drops even with an exact IMU. Not in the default run
// (~30 s).
TEST(VioScale, DISABLED_TheRestAsAZeroRotationMissesTheSlowStartsPitch) {
  // GIVEN the slow side with the pitch, exact IMU, with and without the rest as a zero rotation
  const SlowSide slow = slow_side();
  const VioOptions& rest = slow.rest;
  const VioOptions& rovio = slow.rovio;
  Line side = slow.side;
  side.tilt_gain = 1.0;
  // WHEN each flies
  const double with_rest = fly(rest, side, 32'500'000'000, 0.0, 1, true).velocity_ratio;
  const double without = fly(rovio, side, 32'500'000'000, 0.0, 1, true).velocity_ratio;
  // THEN without the rest the exact IMU keeps the scale (measured 2026-12-23: 0.980), with it the
  // scale is more than 2 % lower (0.944). (With the ZR300's gyro noise, seeds 1-9, by hand:
  // without 0.934 on average, with 0.939: the rest's gain on the unpitched side, 0.937 -> 0.985,
  // is gone.)
  EXPECT_NEAR(without, 1.0, 0.03);
  EXPECT_LT(with_rest, without - 0.02);
}

TEST(VioScale, TheAlignedPixelsAreUnbiasedButNotAsPreciseAsClaimed) {
  // GIVEN the flight with the indoor set, WHEN it runs
  const ScaleRun r = fly(indoor_without_zupt());
  // THEN the aligned pixel flow is the true flow (no bias in the measurement) while its error
  // against the truth is well above the ~0.1 px the photometric information claims
  EXPECT_NEAR(r.flow_ratio, 1.0, 0.01);
  EXPECT_GT(r.pixel_rms_px, 0.2);
  EXPECT_LT(r.pixel_rms_px, 2.0);
}

TEST(VioScale, IdealBearingUpdate) {
  // GIVEN the filter's state, prediction and covariance propagation (the indoor process noise),
  // 12 landmarks on the plane that stay in view, the velocity and attitude priors of the filter's
  // initialisation
  const Line line;
  const VioOptions opt = indoor_without_zupt();
  constexpr int kLandmarks = 12;
  State x;
  x.landmarks.resize(kLandmarks);
  x.q_o_v = line.q;
  const Mat3 R_o_c = line.q.toRotationMatrix();
  std::vector<Vec3> points;
  for (int i = 0; i < kLandmarks; ++i) {
    const double a = 2.0 * M_PI * i / kLandmarks;
    points.push_back(Vec3(0.75 + 1.2 * std::cos(a), 0.15 + 1.2 * std::sin(a), 0.0));
    const Vec3 p_c = R_o_c.transpose() * (points[i] - line.p0);
    x.landmarks[i].active = true;
    x.landmarks[i].mu_c = Bearing::from_vector(p_c);
    x.landmarks[i].rho_per_m = 1.0 / p_c.norm();
  }
  const int n = x.dim();
  using I = StateIndex;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
  P.block<3, 3>(I::kVel, I::kVel) = opt.init_velocity_var_m2ps2.asDiagonal();
  P.block<3, 3>(I::kAtt, I::kAtt) = opt.init_attitude_var_rad2.asDiagonal();
  P.block<3, 3>(I::kAccBias, I::kAccBias) = opt.init_accel_bias_var_m2ps4.asDiagonal();
  for (int i = 0; i < kLandmarks; ++i) {
    const int o = I::landmark(i);
    P(o, o) = P(o + 1, o + 1) = opt.init_bearing_var_rad2;
    P(o + 2, o + 2) = opt.init_inverse_distance_rel_var * std::pow(x.landmarks[i].rho_per_m, 2);
  }
  constexpr double kSigma_rad = 3e-4;  // ~0.08 px at the fisheye's focal length
  constexpr double dt = 0.005;
  double v_est = 0.0, v_true_sum = 0.0;
  // WHEN it flies the line with exact IMU readings and the true bearings at ~30 Hz
  for (int k = 1; k <= 2400; ++k) {
    const double t = k * dt;
    double s0, s1, s2;
    line.s(t, &s0, &s1, &s2);
    const ImuReading m{Vec3::Zero(), line.q.conjugate() * (s2 * line.d_m + Vec3(0, 0, kG))};
    PredictionJacobian F;
    const State next = predict(x, m, dt, kG, &F);
    propagate_covariance(x, F, opt.process_noise, dt, false, &P);
    x = next;
    if (k % 7 != 0) continue;
    // e(x) = truth (-) mu(x), e(x (+) dx) ~ e + D dx: the EKF update with -e as the innovation.
    const Vec3 p_c = line.p(t);
    Eigen::VectorXd r(2 * kLandmarks);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2 * kLandmarks, n);
    for (int i = 0; i < kLandmarks; ++i) {
      const Bearing truth = Bearing::from_vector(R_o_c.transpose() * (points[i] - p_c));
      Mat2 D;
      r.segment<2>(2 * i) = -boxminus(truth, x.landmarks[i].mu_c, nullptr, &D);
      H.block<2, 2>(2 * i, I::bearing(i)) = D;
    }
    const Eigen::MatrixXd S =
        H * P * H.transpose() +
        kSigma_rad * kSigma_rad * Eigen::MatrixXd::Identity(2 * kLandmarks, 2 * kLandmarks);
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    x = boxplus(x, K * r);
    P = P - K * H * P;
    P = 0.5 * (P + P.transpose()).eval();
    const Vec3 v_true = line.q.conjugate() * (s1 * line.d_m);
    if (v_true.norm() > 0.1) {
      v_est += x.v_v_mps.dot(v_true.normalized());
      v_true_sum += v_true.norm();
    }
  }
  // THEN the velocity keeps its scale
  std::printf("ideal bearings: velocity ratio %.4f\n", v_est / v_true_sum);
  EXPECT_NEAR(v_est / v_true_sum, 1.0, 0.005);
}

}  // namespace
}  // namespace kestrel::vio
