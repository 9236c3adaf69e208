// The VIO on a simulated flight, through the same input path as kestreld's replay: an ASL folder
// written by `kestrel-sim --export-euroc DIR` (sim/zr300/euroc_export.h) read back by
// daemon/vi_sensor's ReplaySource into an EstimatorInput (the queues the live ViDriver fills),
// converted by daemon/vio/vi_input.h and fed to VioFilter. Errors against the exported ground
// truth (state_groundtruth_estimate0: the body B in the world w at every IMU row).
//
// Frames. The filter estimates T_o_v (o: its odometry frame, gravity-aligned, yaw 0 and origin at
// the IMU's position at initialisation). The truth gives T_w_v = T_w_b T_b_v (T_b_v from the
// IMU's sensor.yaml). o is placed in w by the gauge freedoms only, at the filter's first frame t0:
//   T_w_o = [Rz(yaw(R_w_v(t0)) - yaw(R_o_v(t0))), p_w_v(t0) - Rz(.) p_o_v(t0)],
// i.e. position and yaw (unobservable) from the truth, roll and pitch NOT aligned (the filter's
// gravity estimate stays part of the error). Position error e_p = T_w_o p_o_v - p_w_v.
//
// Consistency (NEES). Position and yaw are the unobservable directions of VIO (their covariance
// grows without bound and the gauge above zeroes their error at t0), so the NEES is evaluated on
// the observable part of the state: the robocentric velocity v_v and the tilt (attitude error
// orthogonal to gravity), 5 dof:
//   e_v = R_w_v^T v_w_v - v_v,   dtheta = Log(R_o_v^T R_o_v,true) with R_o_v,true = R_w_o^T R_w_v
//   (both truth (-) estimate: observable_error below),
//   e_t = B^T dtheta, B (3x2) an orthonormal basis of the plane orthogonal to g_v = R_o_v^T e_z
//   (the component along g_v is a rotation about the world vertical: yaw),
//   NEES_k = [e_v; e_t]^T [[P_vv, P_vt B]; [B^T P_tv, B^T P_tt B]]^-1 [e_v; e_t].
// For a consistent filter NEES_k ~ chi^2(5): its two-sided 95 % interval is
// [chi2_5(0.025), chi2_5(0.975)] = [0.8312, 12.8325] per frame. Over a run with N frames the
// time average of a consistent filter lies within 5 (1 +- 1.96 sqrt(2 / (5 N_eff))), N_eff the
// number of independent samples; the errors of a filter are correlated over its time constants,
// so we take N_eff = duration / 1 s (conservative: wider bounds than N_eff = frames).
#pragma once

#include <cmath>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/kalibr/kalibr_import.h"
#include "common/dataset/asl_dataset.h"
#include "common/camera/camera_model.h"
#include "common/math/so3.h"
#include "common/time/clock.h"
#include "daemon/vi_sensor/replay_source.h"
#include "daemon/vio/state.h"
#include "daemon/vio/vi_input.h"
#include "daemon/vio/vio_filter.h"
#include "daemon/vio/vio_options.h"

namespace kestrel::vio::test {

// chi^2 quantiles for 5 dof (two-sided 95 %).
inline constexpr double kChi2Dof5Lower = 0.8312;
inline constexpr double kChi2Dof5Upper = 12.8325;
inline constexpr int kNeesDof = 5;
// One independent NEES sample per second of flight (see the header comment).
inline constexpr double kNeesCorrelationTime_s = 1.0;

struct FlightSample {
  int64_t t_ns = 0;
  Eigen::Vector3d p_w_v_est = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_w_v_true = Eigen::Vector3d::Zero();
  double nees = 0.0;  // 5 dof, see above
  int tracked = 0;
  double distance_m = 0.0;  // flown by the IMU (truth) since t0
};

struct FlightResult {
  std::vector<FlightSample> samples;
  int frames = 0;
  int min_tracked = 1000;  // after the first second
  double position_rms_m = 0.0;
  double final_error_m = 0.0;
  double distance_m = 0.0;
  double mean_nees = 0.0;
  double nees_inside_fraction = 0.0;  // frames within [kChi2Dof5Lower, kChi2Dof5Upper]
  double nees_mean_lower = 0.0, nees_mean_upper = 0.0;  // bounds for mean_nees
  double duration_s = 0.0;
  double cpu_ms_per_frame = 0.0;
  int detection_frames = 0;  // frames that ran the feature detection
  int features_added = 0;
};

// Ground truth T_w_v at t (linear in position, slerp in rotation between rows).
struct TruthTrack {
  std::vector<dataset::AslGroundTruth> rows;
  Eigen::Quaterniond q_b_v = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_b_v = Eigen::Vector3d::Zero();

