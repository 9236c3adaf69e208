#include "daemon/app/estimation_node.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <deque>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "common/dds/names.h"
#include "common/dds/sample.h"
#include "common/dds/writer.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "common/time/clock.h"
#include "daemon/estimation/estimator.h"
#include "daemon/flight/latency_window.h"
#include "daemon/flight/sim_truth_odometry.h"
#include "daemon/vio/vi_input.h"

namespace kestrel::daemon {
namespace {

using time::kNsPerMs;
using time::kNsPerS;

constexpr int64_t kHealthPeriodNs = 500 * kNsPerMs;       // EstimatorHealth at 2 Hz
constexpr int64_t kTruthPublishPeriodNs = 20 * kNsPerMs;  // ground_truth at 50 Hz
constexpr size_t kWindow = 500;  // statistics windows: ~10 s at 50 Hz, ~17 s of frames at 30 Hz
constexpr double kRadToDeg = 180.0 / M_PI;

int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void set_header(msgs::Header& h, int64_t stamp_ns, const char* frame_id) {
  h.stamp = dds::to_ros_time(stamp_ns);
  dds::set_string(h.frame_id, frame_id);
}

double yaw_of(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }

// Row-major 6x6 into a nav_msgs covariance array.
void set_covariance(double (&out)[36], const Eigen::Matrix<double, 6, 6>& P) {
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) out[r * 6 + c] = P(r, c);
  }
}

}  // namespace

struct EstimationNode::Impl {
  Impl(const EstimationArgs& a, ViSensorNode& v, dds::Participant& p, const std::string& veh)
      : args(a),
        vi(v),
        vehicle(veh),
        odometry_writer(p, dds::topic_name(veh, msgs::topics::kOdometry),
                        msgs::QosProfile::kSensorData),
        vio_writer(p, dds::topic_name(veh, msgs::topics::kVioOdometry),
                   msgs::QosProfile::kSensorData),
        truth_writer(p, dds::topic_name(veh, msgs::topics::kGroundTruth),
                     msgs::QosProfile::kSensorData),
        health_writer(p, dds::topic_name(veh, msgs::topics::kEstimatorHealth),
                      msgs::QosProfile::kLatched),
        landmarks_writer(p, dds::topic_name(veh, msgs::topics::kVioLandmarks),
                         msgs::QosProfile::kSensorData),
        frame_cpu(kWindow) {}

  EstimationArgs args;
  ViSensorNode& vi;
  std::string vehicle;
  std::unique_ptr<estimation::Estimator> estimator;
  std::unique_ptr<flight::SimTruthOdometry> truth;
  uint64_t telemetry_sequence = 0;
  dds::Writer<msgs::Odometry> odometry_writer, vio_writer, truth_writer;
  dds::Writer<msgs::EstimatorHealth> health_writer;
  dds::Writer<msgs::PointCloud2> landmarks_writer;
  flight::LatencyWindow frame_cpu;           // VIO CPU per frame [ns]
  std::deque<double> truth_error_sq_m2;      // squared position errors, the last kWindow
  double truth_error_sq_sum_m2 = 0.0;
  bool odometry_due = false, vio_due = false;
  bool new_pose = false;        // the last odometry returned holds a new VIO pose
  static constexpr std::size_t kReceived = 64;        // about 2 s of frames
  std::deque<std::pair<int64_t, int64_t>> received;   // (exposure, daemon time read), newest last
  int64_t pose_t_out_ns = -1;  // Estimator::output_pose_t_ns when odometry was last returned
  int64_t held_pose_t_ns = -1;  // the newest VIO pose in the odometry last returned
  fusion::FusionOutput last_output;  // the fused state step() last returned (published after it)
  int64_t next_health_ns = 0, next_truth_ns = 0;
  std::optional<flight::Odometry> last_truth;
  double truth_error_m = NAN, truth_yaw_error_deg = NAN;
  std::string logged_state;

  void process_vi(int64_t now_ns) {
    vi_sensor::EstimatorInput& in = vi.estimator_input();
    while (auto s = in.imu.try_pop()) estimator->add_vi_imu(vio::to_vio(*s));
    while (auto im = in.images.try_pop()) {
      const int64_t cpu0 = thread_cpu_ns();
      const vio::ImageView view = vio::to_vio(*im);
      received.emplace_back(view.t_ns, now_ns);  // when the daemon read it (the latency's split)
      if (received.size() > kReceived) received.pop_front();
      const auto report = estimator->add_image(view);
      if (report) {
        frame_cpu.add(thread_cpu_ns() - cpu0);
        vio_due = estimator->vio().initialised();
      }
    }
  }

