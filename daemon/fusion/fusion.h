// The sensor-fusion filter: an error-state EKF (MSF-style, models in fusion_model.h) that
// propagates with the autopilot's IMU (50 Hz) and updates with the VIO's pose (30 Hz), applying
// each delayed pose at its own time through a state buffer and re-propagating to the newest IMU
// sample. A plain class: inputs in, outputs out, no threads, no I/O, no allocation per sample.
//
//   Fusion f(load_fusion_options("config/fusion.yaml"));
//   f.add_imu(imu);                 // every autopilot IMU sample, in time order
//   f.add_pose(pose);               // every VIO pose, when it arrives (stamped with its own time)
//   if (f.initialised()) {
//     const FusionOutput out = f.output();   // the state at the newest IMU sample
//     // -> nav_msgs/Odometry: header.frame_id = w, child_frame_id = b,
//     //    pose = (out.state.p_w_b_m, out.state.q_w_b) with out.pose_covariance,
//     //    twist = (out.v_b_mps, out.omega_b_radps) with out.twist_covariance.
//   }
//
// Delays: a pose stamped t belongs to IMU time t - pose_delay_s (MSF's convention). Poses later
// than the newest IMU sample wait in a short queue until the IMU reaches them; poses earlier
// than the oldest buffered state, older than max_measurement_age_s or not later than the
// previous pose are rejected and counted. Between two buffered IMU samples the filter inserts
// an interpolated state at the measurement's exact time.
#pragma once

#include <cstdint>
#include <vector>

#include "daemon/fusion/fusion_model.h"
#include "daemon/fusion/fusion_options.h"
#include "daemon/fusion/ring_buffer.h"

namespace kestrel::fusion {

// A VIO pose: the pose sensor v in the odometry frame o.
struct PoseMeasurement {
  int64_t t_ns = 0;  // the time the pose refers to (e.g. image exposure), before pose_delay_s
  Transform T_o_v;
  // Used when use_measurement_covariance: rows/cols (position in o [m^2], attitude as the right
  // perturbation R_o_v Exp(dtheta) [rad^2]). NaN entries make the measurement invalid then.
  Mat6 covariance = Mat6::Identity();
};

enum class ImuStatus {
  kPropagated,          // the state now stands at this sample
  kStored,              // not initialised yet: kept for the initialisation
  kRejectedInvalid,     // NaN/inf or beyond max_accel_mps2 / max_gyro_radps
  kRejectedOutOfOrder,  // not later than the previous sample
  kGapReset,            // gap > max_imu_gap_s: the filter was reset (re-initialises from a pose)
};

enum class PoseStatus {
  kApplied,             // update at the measurement's time, state re-propagated to now
  kInitialised,         // the filter was initialised from this pose
  kPending,             // later than the newest IMU sample: applied when the IMU gets there
  kRejectedNoImu,       // no IMU sample yet: cannot initialise
  kRejectedInvalid,     // NaN/inf, non-unit quaternion, bad covariance
  kRejectedOutOfOrder,  // not later than the previous pose
  kRejectedTooOld,      // older than max_measurement_age_s or than the oldest buffered state
  kRejectedAhead,       // more than max_measurement_ahead_s after the newest IMU sample, or
                        // the pending queue is full
  kRejectedGate,        // NIS above the Mahalanobis gate
};

const char* to_string(ImuStatus s);
const char* to_string(PoseStatus s);

struct FusionHealth {
  bool initialised = false;
  // IMU.
  uint64_t imu_samples = 0;  // accepted
  uint64_t imu_rejected_invalid = 0;
  uint64_t imu_rejected_out_of_order = 0;
  uint64_t imu_gap_resets = 0;
  // Pose measurements.
  uint64_t poses_received = 0;
  uint64_t poses_applied = 0;
  int64_t last_applied_pose_t_ns = -1;  // stamp (before the delay) of the newest pose in the state
  uint64_t poses_rejected_no_imu = 0;
  uint64_t poses_rejected_invalid = 0;
  uint64_t poses_rejected_out_of_order = 0;
  uint64_t poses_rejected_too_old = 0;
  uint64_t poses_rejected_ahead = 0;
  uint64_t poses_rejected_gate = 0;
  uint64_t initialisations = 0;
  uint64_t rejection_resets = 0;  // re-initialisations after max_consecutive_rejections
  int consecutive_rejections = 0;  // gate rejections since the last applied pose
  // Innovation statistics of the last processed (applied or gated) pose.
  Vec6 last_innovation = Vec6::Zero();  // (position in o [m], attitude [rad]), z (-) h
  double last_nis = 0.0;                // r^T S^-1 r (chi2 with 6 dof when consistent)
  double mean_nis = 0.0;                // mean NIS of the applied poses (6 when consistent)
  // Exponentially weighted mean NIS of the applied poses, weight 1/kRecentNisPoses (about one
  // second at 30 Hz): 6 when consistent; what a health monitor should watch.
  static constexpr int kRecentNisPoses = 30;
  double recent_nis = 0.0;
  double last_delay_s = 0.0;  // newest IMU time - measurement time, when it was processed
  double max_delay_s = 0.0;
  int repropagated_steps = 0;  // IMU steps re-propagated by the last update
};

// The state at one IMU sample, with everything a ROS 2 nav_msgs/Odometry needs.
struct FusionOutput {
  bool valid = false;  // false until initialised
  int64_t t_ns = 0;
  State state;
  Covariance covariance = Covariance::Zero();  // of the error state (layout err:: in the model)
  Vec3 omega_b_radps = Vec3::Zero();  // bias-corrected body rate
  Vec3 v_b_mps = Vec3::Zero();        // velocity in the body frame, R_w_b^T v_w_b
  Vec3 a_w_mps2 = Vec3::Zero();       // bias-corrected acceleration in w (gravity removed)
  // (p_w_b [m^2], attitude right perturbation q_w_b Exp(dtheta) [rad^2]).
  Mat6 pose_covariance = Mat6::Zero();
  // (v_b [m^2/s^2], omega_b [rad^2/s^2]), including the gyro's white noise.
  Mat6 twist_covariance = Mat6::Zero();
};

class Fusion {
 public:
  explicit Fusion(const FusionOptions& options);  // validates (OptionsError)