  bool at(int64_t t_ns, Eigen::Vector3d* p_w_v, Eigen::Quaterniond* q_w_v,
          Eigen::Vector3d* v_w_v) const {
    if (rows.empty() || t_ns < rows.front().t_ns || t_ns > rows.back().t_ns) return false;
    size_t lo = 0, hi = rows.size() - 1;
    while (hi - lo > 1) {
      const size_t mid = (lo + hi) / 2;
      (rows[mid].t_ns <= t_ns ? lo : hi) = mid;
    }
    const auto& a = rows[lo];
    const auto& b = rows[hi];
    const double f = hi == lo ? 0.0
                              : static_cast<double>(t_ns - a.t_ns) /
                                    static_cast<double>(b.t_ns - a.t_ns);
    const Eigen::Vector3d p_w_b = a.p_w_b_m + f * (b.p_w_b_m - a.p_w_b_m);
    const Eigen::Quaterniond q_w_b = a.q_w_b.slerp(f, b.q_w_b).normalized();
    const Eigen::Vector3d v_w_b = a.v_w_b_mps + f * (b.v_w_b_mps - a.v_w_b_mps);
    *q_w_v = (q_w_b * q_b_v).normalized();
    *p_w_v = p_w_b + q_w_b * p_b_v;
    // The lever arm's velocity (omega x r) is below 1 mm/s for the scripted flights' rates and a
    // 1 cm lever arm; neglected.
    *v_w_v = v_w_b;
    return true;
  }
};

// The observable error of the estimate x with covariance P (the header comment): the robocentric
// velocity and the tilt against the true v_v and R_o_v (the truth in the filter's o). Both errors
// are true (-) estimate, the filter's own convention (state.h: true = estimate (+) delta, delta ~
// N(0, P)); with opposite signs the velocity-tilt cross-covariance would enter with the wrong sign.
struct ObservableError {
  Eigen::Vector3d e_v;                 // v_v,true - v_v [m/s]
  Eigen::Vector3d dtheta;              // Log(R_o_v^T R_o_v,true) [rad]
  Eigen::Matrix<double, 3, 2> B;       // basis orthogonal to gravity in v
  Eigen::Matrix<double, 5, 1> e;       // [e_v; B^T dtheta]
  Eigen::Matrix<double, 5, 5> T;       // its covariance from P
  double nees = 0.0;                   // e^T T^-1 e, chi^2(5) for a consistent filter
};

inline ObservableError observable_error(const State& x, const Eigen::MatrixXd& P,
                                        const Eigen::Vector3d& v_v_true,
                                        const Eigen::Matrix3d& R_o_v_true) {
  ObservableError r;
  const Eigen::Matrix3d R_o_v = x.q_o_v.toRotationMatrix();
  r.e_v = v_v_true - x.v_v_mps;
  r.dtheta = math::log(Eigen::Matrix3d(R_o_v.transpose() * R_o_v_true));
  const Eigen::Vector3d g_v = R_o_v.transpose() * Eigen::Vector3d::UnitZ();
  Eigen::Vector3d b1 = g_v.cross(Eigen::Vector3d::UnitX());
  if (b1.norm() < 0.1) b1 = g_v.cross(Eigen::Vector3d::UnitY());
  b1.normalize();
  const Eigen::Vector3d b2 = g_v.cross(b1).normalized();
  r.B << b1, b2;
  Eigen::Matrix<double, 5, 6> A = Eigen::Matrix<double, 5, 6>::Zero();
  A.topLeftCorner<3, 3>().setIdentity();
  A.bottomRightCorner<2, 3>() = r.B.transpose();
  using I = StateIndex;
  Eigen::Matrix<double, 6, 6> Pvt;
  Pvt.topLeftCorner<3, 3>() = P.block<3, 3>(I::kVel, I::kVel);
  Pvt.topRightCorner<3, 3>() = P.block<3, 3>(I::kVel, I::kAtt);
  Pvt.bottomLeftCorner<3, 3>() = P.block<3, 3>(I::kAtt, I::kVel);
  Pvt.bottomRightCorner<3, 3>() = P.block<3, 3>(I::kAtt, I::kAtt);
  r.T = A * Pvt * A.transpose();
  r.e << r.e_v, r.B.transpose() * r.dtheta;
  r.nees = r.e.dot(r.T.ldlt().solve(r.e));
  return r;
}

inline double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Runs `options` on the ASL folder `dir` (written by --export-euroc). Images get the camchain's
// timeshift_cam_imu (Kalibr: t_imu = t_cam + shift; the export's images show mid-exposure).
inline FlightResult run_flight(const std::string& dir, VioOptions options,
                               bool verbose = false) {
  FlightResult res;
  vi_sensor::EstimatorInput input(/*image_capacity=*/4, /*imu_capacity=*/4000);
  vi_sensor::ReplaySource replay(dir, vi_sensor::ReplayOptions{}, input,
                                 /*imu_lead_ns=*/500'000'000);
  const dataset::AslReader& reader = replay.reader();
  const calib::ImportedCameras cams = calib::import_kalibr_camchain(dir + "/camchain-imucam.yaml");
  const calib::CameraCalibration& cam = cams.cameras.at(0);
  const int64_t shift_ns = std::llround(cam.timeshift_cam_imu_s * 1e9);
  const math::Transform T_v_c = cam.T_c_v.inverse();
  options.q_v_c = T_v_c.rotation();
  options.p_v_c_m = T_v_c.translation();
  VioFilter filter(options, cam.intrinsics);

  TruthTrack truth;
  truth.rows = reader.ground_truth();
  const Eigen::Matrix4d T_b_v = reader.imu_info().T_b_s;
  truth.q_b_v = Eigen::Quaterniond(Eigen::Matrix3d(T_b_v.topLeftCorner<3, 3>())).normalized();
  truth.p_b_v = T_b_v.topRightCorner<3, 1>();

  // Print every this many frames when verbose ($KESTREL_VIO_SIM_PRINT_EVERY, default 10 s).
  const char* every_env = std::getenv("KESTREL_VIO_SIM_PRINT_EVERY");
  const int print_every = every_env != nullptr ? std::max(1, std::atoi(every_env)) : 300;
  if (every_env != nullptr) verbose = true;
  // Per-frame trace for offline analysis ($KESTREL_VIO_SIM_TRACE=FILE, off by default): time,
  // estimated and true p_w_v and v_w_v, yaw error, tilt error, the landmarks' median distance
  // ratio (estimated / true, the true one from the ray along the estimated bearing from the true
  // camera pose to the simulated ground z = 0), the accelerometer bias, static / ZUPT / refreshed.
  const char* trace_env = std::getenv("KESTREL_VIO_SIM_TRACE");
  std::FILE* trace = trace_env != nullptr ? std::fopen(trace_env, "w") : nullptr;
  // Per-frame NEES decomposition ($KESTREL_VIO_SIM_NEES_TRACE=PREFIX, off by default; one file
  // PREFIX_<folder name>.txt per flight; columns in scripts/vio-nees-decompose): the true speed and
  // velocity in w, the velocity error in w projected on along-track (the true horizontal velocity's
  // direction, x of w while slower than 0.05 m/s), across-track and vertical with the filter's
  // sigma of each, the tilt error about the same two horizontal axes with its sigmas, the 5-dof
  // NEES and those of the velocity (3 dof) and tilt (2 dof) blocks, the accelerometer and gyro
  // biases' errors and sigmas (v), static / ZUPT / tracked.
  std::FILE* nees_trace = nullptr;
  if (const char* nt = std::getenv("KESTREL_VIO_SIM_NEES_TRACE"); nt != nullptr) {
    const std::string name = std::filesystem::path(dir).filename().string();
    nees_trace = std::fopen((std::string(nt) + "_" + name + ".txt").c_str(), "w");
  }
  // Diagnostic ($KESTREL_VIO_SIM_GYRO_NOISE="DENSITY SEED [AXES T0 T1]", off by default): white
  // noise of DENSITY rad/s/sqrt(Hz) added to the gyroscope rows (std DENSITY sqrt(rate), the
  // export's IMU rate), on the axes of v in the bit mask AXES (1 x, 2 y, 4 z; default 7) and for
  // the rows T0 <= t < T1 seconds after the export's first IMU row (default all).
  double gyro_noise_sigma = 0.0, gyro_noise_t0 = 0.0, gyro_noise_t1 = 1e9;
  int gyro_noise_axes = 7;
  std::mt19937_64 gyro_rng(1);
  std::normal_distribution<double> gyro_normal(0.0, 1.0);
  if (const char* gn = std::getenv("KESTREL_VIO_SIM_GYRO_NOISE"); gn != nullptr) {
    double density = 0.0;
    unsigned long long seed = 1;
    if (std::sscanf(gn, "%lf %llu %d %lf %lf", &density, &seed, &gyro_noise_axes, &gyro_noise_t0,
                    &gyro_noise_t1) >= 1) {
      gyro_noise_sigma = density * std::sqrt(reader.imu_info().rate_hz);
      gyro_rng.seed(seed);
    }
  }
  // Diagnostic ($KESTREL_VIO_SIM_PIXEL_STATS set, off by default): the aligned pixels against the
  // truth. A landmark's scene point is where the TRUE camera's ray through its first aligned pixel
  // meets the floor (z = 0 in w); later, its true pixel is that point projected by the true
  // camera. Printed per track age (frames since detection; re-extractions keep the landmark): the
  // RMS error per axis and the RMS frame-to-frame change of the error, the white part.
  const bool pixel_stats = std::getenv("KESTREL_VIO_SIM_PIXEL_STATS") != nullptr;
  constexpr int kAgeBins = 8;
  const int age_edges[kAgeBins + 1] = {1, 2, 4, 8, 16, 32, 64, 128, 1 << 30};
  constexpr int kFlowBins = 5;  // by the true flow since the previous frame [px]
  const double flow_edges[kFlowBins + 1] = {0.0, 0.25, 1.0, 2.0, 4.0, 1e9};
  double flow_dsq[kFlowBins] = {}, flow_sq[kFlowBins] = {}, flow_along[kFlowBins] = {};
  int flow_n[kFlowBins] = {};
  double lag_ef = 0.0, lag_ff = 0.0;  // least-squares lag: sum e.flow / sum flow.flow [frames]
  double pix_sq[kAgeBins] = {}, pix_dsq[kAgeBins] = {};
  int pix_n[kAgeBins] = {}, pix_dn[kAgeBins] = {};
  struct PixelTrack {
    Eigen::Vector3d X_w;
    Eigen::Vector2d e_prev;
    int age_prev;
    Eigen::Vector2d uv_true_prev;
  };
  std::map<int64_t, PixelTrack> pixel_tracks;
  bool aligned = false;
  Eigen::Matrix3d R_w_o = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_w_o = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_prev_true = Eigen::Vector3d::Zero();
  double sq_sum = 0.0, nees_sum = 0.0;
  int inside = 0;
  int64_t t0_ns = 0;
  double cpu_s = 0.0;
  time::WallClock clock;
  while (replay.step(clock, 1) || input.images.size() + input.imu.size() > 0) {
    while (auto s = input.imu.try_pop()) {
      ImuSample m = to_vio(*s);
      if (gyro_noise_sigma > 0.0) {
        const double ts = 1e-9 * static_cast<double>(m.t_ns - reader.imu().front().t_ns);
        for (int k = 0; k < 3; ++k) {
          const double n = gyro_noise_sigma * gyro_normal(gyro_rng);
          if ((gyro_noise_axes >> k & 1) != 0 && ts >= gyro_noise_t0 && ts < gyro_noise_t1) {
            m.gyro_radps[k] += n;
          }
        }
      }
      filter.add_imu(m);
    }
    auto img = input.images.try_pop();
    if (!img) continue;
    ImageView view = to_vio(*img);
    view.t_ns += shift_ns;
    const std::clock_t c0 = std::clock();
    const FrameReport rep = filter.add_image(view);
    cpu_s += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    res.detection_frames += rep.detected ? 1 : 0;
    res.features_added += rep.added;
    if (!rep.initialised) continue;
    Eigen::Vector3d p_w_v, v_w_v;
    Eigen::Quaterniond q_w_v;
    if (!truth.at(view.t_ns, &p_w_v, &q_w_v, &v_w_v)) continue;
    if (pixel_stats) {
      const Eigen::Matrix3d R_w_c = q_w_v.toRotationMatrix() * T_v_c.rotation().toRotationMatrix();
      const Eigen::Vector3d p_w_c = p_w_v + q_w_v * T_v_c.translation();
      for (const LandmarkOutput& l : filter.landmarks()) {
        if (l.age_frames == 0) {
          Eigen::Vector3d b;
          if (!camera::unproject(cam.intrinsics, l.uv_px, &b)) continue;
          const Eigen::Vector3d d = R_w_c * b;
          if (!(d.z() < -1e-3)) continue;
          pixel_tracks[l.id] = {p_w_c + (-p_w_c.z() / d.z()) * d, Eigen::Vector2d::Zero(), 0,
                                l.uv_px};
          continue;
        }
        const auto it = pixel_tracks.find(l.id);
        Eigen::Vector2d uv_true;
        if (it == pixel_tracks.end() || !l.tracked ||
            !camera::project(cam.intrinsics, R_w_c.transpose() * (it->second.X_w - p_w_c),
                             &uv_true)) {
          continue;
        }
        const Eigen::Vector2d e = l.uv_px - uv_true;
        int bin = 0;
        while (bin + 1 < kAgeBins && l.age_frames >= age_edges[bin + 1]) ++bin;
        pix_sq[bin] += e.squaredNorm();
        ++pix_n[bin];
        if (it->second.age_prev == l.age_frames - 1) {
          pix_dsq[bin] += (e - it->second.e_prev).squaredNorm();
          ++pix_dn[bin];
          const Eigen::Vector2d flow = uv_true - it->second.uv_true_prev;
          int fb = 0;
          while (fb + 1 < kFlowBins && flow.norm() >= flow_edges[fb + 1]) ++fb;
          flow_dsq[fb] += (e - it->second.e_prev).squaredNorm();
          flow_sq[fb] += e.squaredNorm();
          // the error along the flow, relative to the flow: a time offset shows as a constant
          if (flow.norm() > 1e-6) flow_along[fb] += e.dot(flow.normalized()) / flow.norm();
          lag_ef += e.dot(flow);
          lag_ff += flow.squaredNorm();
          ++flow_n[fb];
        }
        it->second.uv_true_prev = uv_true;
        it->second.e_prev = e;
        it->second.age_prev = l.age_frames;
      }
    }
    const State& x = filter.state();
    const Eigen::Matrix3d R_o_v = x.q_o_v.toRotationMatrix();
    if (!aligned) {
      const double dyaw = yaw_of(q_w_v.toRotationMatrix()) - yaw_of(R_o_v);
      R_w_o = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      p_w_o = p_w_v - R_w_o * x.p_o_v_m;
      aligned = true;
      t0_ns = view.t_ns;
      p_prev_true = p_w_v;
      continue;
    }
    ++res.frames;
    FlightSample s;
    s.t_ns = view.t_ns;
    s.tracked = rep.tracked;
    s.p_w_v_est = R_w_o * x.p_o_v_m + p_w_o;
    s.p_w_v_true = p_w_v;
    res.distance_m += (p_w_v - p_prev_true).norm();
    p_prev_true = p_w_v;
    s.distance_m = res.distance_m;
    sq_sum += (s.p_w_v_est - p_w_v).squaredNorm();
    if (view.t_ns - t0_ns > 1'000'000'000) res.min_tracked = std::min(res.min_tracked, rep.tracked);
    // NEES of (v_v, tilt).
    const Eigen::Matrix3d R_v_w = q_w_v.toRotationMatrix().transpose();
    const ObservableError oe = observable_error(
        x, filter.covariance(), R_v_w * v_w_v, R_w_o.transpose() * q_w_v.toRotationMatrix());
    const Eigen::Vector3d& e_v = oe.e_v;
    const Eigen::Vector3d& dtheta = oe.dtheta;
    const Eigen::Matrix<double, 3, 2>& B = oe.B;
    const Eigen::Matrix<double, 5, 5>& T = oe.T;
    s.nees = oe.nees;
    using I = StateIndex;
    const Eigen::MatrixXd& P = filter.covariance();
    const Eigen::Vector3d g_v = R_o_v.transpose() * Eigen::Vector3d::UnitZ();
    nees_sum += s.nees;
    inside += (s.nees >= kChi2Dof5Lower && s.nees <= kChi2Dof5Upper) ? 1 : 0;
    if (verbose && res.frames % print_every == 0) {
      const double nees_v = e_v.dot(T.topLeftCorner<3, 3>().ldlt().solve(e_v));
      const Eigen::Vector2d e_t = B.transpose() * dtheta;
      const double nees_t = e_t.dot(T.bottomRightCorner<2, 2>().ldlt().solve(e_t));
      std::printf(
          "t %6.1f s tracked %2d err %.4f m dist %.1f m nees %.2f (v %.2f tilt %.2f) |ev| %.4f "
          "(sd %.4f) tilt %.5f (sd %.5f) zupt %d st %d out %d lost %d add %d rem %d nis %.2f "
          "ep %.3f %.3f %.3f\n",
          1e-9 * static_cast<double>(view.t_ns - t0_ns), rep.tracked, (s.p_w_v_est - p_w_v).norm(),
          res.distance_m, s.nees, nees_v, nees_t, e_v.norm(),
          std::sqrt(T.topLeftCorner<3, 3>().trace()), e_t.norm(),
          std::sqrt(T.bottomRightCorner<2, 2>().trace()), rep.zero_velocity_update, rep.is_static,
          rep.outliers, rep.lost, rep.added, rep.removed, rep.mean_gate_nis,
          s.p_w_v_est.x() - p_w_v.x(), s.p_w_v_est.y() - p_w_v.y(), s.p_w_v_est.z() - p_w_v.z());
    }
    if (nees_trace != nullptr) {
      const Eigen::Matrix3d R_w_v = q_w_v.toRotationMatrix();
      Eigen::Vector3d along(v_w_v.x(), v_w_v.y(), 0.0);
      if (along.norm() < 0.05) along = Eigen::Vector3d::UnitX();
      along.normalize();
      const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(along);
      Eigen::Matrix3d U;
      U << along, across, Eigen::Vector3d::UnitZ();  // columns: the axes in w
      // Velocity error and covariance in w (the gauge's yaw is the truth's to first order).
      const Eigen::Vector3d e_w = R_w_v * e_v;
      const Eigen::Matrix3d P_w = R_w_v * T.topLeftCorner<3, 3>() * R_w_v.transpose();
      const Eigen::Vector3d e_u = U.transpose() * e_w;
      const Eigen::Matrix3d P_u = U.transpose() * P_w * U;
      // Tilt error about along / across (w), covariance B P_tt B^T taken to w.
      const Eigen::Matrix3d P_tt_w = R_w_v * B * T.bottomRightCorner<2, 2>() * B.transpose() *
                                     R_w_v.transpose();
      const Eigen::Vector3d t_w = R_w_v * (B * (B.transpose() * dtheta));
      const double nees_v = e_v.dot(T.topLeftCorner<3, 3>().ldlt().solve(e_v));
      const Eigen::Vector2d e_t = B.transpose() * dtheta;
      const double nees_t = e_t.dot(T.bottomRightCorner<2, 2>().ldlt().solve(e_t));
      const auto row = std::lower_bound(
          truth.rows.begin(), truth.rows.end(), view.t_ns,
          [](const dataset::AslGroundTruth& g, int64_t t) { return g.t_ns < t; });
      const dataset::AslGroundTruth& g = row != truth.rows.end() ? *row : truth.rows.back();
      const Eigen::Vector3d eba = x.ba_v_mps2 - g.accel_bias_mps2;
      const Eigen::Vector3d ebg = x.bg_v_radps - g.gyro_bias_radps;
      std::fprintf(nees_trace, "%.4f %.5f %.5f %.5f %.5f",
                   1e-9 * static_cast<double>(view.t_ns - t0_ns), v_w_v.norm(), v_w_v.x(),
                   v_w_v.y(), v_w_v.z());
      for (int k = 0; k < 3; ++k) {
        std::fprintf(nees_trace, " %.6f %.6f", e_u[k], std::sqrt(P_u(k, k)));
      }
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d a = U.col(k);
        std::fprintf(nees_trace, " %.7f %.7f", a.dot(t_w), std::sqrt(a.dot(P_tt_w * a)));
      }
      std::fprintf(nees_trace, " %.4f %.4f %.4f", s.nees, nees_v, nees_t);
      for (int k = 0; k < 3; ++k) {
        std::fprintf(nees_trace, " %.6f %.6f", eba[k],
                     std::sqrt(P(I::kAccBias + k, I::kAccBias + k)));
      }
      for (int k = 0; k < 3; ++k) {
        std::fprintf(nees_trace, " %.7f %.7f", ebg[k],
                     std::sqrt(P(I::kGyroBias + k, I::kGyroBias + k)));
      }
      std::fprintf(nees_trace, " %d %d %d\n", rep.is_static ? 1 : 0,
                   rep.zero_velocity_update ? 1 : 0, rep.tracked);
    }
    if (trace != nullptr) {
      const Eigen::Matrix3d R_w_v = q_w_v.toRotationMatrix();
      const Eigen::Matrix3d R_w_c = R_w_v * options.q_v_c.toRotationMatrix();
      const Eigen::Vector3d p_w_c = p_w_v + R_w_v * options.p_v_c_m;
      std::vector<double> ratios;
      // Mean (projected estimated bearing - aligned pixel) over the tracked landmarks [px].
      Eigen::Vector2d lag_px = Eigen::Vector2d::Zero();
      int lag_n = 0;
      for (const LandmarkOutput& l : filter.landmarks()) {
        Eigen::Vector2d uv_est;
        if (l.tracked && camera::project(cam.intrinsics, l.bearing_c, &uv_est)) {
          lag_px += uv_est - l.uv_px;
          ++lag_n;
        }
        const Eigen::Vector3d d = R_w_c * l.bearing_c;
        if (d.z() > -0.05 || l.inverse_distance_per_m <= 0.0) continue;
        ratios.push_back((1.0 / l.inverse_distance_per_m) / (-p_w_c.z() / d.z()));
      }
      double med = 0.0;
      if (!ratios.empty()) {
        std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
        med = ratios[ratios.size() / 2];
      }
      const Eigen::Vector3d v_w_est = R_w_o * R_o_v * x.v_v_mps;
      const auto row = std::lower_bound(
          truth.rows.begin(), truth.rows.end(), view.t_ns,
          [](const dataset::AslGroundTruth& g, int64_t t) { return g.t_ns < t; });
      const dataset::AslGroundTruth& g = row != truth.rows.end() ? *row : truth.rows.back();
      const double yaw_err = dtheta.dot(g_v);
      std::fprintf(trace,
                   "%.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.5f %.5f "
                   "%.5f %.4f %.5f %.5f %.5f %d %d %d %.4f %.4f %.6f %.6f %.6f %.6f %.6f %.6f "
                   "%.5f %.5f %.5f\n",
                   1e-9 * static_cast<double>(view.t_ns - t0_ns), s.p_w_v_est.x(),
                   s.p_w_v_est.y(), s.p_w_v_est.z(), p_w_v.x(), p_w_v.y(), p_w_v.z(), v_w_est.x(),
                   v_w_est.y(), v_w_est.z(), v_w_v.x(), v_w_v.y(), v_w_v.z(), yaw_err,
                   (B.transpose() * dtheta).x(), (B.transpose() * dtheta).y(), med,
                   x.ba_v_mps2.x(), x.ba_v_mps2.y(), x.ba_v_mps2.z(), rep.is_static ? 1 : 0,
                   rep.zero_velocity_update ? 1 : 0, rep.patches_refreshed,
                   lag_n > 0 ? lag_px.x() / lag_n : 0.0, lag_n > 0 ? lag_px.y() / lag_n : 0.0,
                   x.bg_v_radps.x(), x.bg_v_radps.y(), x.bg_v_radps.z(), g.gyro_bias_radps.x(),
                   g.gyro_bias_radps.y(), g.gyro_bias_radps.z(), g.accel_bias_mps2.x(),
                   g.accel_bias_mps2.y(), g.accel_bias_mps2.z());
    }
    res.samples.push_back(s);
  }
  if (trace != nullptr) std::fclose(trace);
  if (nees_trace != nullptr) std::fclose(nees_trace);
  if (pixel_stats) {
    std::printf("%s: aligned pixel - true pixel by track age [frames]: RMS per axis, RMS change per "
                "frame per axis [px], samples\n", dir.c_str());
    for (int b = 0; b < kAgeBins; ++b) {
      if (pix_n[b] == 0) continue;
      std::printf("  age %4d..%-6d %.3f %.3f %d\n", age_edges[b], age_edges[b + 1] - 1,
                  std::sqrt(pix_sq[b] / (2.0 * pix_n[b])),
                  pix_dn[b] > 0 ? std::sqrt(pix_dsq[b] / (2.0 * pix_dn[b])) : 0.0, pix_n[b]);
    }
    std::printf("  least-squares lag of the aligned pixels behind the truth: %.4f frames\n",
                lag_ff > 0.0 ? -lag_ef / lag_ff : 0.0);
    std::printf("  by true flow per frame [px]: RMS error, RMS change per frame per axis [px], "
                "mean along-flow error / flow [frames], samples\n");
    for (int b = 0; b < kFlowBins; ++b) {
      if (flow_n[b] == 0) continue;
      std::printf("  flow %5.2f..%-5.2f %.3f %.3f %+.4f %d\n", flow_edges[b], flow_edges[b + 1],
                  std::sqrt(flow_sq[b] / (2.0 * flow_n[b])),
                  std::sqrt(flow_dsq[b] / (2.0 * flow_n[b])), flow_along[b] / flow_n[b],
                  flow_n[b]);
    }
  }
  if (res.frames > 0) {
    res.position_rms_m = std::sqrt(sq_sum / res.frames);
    res.final_error_m = (res.samples.back().p_w_v_est - res.samples.back().p_w_v_true).norm();
    res.mean_nees = nees_sum / res.frames;
    res.nees_inside_fraction = static_cast<double>(inside) / res.frames;
    res.duration_s = 1e-9 * static_cast<double>(res.samples.back().t_ns - t0_ns);
    const double n_eff = std::max(1.0, res.duration_s / kNeesCorrelationTime_s);
    const double half = 1.96 * std::sqrt(2.0 / (kNeesDof * n_eff));
    res.nees_mean_lower = kNeesDof * (1.0 - half);
    res.nees_mean_upper = kNeesDof * (1.0 + half);
    res.cpu_ms_per_frame = 1e3 * cpu_s / res.frames;
  }
  return res;
}

// Wilson-Hilferty approximation of the chi^2 quantile with k dof at the standard-normal z
// (relative error < 1e-3 for k >= 10): k (1 - 2/(9k) + z sqrt(2/(9k)))^3.
inline double chi2_quantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}
inline constexpr double kZ975 = 1.959964;  // standard-normal 97.5 % quantile

