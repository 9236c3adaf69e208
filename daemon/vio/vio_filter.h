// The VIO estimator: a ROVIO-class iterated EKF with direct photometric feedback (Bloesch et al.,
// IROS 2015; IJRR 2017; the paper's sec. IV). Plain library: inputs in, state out, no I/O, no
// threads. Feed IMU samples (any number) and images in time order; each image runs
//   1. prediction with every IMU sample up to the image time (prediction.h),
//   2. the image pyramid (image.h),
//   3. per landmark: the predicted pixel, a coarse-to-fine patch alignment used to gate outliers
//      (Mahalanobis distance of the aligned pixel against the predicted one, chi^2 2 dof) and to
//      detect image motion,
//   4. the iterated EKF update: every inlier's photometric error re-evaluated at each iterate's
//      bearing, reduced to 2-D per patch (photometric.h), stacked, Gauss-Newton steps
//        dx_{j+1} = K_j (H_j (x_j (-) x_prior) - y_j),  x_{j+1} = x_prior (+) dx_{j+1},
//        K_j = P H_j^T (H_j P H_j^T + sigma^2 I)^-1,
//      until |dx_{j+1} - dx_j| < termination_norm; then P <- (I - K H) P,
//   5. static detection (image motion of the tracked features; the IMU's rates and specific force
//      when too few features are tracked) and a zero-velocity update after min_no_motion_time_s
//      without motion,
//   6. feature management: removal of lost or poor features (local tracking quality against an
//      adaptive bound between tracking_upper_bound and tracking_lower_bound that relaxes with the
//      feature's age), negative inverse distances; new features from FAST corners away from
//      current ones, bucketed over the image, ranked by the multi-scale Shi-Tomasi score
//      (absolute and relative thresholds), initialised at init_inverse_distance with a large
//      variance (uncorrelated with the rest of the state).
// Initialisation: the mean accelerometer reading over init_static_window_s before the first image
// gives gravity's direction (roll and pitch; yaw 0), the mean gyro reading the gyroscope bias when
// the IMU is still. The tilt's covariance: the options' attitude variance on the tilt plane, or
// with options.tilt_from_gravity (off by default) the gravity measurement's, correlated with the
// accelerometer bias: dtheta = [u]x (dba + n) / g (vio_options.h).
// options.rest_zero_rotation (off by default): until the first frame that is not static,
// intervals of a still image are predicted as a zero rotation and their mean gyro reading updates
// the bias (VioFilter::predict_to; daemon/vio/README.md, "The rest before take-off").
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include <Eigen/Core>

#include "common/camera/camera_params.h"
#include "daemon/vio/image.h"
#include "daemon/vio/prediction.h"
#include "daemon/vio/state.h"
#include "daemon/vio/vio_options.h"

namespace kestrel::vio {

// One IMU sample in the filter's IMU frame v.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
};

// A borrowed 8-bit mono image (not copied beyond the call).
struct ImageView {
  int64_t t_ns = 0;  // exposure time on the IMU clock
  int width_px = 0;
  int height_px = 0;
  int stride_bytes = 0;
  const uint8_t* pixels = nullptr;
};

// Non-state bookkeeping of a landmark slot.
struct FeatureTrack {
  int64_t id = -1;
  MultilevelPatch patch;
  // The camera pose in o when the patch was extracted (the warp's anchor; options.patch_warping),
  // the patch's extraction time and this frame's predicted warp (photometric.h).
  Eigen::Quaterniond q_o_c_anchor = Eigen::Quaterniond::Identity();
  Vec3 p_o_c_anchor_m = Vec3::Zero();
  int64_t patch_t_ns = 0;
  Mat2 warp = Mat2::Identity();
  double last_patch_error = 0.0;   // mean |intensity error| in the last update it was used in
  Vec2 last_uv_px = Vec2::Zero();  // aligned pixel in the last frame it was tracked
  // Aligned pixel when the current run of static frames began (static detection; see
  // VioFilter::process_image).
  Vec2 static_anchor_uv_px = Vec2::Zero();
  int age_frames = 0;              // frames since initialisation
  int tracked_frames = 0;          // frames in which it passed the gate
  std::deque<bool> recent;         // tracked or not, last local_quality_range_frames frames
  double shi_tomasi = 0.0;         // score at initialisation
  bool tracked_this_frame = false;
};