  ImuStatus add_imu(const ImuSample& imu);
  PoseStatus add_pose(const PoseMeasurement& pose);

  bool initialised() const { return initialised_; }
  // The newest state (valid = false before initialisation).
  FusionOutput output() const;
  // The newest state with the poses that wait for the IMU already in it, an output predictor:
  // a copy of the newest state is propagated to each waiting pose's time with the newest IMU
  // sample held and updated with it (gated as usual; nothing in the filter or its health changes;
  // the filter applies the poses itself when the IMU gets there). t_ns is then the newest waiting
  // pose's time. Equal to output() when none waits. last_pose_t_ns: the newest pose in it (-1:
  // none).
  FusionOutput output_with_pending(int64_t* last_pose_t_ns = nullptr) const;
  const FusionHealth& health() const { return health_; }
  const FusionOptions& options() const { return options_; }
  // Back to the uninitialised state (counters kept).
  void reset();

  // Introspection for tests and benchmarks.
  std::size_t buffered_states() const { return buffer_.size(); }
  std::size_t pending_measurements() const { return pending_.size(); }
  // The stamp (before the delay) of the newest pose waiting for the IMU, -1 when none waits.
  int64_t newest_pending_pose_t_ns() const { return pending_.empty() ? -1 : pending_.back().pose.t_ns; }

 private:
  struct Entry {
    ImuSample u;  // the IMU sample at this time (interpolated for inserted entries)
    State x;
    Covariance P = Covariance::Zero();
  };

  void initialise(const PoseMeasurement& pose, int64_t t_meas_ns);
  // to = propagation of from over [from.u.t, u1.t].
  void propagate_entry(const Entry& from, const ImuSample& u1, Entry* to) const;
  // Applies a (checked) measurement at t_meas_ns inside the buffer; re-propagates.
  PoseStatus apply(const PoseMeasurement& pose, int64_t t_meas_ns);
  // The EKF update of one entry. Returns kApplied or kRejectedGate / kRejectedInvalid.
  PoseStatus update(Entry& e, const PoseMeasurement& pose);
  // The same without the health's innovation statistics (nis: the pose's NIS when computed).
  PoseStatus update_entry(Entry& e, const PoseMeasurement& pose, double* nis, Vec6* r) const;
  // The output of entry e; step_s: the IMU's step, for the gyro's white noise over one step.
  FusionOutput output_of(const Entry& e, double step_s) const;
  double newest_step_s() const;  // between the two newest entries (0 with fewer)
  void apply_pending();
  bool pose_valid(const PoseMeasurement& pose) const;
  void note_rejection(PoseStatus s);

  FusionOptions options_;
  Mat6 fixed_measurement_covariance_ = Mat6::Identity();
  Eigen::Matrix<double, 12, 1> aux_random_walk_ = Eigen::Matrix<double, 12, 1>::Zero();  // /s
  bool initialised_ = false;
  RingBuffer<Entry> buffer_;
  // Not initialised: the newest IMU samples (for the gravity initialisation).
  RingBuffer<ImuSample> pre_init_imu_;
  bool have_imu_ = false;
  ImuSample last_imu_;
  int64_t last_measurement_t_ns_ = 0;
  bool have_measurement_ = false;
  struct Pending {
    int64_t t_meas_ns;
    PoseMeasurement pose;
  };
  std::vector<Pending> pending_;  // time order, capacity reserved
  FusionHealth health_;
  uint64_t nis_count_ = 0;
};

}  // namespace kestrel::fusion