  // The fused state against the newest truth sample, which in lockstep is at (nearly) the same
  // simulated time; the truth is moved to the estimate's stamp with its own velocity.
  void compare_with_truth(const fusion::FusionOutput& out) {
    if (!last_truth) return;
    const double dt_s = time::to_s(out.t_ns - last_truth->stamp_ns);
    if (std::abs(dt_s) > 0.05) return;
    const Eigen::Vector3d p_true = last_truth->p_w_b_m + dt_s * last_truth->v_w_b_mps;
    truth_error_m = (out.state.p_w_b_m - p_true).norm();
    truth_error_sq_m2.push_back(truth_error_m * truth_error_m);
    truth_error_sq_sum_m2 += truth_error_sq_m2.back();
    if (truth_error_sq_m2.size() > kWindow) {
      truth_error_sq_sum_m2 -= truth_error_sq_m2.front();
      truth_error_sq_m2.pop_front();
    }
    truth_yaw_error_deg = wrap_pi(yaw_of(out.state.q_w_b) - yaw_of(last_truth->q_w_b)) * kRadToDeg;
  }

  void publish_fused(const fusion::FusionOutput& out) {
    dds::Sample<msgs::Odometry> m;
    set_header(m->header, out.t_ns, "world");
    dds::set_string(m->child_frame_id, "base_link");
    const auto& x = out.state;
    m->pose.pose.position = {x.p_w_b_m.x(), x.p_w_b_m.y(), x.p_w_b_m.z()};
    m->pose.pose.orientation = {x.q_w_b.x(), x.q_w_b.y(), x.q_w_b.z(), x.q_w_b.w()};
    m->twist.twist.linear = {out.v_b_mps.x(), out.v_b_mps.y(), out.v_b_mps.z()};
    m->twist.twist.angular = {out.omega_b_radps.x(), out.omega_b_radps.y(), out.omega_b_radps.z()};
    set_covariance(m->pose.covariance, out.pose_covariance);
    set_covariance(m->twist.covariance, out.twist_covariance);
    odometry_writer.write(*m, out.t_ns);
  }

  void publish_vio(const vio::Odometry& od) {
    const auto T_o_b = estimator->T_o_b();
    if (!T_o_b) return;
    const estimation::Transform T_w_b = estimator->T_w_o() * *T_o_b;
    const Eigen::Quaterniond q_w_o = estimator->T_w_o().rotation();
    const Eigen::Quaterniond q_w_b = T_w_b.rotation();
    dds::Sample<msgs::Odometry> m;
    set_header(m->header, od.t_ns, "world");
    dds::set_string(m->child_frame_id, "base_link_vio");
    m->pose.pose.position = {T_w_b.translation().x(), T_w_b.translation().y(),
                             T_w_b.translation().z()};
    m->pose.pose.orientation = {q_w_b.x(), q_w_b.y(), q_w_b.z(), q_w_b.w()};
    // Velocity of v (not b: the lever arm's rotation term is left out), in base_link.
    const Eigen::Vector3d v_b = q_w_b.conjugate() * (q_w_o * od.v_o_mps);
    m->twist.twist.linear = {v_b.x(), v_b.y(), v_b.z()};
    const Eigen::Vector3d w_b = estimator->T_b_v().rotation() * od.omega_v_radps;
    m->twist.twist.angular = {w_b.x(), w_b.y(), w_b.z()};
    // The VIO's covariance of the pose of v in o (p in o, attitude right perturbation of v).
    set_covariance(m->pose.covariance, od.pose_cov);
    vio_writer.write(*m, od.t_ns);
  }

