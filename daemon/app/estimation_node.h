// kestreld's estimation stage (`--odometry vio`): the VI-sensor stage's synchronised images and
// IMU (ViSensorNode's estimator queues) and the N1's 50 Hz IMU (driver telemetry) into the
// estimator (daemon/estimation: VIO -> fusion); its fused state is the position controller's
// odometry. Runs in the daemon's loop (deterministic in lockstep: the simulator's clock stands
// still while the daemon computes). Publishes
//   odometry           nav_msgs/Odometry, the fused state at every autopilot IMU sample (50 Hz),
//                      frame world, child base_link, pose covariance (p [m^2], attitude as the
//                      right perturbation q_w_b Exp(d) [rad^2]), twist in base_link
//   vio/odometry       nav_msgs/Odometry, the VIO's body pose at the camera rate, in world through
//                      the anchor T_w_o, child base_link_vio
//   kestrel/estimator  kestrel_msgs/EstimatorHealth at 2 Hz (latched)
//   ground_truth       nav_msgs/Odometry of the simulator's truth page (50 Hz) when it exists,
//                      child base_link_sim_ground_truth: the estimate is compared with it (RMS in
//                      the health message), it never feeds the controller.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/dds/participant.h"
#include "daemon/app/vi_sensor_node.h"
#include "daemon/flight/position_controller.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/safety/estimator_health.h"

namespace kestrel::daemon {

struct EstimationArgs {
  std::string vio_config;         // VIO options (YAML); "" = defaults
  std::string fusion_config;      // fusion options (YAML); "" = defaults (T_b_v: calibration's)
  std::string estimator_config;   // estimator options (YAML); "" = defaults
  std::string truth_path;         // the simulator's truth page for ground_truth; "" = none
  bool truth_sample_time = false; // lockstep: stamp truth with its simulated time
};

class EstimationNode {
 public:
  /// The VI stage must not drain its queues (ViSensorArgs::drain = false). Throws on bad options.
  EstimationNode(const EstimationArgs& args, ViSensorNode& vi, dds::Participant& participant,
                 const std::string& vehicle);
  ~EstimationNode();
  EstimationNode(const EstimationNode&) = delete;
  EstimationNode& operator=(const EstimationNode&) = delete;

  /// Runs the estimator on what arrived (VI queues, a new N1 broadcast). Returns the fused
  /// odometry when it moved to a new autopilot IMU sample or took in a new VIO pose
  /// (last_odometry_has_new_pose()).
  std::optional<flight::Odometry> step(int64_t now_ns, const N1Telemetry& telemetry);
  /// The odometry step() returned last holds a VIO pose the previous one did not.
  bool last_odometry_has_new_pose() const;
  /// When (daemon clock) the frame exposed at `exposure_ns` was read from the VI stage; -1 when
  /// not among the last 64 frames.
  int64_t image_received_ns(int64_t exposure_ns) const;
  /// DDS output of this iteration (after the setpoint is written: off the latency path).
  void publish(int64_t now_ns);
  /// "" when take-off may go ahead, else why not (the supervisor's take-off gate).
  std::string takeoff_blocker() const;
  /// "waiting_static", "initialising", "tracking", "degraded".
  std::string state_name() const;
  /// Exposure time of the newest frame whose VIO pose the fused state handed out contains
  /// (applied, or waiting for the autopilot's IMU with estimator.yaml output_pending_poses); -1 none.
  int64_t fused_image_stamp_ns() const;
  std::string description() const;
  /// What the safety stage watches (daemon/safety/estimator_health.h): initialised when the
  /// fusion is, tracking unless the estimator is degraded, the fused position's largest 1-sigma,
  /// the fusion's recent NIS over its gate, diverged on a non-finite state or covariance. The
  /// stamp is left to the caller (the odometry it flies).
  safety::EstimatorHealth safety_health() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::daemon