// Monte-Carlo consistency over M seeded runs of the same flight (Bar-Shalom, Li, Kirubarajan,
// "Estimation with Applications to Tracking and Navigation", sec. 5.4.2): the average NEES over
// the runs at frame k, ANEES_k = (1/M) sum_i NEES_ik; for a consistent filter M ANEES_k ~
// chi^2(M d), so its two-sided 95 % bounds are [chi2_{Md}(0.025), chi2_{Md}(0.975)] / M. Frames
// are matched by index (the runs share the camera schedule).
struct MonteCarloNees {
  int runs = 0, frames = 0;
  double lower = 0.0, upper = 0.0;  // bounds of ANEES_k
  double inside_fraction = 0.0;     // of the frames with ANEES_k inside
  double below_fraction = 0.0, above_fraction = 0.0;
  double mean_anees = 0.0;  // over the frames
};

inline MonteCarloNees monte_carlo_nees(const std::vector<FlightResult>& runs) {
  MonteCarloNees mc;
  mc.runs = static_cast<int>(runs.size());
  if (runs.empty()) return mc;
  size_t frames = runs.front().samples.size();
  for (const FlightResult& r : runs) frames = std::min(frames, r.samples.size());
  mc.frames = static_cast<int>(frames);
  const double k = static_cast<double>(mc.runs * kNeesDof);
  mc.lower = chi2_quantile(k, -kZ975) / mc.runs;
  mc.upper = chi2_quantile(k, kZ975) / mc.runs;
  int inside = 0, below = 0, above = 0;
  double sum = 0.0;
  for (size_t f = 0; f < frames; ++f) {
    double a = 0.0;
    for (const FlightResult& r : runs) a += r.samples[f].nees;
    a /= mc.runs;
    sum += a;
    below += a < mc.lower ? 1 : 0;
    above += a > mc.upper ? 1 : 0;
    inside += (a >= mc.lower && a <= mc.upper) ? 1 : 0;
  }
  if (frames > 0) {
    mc.inside_fraction = static_cast<double>(inside) / frames;
    mc.below_fraction = static_cast<double>(below) / frames;
    mc.above_fraction = static_cast<double>(above) / frames;
    mc.mean_anees = sum / frames;
  }
  return mc;
}