  // The VIO's active landmarks as a point cloud in w (topics.h, kVioLandmarks: the fields).
  void publish_landmarks(int64_t stamp_ns) {
    const std::vector<vio::LandmarkOutput> landmarks = estimator->vio().landmarks();
    struct Field {
      const char* name;
      uint32_t offset;
      uint8_t datatype;
    };
    constexpr uint8_t kFloat32 = sensor_msgs_msg_dds__PointField_Constants_FLOAT32;
    constexpr uint8_t kUint32 = sensor_msgs_msg_dds__PointField_Constants_UINT32;
    constexpr uint8_t kUint8 = sensor_msgs_msg_dds__PointField_Constants_UINT8;
    constexpr std::array<Field, 7> kFields = {{{"x", 0, kFloat32},
                                               {"y", 4, kFloat32},
                                               {"z", 8, kFloat32},
                                               {"distance_sigma_m", 12, kFloat32},
                                               {"id", 16, kUint32},
                                               {"tracked_frames", 20, kUint32},
                                               {"tracked", 24, kUint8}}};
    constexpr uint32_t kPointStep = 28;  // 25 bytes of fields, padded to 4
    dds::Sample<msgs::PointCloud2> m;
    set_header(m->header, stamp_ns, "world");
    m->height = 1;
    m->width = static_cast<uint32_t>(landmarks.size());
    auto fields = dds::alloc_sequence(m->fields, static_cast<uint32_t>(kFields.size()));
    for (size_t i = 0; i < kFields.size(); ++i) {
      dds::set_string(fields[i].name, kFields[i].name);
      fields[i].offset = kFields[i].offset;
      fields[i].datatype = kFields[i].datatype;
      fields[i].count = 1;
    }
    m->is_bigendian = false;
    m->point_step = kPointStep;
    m->row_step = kPointStep * m->width;
    m->is_dense = true;
    auto data = dds::alloc_sequence(m->data, m->row_step);
    const estimation::Transform& T_w_o = estimator->T_w_o();
    for (size_t k = 0; k < landmarks.size(); ++k) {
      const vio::LandmarkOutput& l = landmarks[k];
      const Eigen::Vector3d p_w = T_w_o * l.p_o_m;
      // distance d = 1 / rho: sigma_d = sigma_rho / rho^2 (first order).
      const double rho = l.inverse_distance_per_m;
      const double sigma_rho = std::sqrt(std::max(0.0, l.inverse_distance_var));
      const float sigma_d = rho > 0.0 ? static_cast<float>(sigma_rho / (rho * rho))
                                      : std::numeric_limits<float>::infinity();
      uint8_t* point = data.data() + k * kPointStep;
      std::memset(point, 0, kPointStep);
      const auto put = [point, &kFields](size_t field, auto value) {
        std::memcpy(point + kFields[field].offset, &value, sizeof(value));
      };
      put(0, static_cast<float>(p_w.x()));
      put(1, static_cast<float>(p_w.y()));
      put(2, static_cast<float>(p_w.z()));
      put(3, sigma_d);
      put(4, static_cast<uint32_t>(std::max<int64_t>(0, l.id)));
      put(5, static_cast<uint32_t>(std::max(0, l.tracked_frames)));
      put(6, static_cast<uint8_t>(l.tracked ? 1 : 0));
      if (!p_w.allFinite()) m->is_dense = false;
    }
    landmarks_writer.write(*m, stamp_ns);
  }

  void publish_truth(int64_t now_ns) {
    if (!last_truth || last_truth->stamp_ns < next_truth_ns) return;
    next_truth_ns = last_truth->stamp_ns + kTruthPublishPeriodNs;
    const flight::Odometry& t = *last_truth;
    dds::Sample<msgs::Odometry> m;
    set_header(m->header, t.stamp_ns, "world");
    dds::set_string(m->child_frame_id, "base_link_sim_ground_truth");
    m->pose.pose.position = {t.p_w_b_m.x(), t.p_w_b_m.y(), t.p_w_b_m.z()};
    m->pose.pose.orientation = {t.q_w_b.x(), t.q_w_b.y(), t.q_w_b.z(), t.q_w_b.w()};
    const Eigen::Vector3d v_b = t.q_w_b.conjugate() * t.v_w_b_mps;
    m->twist.twist.linear = {v_b.x(), v_b.y(), v_b.z()};
    m->twist.twist.angular = {t.w_b_radps.x(), t.w_b_radps.y(), t.w_b_radps.z()};
    for (int i = 0; i < 3; ++i) {
      m->pose.covariance[i * 7] = flight::TruthUncertainty::kPosition_m * flight::TruthUncertainty::kPosition_m;
      m->pose.covariance[(i + 3) * 7] =
          flight::TruthUncertainty::kAttitude_rad * flight::TruthUncertainty::kAttitude_rad;
    }
    truth_writer.write(*m, now_ns);
  }