// What one image did (for health monitoring and tests).
struct FrameReport {
  int64_t t_ns = 0;
  bool initialised = false;
  int active_features = 0;
  int tracked = 0;   // passed the gate and were used in the update
  int outliers = 0;  // failed the Mahalanobis gate or the patch error check
  int lost = 0;      // predicted outside the image / could not be aligned
  bool detected = false;  // the feature detection ran (too few slots in use)
  int added = 0;
  int removed = 0;
  int patches_refreshed = 0;  // options.patch_update_min_time_s
  int iterations = 0;  // of the iterated update
  bool is_static = false;
  bool zero_velocity_update = false;
  // options.rest_zero_rotation: this interval was predicted as a zero rotation and its mean gyro
  // reading updated the gyro bias.
  bool zero_rotation_update = false;
  double mean_patch_error = 0.0;  // over tracked features [intensity]
  // Innovation statistics of the gate: the Mahalanobis distance squared of each gated feature's
  // aligned pixel against its predicted one (chi^2, 2 dof: mean 2 for a consistent filter).
  int gated = 0;              // features that reached the gate
  double mean_gate_nis = 0.0;  // over the inliers [-]
  double max_gate_nis = 0.0;   // over the inliers [-]
};

// Tracking state for the ground station and the safety logic.
enum class TrackingState {
  kUninitialised,  // no image with a gravity estimate yet
  kTracking,       // >= VioHealth::kMinGoodFeatures features used in the last update
  kDegraded,       // some features used, fewer than kMinGoodFeatures
  kLost,           // no feature used in the last update (IMU only)
};
const char* tracking_state_name(TrackingState s);

// Health of the estimator after the last image (plain data; the daemon publishes it).
struct VioHealth {
  static constexpr int kMinGoodFeatures = 10;
  int64_t t_ns = 0;
  TrackingState state = TrackingState::kUninitialised;
  int64_t frames = 0;            // images processed since initialisation
  int active_features = 0;       // landmark slots in use
  int tracked = 0;               // used in the last update
  int outliers = 0;              // rejected by the gate in the last update
  double outlier_ratio = 0.0;    // outliers / gated in the last update [-]
  double mean_patch_error = 0.0;  // [intensity]
  double mean_gate_nis = 0.0;     // [-], chi^2 2 dof (see FrameReport)
  double max_gate_nis = 0.0;      // [-]
  int iterations = 0;             // of the last iterated update
  bool is_static = false;
  bool zero_velocity_update = false;
  double position_sigma_m = 0.0;   // sqrt(trace) of the position covariance [m]
  double yaw_sigma_rad = 0.0;      // sqrt of the attitude variance about o's z [rad]
};

// One landmark as published (landmark tracks): camera-frame bearing and inverse distance with their
// variances, the pixel it was last aligned at and its position in o,
//   p_o_l = p_o_v + R_o_v (p_v_c + R_v_c mu_c / rho).
// The tilt measurement of VioFilter::tilt_update. tilt_basis(u): two unit vectors spanning the
// plane normal to the unit vector u. tilt_residual: r = B^T (up_v / |up_v| - R_o_v^T e_z) for the
// basis B (held fixed while linearising); tilt_jacobian: d r / d dtheta = -B^T [u]x, dtheta the
// right perturbation of q_o_v and u = R_o_v^T e_z (the update's H is its negative).
Eigen::Matrix<double, 3, 2> tilt_basis(const Eigen::Vector3d& u);
Eigen::Vector2d tilt_residual(const Eigen::Quaterniond& q_o_v, const Eigen::Vector3d& up_v,
                              const Eigen::Matrix<double, 3, 2>& B);
Eigen::Matrix<double, 2, 3> tilt_jacobian(const Eigen::Quaterniond& q_o_v,
                                          const Eigen::Matrix<double, 3, 2>& B);

struct LandmarkOutput {
  int64_t id = -1;
  int slot = -1;
  Eigen::Vector3d bearing_c = Eigen::Vector3d::UnitZ();  // unit vector in the camera frame
  double inverse_distance_per_m = 0.0;
  double inverse_distance_var = 0.0;  // [1/m^2]
  Eigen::Matrix2d bearing_cov = Eigen::Matrix2d::Zero();  // tangent of bearing_c [rad^2]
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();       // last aligned pixel
  Eigen::Vector3d p_o_m = Eigen::Vector3d::Zero();
  int age_frames = 0;
  int tracked_frames = 0;
  bool tracked = false;  // used in the last update
};