inline void print(const MonteCarloNees& mc) {
  std::printf(
      "Monte-Carlo NEES (%d runs, %d frames, 5 dof): mean ANEES %.2f; bounds [%.2f, %.2f]; "
      "inside %.1f %%, below %.1f %%, above %.1f %%\n",
      mc.runs, mc.frames, mc.mean_anees, mc.lower, mc.upper, 100.0 * mc.inside_fraction,
      100.0 * mc.below_fraction, 100.0 * mc.above_fraction);
}

// ---- test helpers ----
// The folders the fixtures export (scenario, seed 1).
inline std::string sim_dir(const std::string& default_root, const std::string& name) {
  const char* env = std::getenv("KESTREL_VIO_SIM_DIR");
  return std::string(env != nullptr ? env : default_root) + "/" + name;
}

// The parameter set a test runs: `default_path`, or $KESTREL_VIO_SIM_CONFIG when set (for
// experiments by hand; the tests' thresholds are for the committed sets).
inline VioOptions sim_options(const std::string& default_path) {
  const char* env = std::getenv("KESTREL_VIO_SIM_CONFIG");
  return load_vio_options(env != nullptr ? std::string(env) : default_path);
}

inline bool exported(const std::string& dir) {
  return std::filesystem::exists(dir + "/mav0/cam0/data.csv") &&
         std::filesystem::exists(dir + "/camchain-imucam.yaml");
}