  void publish_health(int64_t now_ns) {
    if (now_ns < next_health_ns) return;
    next_health_ns = now_ns + kHealthPeriodNs;
    const estimation::EstimatorHealth h = estimator->health();
    dds::Sample<msgs::EstimatorHealth> s;
    set_header(s->header, now_ns, "");
    dds::set_string(s->vehicle, vehicle);
    dds::set_string(s->state, estimation::estimator_state_name(h.state));
    s->vio_initialised = h.vio_initialised;
    s->fusion_initialised = h.fusion_initialised;
    s->frames = h.frames;
    s->active_features = static_cast<uint32_t>(h.last_frame.active_features);
    s->tracked_features = static_cast<uint32_t>(h.last_frame.tracked);
    s->outlier_features = static_cast<uint32_t>(h.last_frame.outliers);
    s->lost_features = static_cast<uint32_t>(h.last_frame.lost);
    s->vio_static = h.last_frame.is_static;
    s->mean_patch_error =
        h.last_frame.tracked > 0 ? static_cast<float>(h.last_frame.mean_patch_error) : NAN;
    s->frame_cpu_p50_ms = frame_cpu.size() ? static_cast<float>(frame_cpu.percentile(0.5) * 1e-6) : NAN;
    s->frame_cpu_p99_ms = frame_cpu.size() ? static_cast<float>(frame_cpu.percentile(0.99) * 1e-6) : NAN;
    const fusion::FusionHealth& f = h.fusion;
    s->poses_applied = f.poses_applied;
    s->poses_rejected = f.poses_rejected_no_imu + f.poses_rejected_invalid +
                        f.poses_rejected_out_of_order + f.poses_rejected_too_old +
                        f.poses_rejected_ahead + f.poses_rejected_gate;
    s->last_nis = static_cast<float>(f.last_nis);
    s->recent_nis = static_cast<float>(f.recent_nis);
    s->pose_delay_ms = static_cast<float>(f.last_delay_s * 1e3);
    s->truth_position_error_m = static_cast<float>(truth_error_m);
    s->truth_position_rms_m =
        truth_error_sq_m2.empty()
            ? NAN
            : static_cast<float>(std::sqrt(std::max(0.0, truth_error_sq_sum_m2) /
                                           static_cast<double>(truth_error_sq_m2.size())));
    s->truth_yaw_error_deg = static_cast<float>(truth_yaw_error_deg);
    const bool inliers = h.last_frame.gated > h.last_frame.outliers;
    s->gated_features = static_cast<uint32_t>(std::max(0, h.last_frame.gated));
    s->vio_mean_gate_nis = inliers ? static_cast<float>(h.last_frame.mean_gate_nis) : NAN;
    s->vio_max_gate_nis = inliers ? static_cast<float>(h.last_frame.max_gate_nis) : NAN;
    health_writer.write(*s, now_ns);
  }
};

EstimationNode::EstimationNode(const EstimationArgs& args, ViSensorNode& vi,
                               dds::Participant& participant, const std::string& vehicle)
    : impl_(std::make_unique<Impl>(args, vi, participant, vehicle)) {
  const calib::SensorCalibration& c = vi.calibration();
  if (c.cameras.empty()) throw std::runtime_error("--odometry vio: the VI calibration has no camera");
  const math::Transform T_c_v = c.cameras[0].T_c_v;
  const math::Transform T_b_v = c.T_b_c * T_c_v;
  impl_->estimator = std::make_unique<estimation::Estimator>(
      args.estimator_config.empty() ? estimation::EstimatorOptions{}
                                    : estimation::load_estimator_options(args.estimator_config),
      args.vio_config.empty() ? vio::VioOptions{} : vio::load_vio_options(args.vio_config),
      args.fusion_config.empty() ? fusion::FusionOptions{}
                                 : fusion::load_fusion_options(args.fusion_config),
      c.cameras[0].intrinsics, T_b_v, T_c_v.inverse());
  if (!args.truth_path.empty() && std::filesystem::exists(args.truth_path)) {
    impl_->truth = std::make_unique<flight::SimTruthOdometry>(args.truth_path, args.truth_sample_time);
  }
}

EstimationNode::~EstimationNode() = default;

