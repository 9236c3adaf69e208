#include "daemon/estimation/estimator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/config/checks.h"
#include "common/time/clock.h"

namespace kestrel::estimation {
namespace {

using time::kNsPerS;

void require(bool ok, const std::string& field, const std::string& what) {
  config::require<std::invalid_argument>(ok, "estimator", field, what);
}
bool positive(double x) { return config::finite_positive(x); }

// The rotation about z of R (the yaw of its ZYX Euler angles).
double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

EstimatorOptions load_root(const config::Node& node) {
  config::Reader r = node.reader();
  EstimatorOptions o = EstimatorOptions::load(r);
  r.finish();
  return o;
}

}  // namespace

const char* estimator_state_name(EstimatorState s) {
  switch (s) {
    case EstimatorState::kWaitingStatic: return "waiting_static";
    case EstimatorState::kInitialising: return "initialising";
    case EstimatorState::kTracking: return "tracking";
    case EstimatorState::kDegraded: return "degraded";
  }
  return "unknown";
}

void EstimatorOptions::validate() const {
  require(positive(static_window_s), "static.window_s", "must be > 0");
  require(positive(static_block_s) && static_block_s < static_window_s, "static.block_s",
          "must be in (0, window_s)");
  require(positive(static_gyro_radps), "static.gyro_radps", "must be > 0");
  require(positive(static_accel_mps2), "static.accel_mps2", "must be > 0");
  require(min_tracked_features >= 0, "health.min_tracked_features", "must be >= 0");
  require(positive(max_pose_age_s), "health.max_pose_age_s", "must be > 0");
  require(positive(max_recent_nis), "health.max_recent_nis", "must be > 0");
  require(initial_p_w_b_m.allFinite(), "initial_p_w_b_m", "must be finite");
  require(body_imu_buffer >= 2, "body_imu_buffer", "must be >= 2");
  require(std::isfinite(start_camera_depth_m) && start_camera_depth_m >= 0.0, "start_camera_depth_m",
          "must be >= 0 (0: off)");
  require(std::isfinite(vio_tilt_from_autopilot_rad) && vio_tilt_from_autopilot_rad >= 0.0,
          "vio_tilt_from_autopilot_rad", "must be >= 0 (0: off)");
}

EstimatorOptions EstimatorOptions::load(config::Reader r) {
  using config::Range;
  const Range pos = Range::greater_than(0.0);
  EstimatorOptions o;
  {
    config::Reader s = r.optional_child("static");
    o.static_window_s = s.optional<double>("window_s", o.static_window_s, pos);
    o.static_block_s = s.optional<double>("block_s", o.static_block_s, pos);
    o.static_gyro_radps = s.optional<double>("gyro_radps", o.static_gyro_radps, pos);
    o.static_accel_mps2 = s.optional<double>("accel_mps2", o.static_accel_mps2, pos);
  }
  {
    config::Reader h = r.optional_child("health");
    o.min_tracked_features = h.optional<int>("min_tracked_features", o.min_tracked_features,
                                             Range::at_least(0.0));
    o.max_pose_age_s = h.optional<double>("max_pose_age_s", o.max_pose_age_s, pos);
    o.max_recent_nis = h.optional<double>("max_recent_nis", o.max_recent_nis, pos);
  }
  o.initial_p_w_b_m = r.optional<Eigen::Vector3d>("initial_p_w_b_m", o.initial_p_w_b_m, Range{});
  o.body_imu_buffer = r.optional<int>("body_imu_buffer", o.body_imu_buffer, Range::at_least(2.0));
  o.start_camera_depth_m = r.optional<double>("start_camera_depth_m", o.start_camera_depth_m, Range::at_least(0.0));
  o.anchor_tilt_from_autopilot = r.optional<bool>("anchor_tilt_from_autopilot", o.anchor_tilt_from_autopilot);
  o.vio_tilt_from_autopilot_rad = r.optional<double>(
      "vio_tilt_from_autopilot_rad", o.vio_tilt_from_autopilot_rad, Range::at_least(0.0));
  o.output_pending_poses = r.optional<bool>("output_pending_poses", o.output_pending_poses);
  o.validate();
  return o;
}

void EstimatorOptions::save(config::Writer w) const {
  config::Writer s = w.child("static");
  s.set("window_s", static_window_s);
  s.set("block_s", static_block_s);
  s.set("gyro_radps", static_gyro_radps);
  s.set("accel_mps2", static_accel_mps2);
  config::Writer h = w.child("health");
  h.set("min_tracked_features", min_tracked_features);
  h.set("max_pose_age_s", max_pose_age_s);
  h.set("max_recent_nis", max_recent_nis);
  w.set("initial_p_w_b_m", initial_p_w_b_m);
  w.set("start_camera_depth_m", start_camera_depth_m);
  w.set("anchor_tilt_from_autopilot", anchor_tilt_from_autopilot);
  w.set("vio_tilt_from_autopilot_rad", vio_tilt_from_autopilot_rad);
  w.set("output_pending_poses", output_pending_poses);
  w.set("body_imu_buffer", body_imu_buffer);
}

EstimatorOptions load_estimator_options(const std::string& path) {
  return load_root(config::load_file(path));
}
EstimatorOptions parse_estimator_options(const std::string& yaml_text,
                                         const std::string& source_name) {
  return load_root(config::load_string(yaml_text, source_name));
}

Estimator::Estimator(const EstimatorOptions& options, const vio::VioOptions& vio,
                     const fusion::FusionOptions& fusion, const camera::CameraIntrinsics& camera,
                     const Transform& T_b_v, const Transform& T_v_c)
    : options_(options), fusion_options_(fusion), T_b_v_(T_b_v), vio_(vio, camera) {
  options_.validate();
  vio_.set_extrinsics(T_v_c.rotation(), T_v_c.translation());
  vio_.set_start_scene_depth_m(options_.start_camera_depth_m);
  fusion_options_.T_b_v.value = T_b_v;  // the sensor calibration's, whatever the file said
  fusion_options_.validate();
}

void Estimator::add_vi_imu(const vio::ImuSample& s) {
  vio_.add_imu(s);
  if (started_) return;
  vi_window_.push_back(s);
  const int64_t window_ns = static_cast<int64_t>(options_.static_window_s * kNsPerS);
  while (!vi_window_.empty() && vi_window_.front().t_ns < s.t_ns - window_ns) {
    vi_window_.pop_front();
  }
}

bool Estimator::imu_static() const {
  if (vi_window_.size() < 2) return false;
  const int64_t window_ns = static_cast<int64_t>(options_.static_window_s * kNsPerS);
  // The window must be (nearly) full: 90 % of its span covered.
  if (vi_window_.back().t_ns - vi_window_.front().t_ns < window_ns * 9 / 10) return false;
  // Means over blocks of static_block_s (the airframe's vibration averages out), each within the
  // thresholds of the window's mean.
  const int64_t block_ns = static_cast<int64_t>(options_.static_block_s * kNsPerS);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> blocks;  // (gyro, accel) means
  Eigen::Vector3d g = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
  int n = 0;
  int64_t block_start = vi_window_.front().t_ns;
  for (const auto& s : vi_window_) {
    if (s.t_ns - block_start >= block_ns && n > 0) {
      blocks.emplace_back(g / n, a / n);
      g.setZero();
      a.setZero();
      n = 0;
      block_start = s.t_ns;
    }
    g += s.gyro_radps;
    a += s.accel_mps2;
    ++n;
  }
  if (n > 0) blocks.emplace_back(g / n, a / n);
  if (blocks.size() < 2) return false;
  Eigen::Vector3d gm = Eigen::Vector3d::Zero(), am = Eigen::Vector3d::Zero();
  for (const auto& [bg, ba] : blocks) {
    gm += bg;
    am += ba;
  }
  gm /= static_cast<double>(blocks.size());
  am /= static_cast<double>(blocks.size());
  for (const auto& [bg, ba] : blocks) {
    if ((bg - gm).norm() > options_.static_gyro_radps) return false;
    if ((ba - am).norm() > options_.static_accel_mps2) return false;
  }
  return true;
}

std::optional<vio::FrameReport> Estimator::add_image(const vio::ImageView& image) {
  if (!started_) {
    if (!imu_static()) return std::nullopt;
    started_ = true;
    vi_window_.clear();
  }
  const bool was_initialised = vio_.initialised();
  last_frame_ = vio_.add_image(image);
  ++frames_;
  if (!vio_.initialised()) return last_frame_;
  // Only with the VIO's tilt_from_gravity: its tilt-bias correlation lets the measurement correct
  // the accelerometer bias too; without it the bias stays and the VIO's gravity pulls the tilt
  // back (the outdoor set: campaign seed 1's square lost tracking at 422 s with it).
  if (!was_initialised && have_attitude_ && options_.vio_tilt_from_autopilot_rad > 0.0 &&
      vio_.options().tilt_from_gravity) {
    const Eigen::Matrix3d R_w_v = q_w_b_autopilot_.toRotationMatrix() * T_b_v_.rotation_matrix();
    vio_.tilt_update(R_w_v.transpose() * Eigen::Vector3d::UnitZ(), options_.vio_tilt_from_autopilot_rad);
  }
  const vio::Odometry od = vio_.odometry();
  if (!od.p_o_v_m.allFinite() || !od.q_o_v.coeffs().allFinite()) return last_frame_;
  if (!was_initialised) {
    if (have_attitude_) anchor_and_start_fusion(od);
    return last_frame_;  // the first frame only found features
  }
  if (!fusion_ && have_attitude_) anchor_and_start_fusion(od);
  if (fusion_) {
    fusion::PoseMeasurement m;
    m.t_ns = od.t_ns;
    m.T_o_v = Transform(od.q_o_v, od.p_o_v_m);
    m.covariance = od.pose_cov;
    const fusion::PoseStatus st = fusion_->add_pose(m);
    // A pending pose counts once the fusion has applied it (or while it still waits, below), not
    // when it is queued: the IMU may bring it to the gate and have it rejected.
    if (st == fusion::PoseStatus::kApplied || st == fusion::PoseStatus::kInitialised) {
      last_pose_t_ns_ = od.t_ns;
    }
  }
  if (state() == EstimatorState::kTracking) tracked_once_ = true;
  return last_frame_;
}

void Estimator::anchor_and_start_fusion(const vio::Odometry& first) {
  // Rotation: the autopilot's attitude in full, or only its yaw with o gravity-aligned (header).
  const Eigen::Matrix3d R_w_b = q_w_b_autopilot_.toRotationMatrix();
  const Eigen::Matrix3d R_w_v0 = R_w_b * T_b_v_.rotation_matrix();
  const Eigen::Matrix3d R_o_v0 = first.q_o_v.toRotationMatrix();
  const Eigen::Quaterniond q_w_o =
      options_.anchor_tilt_from_autopilot
          ? Eigen::Quaterniond(R_w_v0 * R_o_v0.transpose()).normalized()
          : Eigen::Quaterniond(Eigen::AngleAxisd(yaw_of(R_w_v0 * R_o_v0.transpose()), Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p_w_v0 = options_.initial_p_w_b_m + R_w_b * T_b_v_.translation();
  const Eigen::Vector3d p_w_o = p_w_v0 - q_w_o * first.p_o_v_m;
  T_w_o_ = Transform(q_w_o, p_w_o);
  fusion::FusionOptions f = fusion_options_;
  f.T_w_o.value = T_w_o_;
  fusion_ = std::make_unique<fusion::Fusion>(f);
  for (const auto& u : body_imu_) fusion_->add_imu(u);
  body_imu_.clear();
}

bool Estimator::add_body_imu(const fusion::ImuSample& u, const Eigen::Quaterniond& q_w_b) {
  q_w_b_autopilot_ = q_w_b.normalized();
  have_attitude_ = true;
  last_body_imu_t_ns_ = u.t_ns;
  if (!fusion_) {
    body_imu_.push_back(u);
    while (static_cast<int>(body_imu_.size()) > options_.body_imu_buffer) body_imu_.pop_front();
    return false;
  }
  return fusion_->add_imu(u) == fusion::ImuStatus::kPropagated && fusion_->initialised();
}

int64_t Estimator::newest_pose_t_ns() const {
  if (!fusion_) return last_pose_t_ns_;
  return std::max({last_pose_t_ns_, fusion_->health().last_applied_pose_t_ns,
                   fusion_->newest_pending_pose_t_ns()});
}

EstimatorState Estimator::state() const {
  if (!started_) return EstimatorState::kWaitingStatic;
  const bool fused = fusion_ && fusion_->initialised();
  bool healthy = fused && last_frame_.tracked >= options_.min_tracked_features;
  if (healthy) {
    const int64_t pose_t_ns = newest_pose_t_ns();
    const int64_t age_ns = last_body_imu_t_ns_ - pose_t_ns;
    healthy = pose_t_ns >= 0 &&
              age_ns <= static_cast<int64_t>(options_.max_pose_age_s * kNsPerS) &&
              fusion_->health().recent_nis <= options_.max_recent_nis;
  }
  if (healthy) return EstimatorState::kTracking;
  return tracked_once_ ? EstimatorState::kDegraded : EstimatorState::kInitialising;
}

std::string Estimator::not_ready_reason() const {
  switch (state()) {
    case EstimatorState::kTracking: return "";
    case EstimatorState::kWaitingStatic:
      return "the estimator waits for the vehicle to stand still (VI-sensor IMU)";
    case EstimatorState::kInitialising:
    case EstimatorState::kDegraded: break;
  }
  if (!vio_.initialised()) return "the VIO is not initialised";
  if (!fusion_ || !fusion_->initialised()) return "the fusion is not initialised (no autopilot IMU or VIO pose)";
  if (last_frame_.tracked < options_.min_tracked_features) {
    return "the VIO tracks " + std::to_string(last_frame_.tracked) + " features (needs " +
           std::to_string(options_.min_tracked_features) + ")";
  }
  return "the VIO poses are stale or inconsistent (recent NIS " +
         std::to_string(fusion_->health().recent_nis) + ")";
}

EstimatorHealth Estimator::health() const {
  EstimatorHealth h;
  h.state = state();
  h.vio_initialised = vio_.initialised();
  h.fusion_initialised = fusion_ && fusion_->initialised();
  h.frames = frames_;
  h.last_frame = last_frame_;
  if (fusion_) h.fusion = fusion_->health();
  h.last_pose_t_ns =
      fusion_ ? std::max(last_pose_t_ns_, fusion_->health().last_applied_pose_t_ns) : last_pose_t_ns_;
  return h;
}

fusion::FusionOutput Estimator::output(int64_t* pose_t_ns) const {
  if (pose_t_ns != nullptr) *pose_t_ns = -1;
  if (!fusion_) return fusion::FusionOutput{};
  if (options_.output_pending_poses) return fusion_->output_with_pending(pose_t_ns);
  if (pose_t_ns != nullptr) *pose_t_ns = fusion_->health().last_applied_pose_t_ns;
  return fusion_->output();
}

int64_t Estimator::output_pose_t_ns() const {
  if (!fusion_) return -1;
  const int64_t applied = fusion_->health().last_applied_pose_t_ns;
  if (!options_.output_pending_poses) return applied;
  return std::max(applied, fusion_->newest_pending_pose_t_ns());
}

std::optional<vio::Odometry> Estimator::vio_odometry() const {
  if (!vio_.initialised()) return std::nullopt;
  return vio_.odometry();
}

std::optional<Transform> Estimator::T_o_b() const {
  if (!vio_.initialised()) return std::nullopt;
  const vio::Odometry od = vio_.odometry();
  return Transform(od.q_o_v, od.p_o_v_m) * T_b_v_.inverse();
}

}  // namespace kestrel::estimation