inline void print(const char* what, const FlightResult& r) {
  std::printf(
      "%s: %d frames over %.1f s, %.1f m flown; position RMS %.4f m, end error %.4f m (%.3f %% "
      "of distance); min tracked %d; NEES mean %.2f (bounds %.2f..%.2f), %.1f %% of frames in "
      "[%.3f, %.3f]; %.2f ms CPU per frame\n",
      what, r.frames, r.duration_s, r.distance_m, r.position_rms_m, r.final_error_m,
      r.distance_m > 0 ? 100.0 * r.final_error_m / r.distance_m : 0.0, r.min_tracked, r.mean_nees,
      r.nees_mean_lower, r.nees_mean_upper, 100.0 * r.nees_inside_fraction, kChi2Dof5Lower,
      kChi2Dof5Upper, r.cpu_ms_per_frame);
}

// Runs `options` on each folder of `dirs` (printing each run), then the Monte-Carlo NEES over them
// (printed); the runs are kept in *runs_out when given.
inline MonteCarloNees run_monte_carlo(const std::vector<std::string>& dirs,
                                      const VioOptions& options,
                                      std::vector<FlightResult>* runs_out = nullptr) {
  std::vector<FlightResult> runs;
  for (const std::string& dir : dirs) {
    runs.push_back(run_flight(dir, options));
    print(dir.c_str(), runs.back());
  }
  const MonteCarloNees mc = monte_carlo_nees(runs);
  print(mc);
  if (runs_out != nullptr) *runs_out = std::move(runs);
  return mc;
}

// The share of frames whose NEES lies inside its per-frame 95 % interval: a consistent filter has
// 95 % in expectation; the frames are correlated, so the test allows 10 points below that.
inline constexpr double kMinNeesInsideFraction = 0.85;


}  // namespace kestrel::vio::test