std::optional<flight::Odometry> EstimationNode::step(int64_t now_ns, const N1Telemetry& t) {
  Impl& m = *impl_;
  m.process_vi(now_ns);
  const std::string state = estimation::estimator_state_name(m.estimator->state());
  if (state != m.logged_state) {  // state changes go to the daemon's log
    m.logged_state = state;
    const std::string why = m.estimator->not_ready_reason();
    std::fprintf(stderr, "kestreld: estimator %s at t = %.3f s%s%s\n", state.c_str(), time::to_s(now_ns),
                 why.empty() ? "" : ": ", why.c_str());
  }
  if (m.truth) {
    if (auto o = m.truth->poll(now_ns)) m.last_truth = *o;
  }
  bool moved = false;  // the fused state moved to a new autopilot IMU sample
  if (t.sequence != m.telemetry_sequence) {
    m.telemetry_sequence = t.sequence;
    if (t.acceleration_valid && t.angular_rate_valid && t.attitude_valid) {
      // The N1's FRD body IMU turned into FLU (the driver's acc_zup / w_b_radps).
      fusion::ImuSample u;
      u.t_ns = t.stamp_ns;
      u.accel_b_mps2 = t.acc_zup;
      u.gyro_b_radps = t.w_b_radps;
      moved = m.estimator->add_body_imu(u, t.q_w_b);
    }
  }
  // A newer VIO pose than in the last odometry handed out (applied at its frame, or when the IMU
  // reached a waiting one; with output_pending_poses at its frame in any case) changes the state
  // without a new IMU sample. The cheap stamp says when to look; the output says which pose it
  // holds (a waiting pose the output predictor's gate rejects is not in it: no new camera pose).
  const int64_t pose_t_ns = m.estimator->output_pose_t_ns();
  if (!moved && pose_t_ns == m.pose_t_out_ns) return std::nullopt;
  int64_t held_pose_t_ns = -1;
  const fusion::FusionOutput out = m.estimator->output(&held_pose_t_ns);
  if (!out.valid) return std::nullopt;
  m.pose_t_out_ns = pose_t_ns;
  m.last_output = out;
  m.new_pose = held_pose_t_ns != m.held_pose_t_ns;
  m.held_pose_t_ns = held_pose_t_ns;
  if (moved) {
    m.compare_with_truth(out);
    m.odometry_due = true;
  }
  flight::Odometry o;
  o.stamp_ns = out.t_ns;
  o.p_w_b_m = out.state.p_w_b_m;
  o.v_w_b_mps = out.state.v_w_b_mps;
  o.q_w_b = out.state.q_w_b;
  o.w_b_radps = out.omega_b_radps;
  return o;
}

void EstimationNode::publish(int64_t now_ns) {
  Impl& m = *impl_;
  if (m.odometry_due) {
    m.odometry_due = false;
    m.publish_fused(m.last_output);
  }
  if (m.vio_due) {
    m.vio_due = false;
    if (const auto od = m.estimator->vio_odometry()) {
      m.publish_vio(*od);
      m.publish_landmarks(od->t_ns);
    }
  }
  m.publish_truth(now_ns);
  m.publish_health(now_ns);
}

std::string EstimationNode::takeoff_blocker() const { return impl_->estimator->not_ready_reason(); }

std::string EstimationNode::state_name() const {
  return estimation::estimator_state_name(impl_->estimator->state());
}

int64_t EstimationNode::fused_image_stamp_ns() const { return impl_->held_pose_t_ns; }

bool EstimationNode::last_odometry_has_new_pose() const { return impl_->new_pose; }

int64_t EstimationNode::image_received_ns(int64_t exposure_ns) const {
  for (auto it = impl_->received.rbegin(); it != impl_->received.rend(); ++it) {
    if (it->first == exposure_ns) return it->second;
  }
  return -1;
}

safety::EstimatorHealth EstimationNode::safety_health() const {
  safety::EstimatorHealth h;
  h.source = "vio+fusion";
  const estimation::Estimator& e = *impl_->estimator;
  const estimation::EstimatorHealth eh = e.health();
  h.initialised = eh.fusion_initialised;
  h.tracking = e.state() != estimation::EstimatorState::kDegraded;
  if (const fusion::FusionOutput out = e.output(); out.valid) {
    const Eigen::Vector3d var_m2 = out.pose_covariance.diagonal().head<3>();
    h.position_std_m = std::sqrt(var_m2.maxCoeff());
    h.diverged = !out.state.p_w_b_m.allFinite() || !out.pose_covariance.allFinite() ||
                 !std::isfinite(h.position_std_m);
    const double gate = e.fusion_options().gate_nis;
    if (gate > 0.0 && eh.fusion.poses_applied > 0) h.innovation_ratio = eh.fusion.recent_nis / gate;
  }
  return h;
}

std::string EstimationNode::description() const {
  std::string d = "VIO (daemon/vio) + fusion (daemon/fusion) on " + impl_->vi.description();
  if (impl_->truth) d += "; ground truth from " + impl_->truth->path() + " published for review only";
  return d;
}

}  // namespace kestrel::daemon
