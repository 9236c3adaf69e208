// The state estimator of kestreld (issues 4 and 5): the VI sensor's synchronised images and IMU
// into the VIO (daemon/vio, a ROVIO-class EKF), its pose T_o_v into the MSF-style fusion
// (daemon/fusion) that propagates with the autopilot's 50 Hz IMU, re-propagating over the VIO's
// delay through its state buffer. A plain class: inputs in, outputs out, no threads, no I/O.
//
//   Estimator e(options, camera, T_b_v, T_v_c);
//   e.add_vi_imu(s);             // every VI-sensor IMU sample (frame v), time order
//   e.add_image(view);           // every synchronised frame, after the IMU up to its time
//   e.add_body_imu(u, q_w_b);    // every autopilot IMU sample (FLU body) + its attitude
//   if (e.output().valid) ...    // the fused state at the newest autopilot IMU sample
//
// Start-up, on the ground (the supervisor refuses take-off until ready()):
//   1. waiting_static: frames are not used until the VI-sensor IMU has been still for
//      static.window_s: the means over blocks of static.block_s (vibration averages out) within
//      static.gyro_radps / static.accel_mps2 of the window's mean;
//   2. initialising: the VIO initialises from gravity (roll and pitch; its gyro bias from the
//      window) and tracks features; at its first pose (with vio_tilt_from_autopilot_rad > 0)
//      the autopilot's attitude through the mount measures its tilt (VioFilter::tilt_update),
//      then the odometry frame o is anchored in the
//      world w (north-west-up, origin the take-off point): with the body at initial_p_w_b_m and
//      the autopilot's attitude q_w_b (its yaw from the compass),
//        R_w_v0 = R_w_b R_b_v,  R_w_o = Rz(yaw(R_w_v0 R_o_v0^T))  (o and w are gravity-aligned),
//        p_w_o = p_w_b + R_w_b p_b_v - R_w_o p_o_v0,
//      and the fusion is created with that T_w_o and T_b_v (fixed), fed the buffered autopilot
//      IMU and initialised from the pose;
//   3. tracking: the fusion is initialised, the last frame tracked >= health.min_tracked_features,
//      the last VIO pose was applied less than health.max_pose_age_s ago and the recent NIS is
//      below health.max_recent_nis; otherwise degraded (after having tracked).
// Without an autopilot IMU (a dataset replay) the VIO runs alone: vio_odometry() and
// T_o_b() give its trajectory; output() stays invalid.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "common/camera/camera_params.h"
#include "common/config/config.h"
#include "common/config/writer.h"
#include "common/math/se3.h"
#include "daemon/fusion/fusion.h"
#include "daemon/vio/vio_filter.h"

namespace kestrel::estimation {

using math::Transform;

struct EstimatorOptions {
  // Static detection before the VIO starts.
  double static_window_s = 1.0;      // the IMU must be still this long [s]
  double static_block_s = 0.1;       // means over blocks this long are compared [s]
  double static_gyro_radps = 0.03;   // max |block mean - window mean| of the gyro [rad/s]
  double static_accel_mps2 = 0.3;    // max |block mean - window mean| of the accel [m/s^2]
  // Health (what ready() and the take-off gate need).
  int min_tracked_features = 8;      // features used in the last update
  double max_pose_age_s = 0.2;       // the last applied VIO pose, against the newest IMU [s]
  double max_recent_nis = 60.0;      // fusion's recent NIS (6 when consistent); above: degraded
  // The body's position in w when the estimator initialises (the take-off point) [m].
  Eigen::Vector3d initial_p_w_b_m = Eigen::Vector3d::Zero();
  // Autopilot IMU samples kept for the fusion's creation (covers the VIO's start).
  int body_imu_buffer = 100;
  // The ground's depth below the camera at start-up, the vehicle standing on its legs [m]
  // (M100 + ZR300: 0.106 m): the VIO's first features start there (VioFilter::
  // set_start_scene_depth_m), not at its initial depth for the flight height, which lost them
  // at lift-off in wind. 0: off.
  double start_camera_depth_m = 0.0;
  // Where the odometry frame's tilt in w comes from when it is anchored (step 2 above):
  //   false: the VIO's own gravity (o gravity-aligned, T_w_o a yaw): the VI sensor's uncalibrated
  //          accelerometer bias at start-up becomes a constant tilt error of the fused attitude
  //          (bias / g) and a position error (height x tilt) while hovering, where no motion
  //          separates the two;
  //   true:  the autopilot's attitude (its calibrated IMU's gravity): R_w_o = R_w_b R_b_v R_o_v0^T
  //          in full, as MSF initialises its world-vision rotation from the core IMU's gravity.
  bool anchor_tilt_from_autopilot = false;
  // The autopilot's attitude at the VIO's first pose, through the mount, as a measurement of the
  // VIO's tilt with this std per axis [rad] (VioFilter::tilt_update), before the anchor: the
  // VIO's own tilt at rest is its accelerometer's gravity (bias / g off), correlated with its bias
  // estimate, so the update corrects both; with the anchor alone the VIO learnt part of that
  // bias in flight and its tilt moved by as much against the anchored frame. Only when the VIO's
  // initialisation.tilt_from_gravity is on (the correlation; the indoor set). 0: off.
  double vio_tilt_from_autopilot_rad = 0.0;
  // The fused state handed out holds the VIO poses that wait for the autopilot's IMU (a pose
  // later than its newest sample; fusion::Fusion::output_with_pending: the newest state
  // propagated to the pose with that sample held, then updated), so the controller steps on a
  // camera pose as soon as it is fused rather than at the next autopilot IMU sample (up to one
  // 20 ms period later). false: only the poses the filter has applied.
  bool output_pending_poses = false;

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
  static EstimatorOptions load(config::Reader r);
  void save(config::Writer w) const;
};
// File format (every key optional, unknown keys are errors):
//   static: {window_s, block_s, gyro_radps, accel_mps2}
//   health: {min_tracked_features, max_pose_age_s, max_recent_nis}
//   initial_p_w_b_m: [x, y, z]
//   body_imu_buffer: N
//   start_camera_depth_m: 0.106
//   anchor_tilt_from_autopilot: true
//   vio_tilt_from_autopilot_rad: 0.003
//   output_pending_poses: true
EstimatorOptions load_estimator_options(const std::string& path);
EstimatorOptions parse_estimator_options(const std::string& yaml_text,
                                         const std::string& source_name = "<estimator options>");

enum class EstimatorState : uint8_t { kWaitingStatic, kInitialising, kTracking, kDegraded };
const char* estimator_state_name(EstimatorState s);

struct EstimatorHealth {
  EstimatorState state = EstimatorState::kWaitingStatic;
  bool vio_initialised = false;
  bool fusion_initialised = false;
  uint64_t frames = 0;            // frames given to the VIO
  vio::FrameReport last_frame;    // of the last frame given to the VIO
  fusion::FusionHealth fusion;    // counters, NIS
  int64_t last_pose_t_ns = -1;    // exposure time of the last pose applied by the fusion
};

class Estimator {
 public:
  // T_b_v: VI-sensor IMU in the body (autopilot IMU); T_v_c: camera in the VI-sensor IMU.
  Estimator(const EstimatorOptions& options, const vio::VioOptions& vio,
            const fusion::FusionOptions& fusion, const camera::CameraIntrinsics& camera,
            const Transform& T_b_v, const Transform& T_v_c);