// The estimate as odometry of the IMU frame v in o (nav_msgs/Odometry-shaped): pose, velocity
// in o, body rates, and their covariances in the tangent coordinates of the filter (position
// additive in o, attitude as the right perturbation q_o_v Exp(d) (so3.h)). Velocity:
//   v_o = R_o_v v_v,  d v_o / d v_v = R_o_v,  d v_o / d theta = -R_o_v [v_v]x.
struct Odometry {
  int64_t t_ns = 0;
  Eigen::Vector3d p_o_v_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_o_v = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_o_mps = Eigen::Vector3d::Zero();        // velocity of v in o, expressed in o
  Eigen::Vector3d omega_v_radps = Eigen::Vector3d::Zero();  // bias-corrected last gyro reading
  Eigen::Matrix<double, 6, 6> pose_cov = Eigen::Matrix<double, 6, 6>::Zero();  // (p, theta)
  Eigen::Matrix3d velocity_cov = Eigen::Matrix3d::Zero();                      // of v_o
};

class VioFilter {
 public:
  VioFilter(const VioOptions& options, const camera::CameraIntrinsics& camera);

  // Replaces the options' extrinsics (e.g. from a dataset's calibration). Before the first image.
  void set_extrinsics(const Eigen::Quaterniond& q_v_c, const Eigen::Vector3d& p_v_c_m);
  /// The scene's depth along the optical axis until the camera first moves [m] (a down-facing
  /// camera on a vehicle standing on flat ground: its height); features found before then start
  /// there (rho0 = mu_z / depth) instead of at the options' initial inverse distance, which is for
  /// the flight height. <= 0: off (the default).
  void set_start_scene_depth_m(double depth_m) { start_depth_m_ = depth_m; }

  void add_imu(const ImuSample& sample);
  FrameReport add_image(const ImageView& image);
  // A measurement of the tilt from another sensor: up_v, the world's up direction (against
  // gravity) in the IMU frame v, e.g. from a calibrated autopilot's attitude through the mount,
  // with std sigma_rad per tilt axis. Residual r = B^T (up_v - R_o_v^T e_z) in a basis B of the
  // plane normal to the predicted up direction u, H = B^T [u]x on the attitude's right
  // perturbation (yaw unobserved); an EKF update of the whole state, so the accelerometer bias
  // moves with the tilt through their correlation (initialisation.tilt_from_gravity). False (and
  // nothing changed) before initialisation or for a bad input.
  bool tilt_update(const Eigen::Vector3d& up_v, double sigma_rad);

  bool initialised() const { return initialised_; }
  int64_t time_ns() const { return t_ns_; }
  const State& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  const std::vector<FeatureTrack>& tracks() const { return tracks_; }
  const VioOptions& options() const { return options_; }
  const ImagePyramid& pyramid() const { return pyramid_; }
  Odometry odometry() const;
  // The active landmarks (slot order).
  std::vector<LandmarkOutput> landmarks() const;
  // Health after the last image.
  VioHealth health() const;
  // The last image's report.
  const FrameReport& last_report() const { return last_report_; }

 private:
  FrameReport process_image(const ImageView& image);
  bool initialise(int64_t t_ns);
  // *zero_rotation: the interval was a rest (options.rest_zero_rotation).
  void predict_to(int64_t t_ns, bool* inertial_static, bool* zero_rotation);
  // *rest_moving: measured features that moved more than options.rest_pixel_motion_threshold_px
  // since the current static run began.
  void update(FrameReport* report, int* moving, int* measured, int* rest_moving);
  void zero_velocity_update(FrameReport* report);
  void remove_features(FrameReport* report);
  // options.patch_update_min_time_s: re-extracts well-tracked features' patches.
  void refresh_patches(FrameReport* report);
  // Sets tracks_[i]'s anchor to the current camera pose (identity warp).
  void set_patch_anchor(int i);
  // tracks_[i].warp for the current state (identity when warping is off or fails).
  void predict_warp(int i);
  void add_features(const ImageView& image, FrameReport* report);
  void clear_slot(int i);
  int active_count() const;

  VioOptions options_;
  camera::CameraIntrinsics camera_;
  bool initialised_ = false;
  int64_t t_ns_ = 0;
  State x_;
  Eigen::MatrixXd P_;
  std::vector<FeatureTrack> tracks_;
  std::deque<ImuSample> imu_;
  ImuSample last_imu_;  // the last sample integrated (held over gaps)
  bool have_last_imu_ = false;
  ImagePyramid pyramid_;
  double no_motion_time_s_ = 0.0;
  double start_depth_m_ = 0.0;  // set_start_scene_depth_m
  bool moved_ = false;          // a frame was not static since the initialisation
  bool rest_ = false;           // the next interval may be a rest (options.rest_zero_rotation)
  int64_t next_id_ = 0;
  FrameReport last_report_;
  int64_t frames_ = 0;
};

}  // namespace kestrel::vio
