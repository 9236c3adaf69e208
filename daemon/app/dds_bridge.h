// kestreld's DDS edge: publishes the driver's telemetry, status and link health, and carries
// ground-station commands in and their acknowledgements out. Conversion only: no flight logic.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "daemon/mission/mission_executor.h"
#include <Eigen/Geometry>

#include "common/dds/participant.h"
#include "daemon/app/command_gate.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/supervisor/supervisor.h"

namespace kestrel::daemon {

struct DaemonHealth {
  int64_t uptime_ns = 0;
  std::string port;
  std::string controller_state;
  std::string estimator_state = "none";  // no visual-inertial estimator in this build yet
  // The position controller (see the VehicleStatus_ IDL): NaN / -1 when unknown.
  std::string odometry_source = "none";
  int64_t odometry_age_ns = -1;
  Eigen::Vector3d position_w_m = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d external_force_w_N = Eigen::Vector3d::Constant(NAN);
  double latency_p50_ms = NAN;
  double latency_p99_ms = NAN;
  uint32_t latency_samples = 0;
  double nmpc_solve_p99_ms = NAN;
  // Image exposure -> setpoint frame written (--odometry vio): NaN / 0 when none.
  double image_latency_p50_ms = NAN;
  double image_latency_p99_ms = NAN;
  uint32_t image_latency_samples = 0;
  double image_arrival_latency_p50_ms = NAN;  // the daemon's share: frame read -> setpoint written
  double image_arrival_latency_p99_ms = NAN;
  // The safety stage (daemon/safety): engaged response, reasons, pre-arm failures ("" = ready).
  std::string failsafe_state = "none";
  std::string failsafe_reason;
  std::string prearm;
  std::string prearm_categories;  // one per prearm failure, same order, joined by "; "
};

/// One odometry sample for nav_msgs/Odometry: pose of `child_frame_id` in `frame_id`, twist in
/// the child (body) frame, 1-sigma uncertainties for the covariance diagonals.
struct OdometryMessage {
  int64_t stamp_ns = 0;
  std::string frame_id;
  std::string child_frame_id;
  Eigen::Vector3d p_w_b_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_w_b_mps = Eigen::Vector3d::Zero();  // in w (turned into b for the message)
  Eigen::Vector3d w_b_radps = Eigen::Vector3d::Zero();
  double position_std_m = 0.0, attitude_std_rad = 0.0;
  double velocity_std_mps = 0.0, angular_rate_std_radps = 0.0;
};

class DdsBridge {
 public:
  DdsBridge(dds::Participant& participant, std::string vehicle);
  ~DdsBridge();
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;

  /// Publishes one decoded broadcast (autopilot state, IMU) stamped `stamp_ns`.
  void publish_broadcast(const N1Telemetry& telemetry, int64_t stamp_ns);
  /// Publishes status, link health and battery.
  void publish_status(const N1Driver& driver, const DaemonHealth& health, int64_t stamp_ns);
  /// Commands received since the last call (commands for another vehicle are dropped).
  std::vector<CommandRequest> take_commands();
  void publish_reply(const CommandReply& reply);
  /// nav_msgs/Odometry on rt/<vehicle>/odometry.
  void publish_odometry(const OdometryMessage& odometry);
  /// The controller's reference (nav_msgs/Odometry) on rt/<vehicle>/control/reference.
  void publish_reference(const OdometryMessage& reference);
  // sim/ground_truth (simulation only: the simulator's true state, for evaluation).
  void publish_sim_ground_truth(const OdometryMessage& truth);
  // sim/air_force (simulation only: the true aerodynamic force, world frame, N).
  void publish_sim_air_force(int64_t stamp_ns, const Eigen::Vector3d& force_w_N);
  /// The observer's external force (geometry_msgs/WrenchStamped, world frame, N; torque NaN: the
  /// observer estimates moments as angular accelerations) on rt/<vehicle>/control/external_wrench.
  void publish_external_force(int64_t stamp_ns, const Eigen::Vector3d& force_w_N);
  /// Goals from rt/<vehicle>/goal_pose (geometry_msgs/PoseStamped, world frame; rviz2's "2D Goal
  /// Pose") since the last call, as GOTO requests (source "goal_pose", yaw from the orientation).
  std::vector<CommandRequest> take_goal_poses();
  /// Mission upload chunks (rt/<vehicle>/kestrel/mission_upload) since the last call (chunks for
  /// another vehicle are dropped).
  std::vector<mission::MissionChunk> take_mission_chunks();
  /// Checks every command and mission chunk with `gate` (not owned; nullptr: none) before
  /// handing it out; refused ones come out of take_rejected() as REJECTED replies.
  void set_command_gate(CommandGate* gate);
  // How long requests taken in are remembered to recognise retransmissions (retransmissions.h).
  void set_retransmit_retention(int64_t retention_ns);
  /// Replies (stamped `now_ns`) to the input the gate refused since the last call.
  std::vector<CommandReply> take_rejected(int64_t now_ns);
  /// The mission executor's progress on rt/<vehicle>/kestrel/mission_progress (latched).
  void publish_mission_progress(const mission::MissionProgress& progress, int64_t stamp_ns);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::daemon