  void add_vi_imu(const vio::ImuSample& sample);
  // Runs the VIO on a frame (nothing before the static start); feeds its pose to the fusion.
  std::optional<vio::FrameReport> add_image(const vio::ImageView& image);
  // An autopilot IMU sample (FLU body, specific force) and the autopilot's attitude then.
  // Returns true when the fused state moved to this sample.
  bool add_body_imu(const fusion::ImuSample& sample, const Eigen::Quaterniond& q_w_b);

  EstimatorState state() const;
  bool ready() const { return state() == EstimatorState::kTracking; }
  // Why take-off must wait ("" when ready).
  std::string not_ready_reason() const;
  EstimatorHealth health() const;
  // The fused state (valid = false until the fusion is initialised); pose_t_ns: the stamp of the
  // newest VIO pose it holds (-1: none).
  fusion::FusionOutput output(int64_t* pose_t_ns = nullptr) const;
  // The VIO's pose after its last frame (nothing before it initialised).
  std::optional<vio::Odometry> vio_odometry() const;
  // The VIO body pose in o: T_o_v T_b_v^-1.
  std::optional<Transform> T_o_b() const;
  // The odometry frame in the world (identity until anchored).
  const Transform& T_w_o() const { return T_w_o_; }
  const Transform& T_b_v() const { return T_b_v_; }
  const vio::VioFilter& vio() const { return vio_; }
  const fusion::FusionOptions& fusion_options() const { return fusion_options_; }
  // Poses the fusion has applied so far (0 before it exists), and the stamp (exposure) of the
  // newest one (-1 none): a pose waiting for the autopilot's IMU is not in the state yet.
  uint64_t poses_applied() const { return fusion_ ? fusion_->health().poses_applied : 0; }
  int64_t last_applied_pose_t_ns() const { return fusion_ ? fusion_->health().last_applied_pose_t_ns : -1; }
  // The stamp of the newest pose output() may hold: the newest applied one, or with
  // output_pending_poses the newest waiting one (-1: none). Cheap (no prediction): it tells when
  // to ask for output(); output(&pose_t_ns) tells which pose the state holds (a waiting pose its
  // gate rejects is not in it).
  int64_t output_pose_t_ns() const;

 private:
  bool imu_static() const;
  void anchor_and_start_fusion(const vio::Odometry& first);
  // The newest VIO pose the fusion holds: applied, or still waiting for the IMU (-1: none).
  int64_t newest_pose_t_ns() const;

  EstimatorOptions options_;
  fusion::FusionOptions fusion_options_;
  Transform T_b_v_;
  vio::VioFilter vio_;
  std::unique_ptr<fusion::Fusion> fusion_;
  std::deque<vio::ImuSample> vi_window_;  // the last static_window_s of VI IMU
  bool started_ = false;                  // frames go to the VIO
  bool tracked_once_ = false;
  uint64_t frames_ = 0;
  vio::FrameReport last_frame_;
  std::deque<fusion::ImuSample> body_imu_;  // before the fusion exists
  bool have_attitude_ = false;
  Eigen::Quaterniond q_w_b_autopilot_ = Eigen::Quaterniond::Identity();
  Transform T_w_o_;
  int64_t last_pose_t_ns_ = -1;
  int64_t last_body_imu_t_ns_ = -1;
};

}  // namespace kestrel::estimation
