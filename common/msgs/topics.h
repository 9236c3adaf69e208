// The DDS topics of a Kestrel vehicle: one table shared by kestreld (publisher of telemetry, reader
// of commands), kestrel (the ground station) and the loggers.
//
// Naming follows rmw_cyclonedds, so ROS 2 tools see the topics: the ROS topic /<vehicle>/<suffix>
// is the DDS topic "rt/<vehicle>/<suffix>". Compose and validate full names with
// kestrel::dds::topic_name(vehicle, suffix) (common/dds/names.h): e.g. ("m100", kStatus) gives
// "rt/m100/kestrel/status". Several vehicles share a domain by their namespace.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace kestrel::msgs {

// The vehicle name used when --vehicle is not given.
inline constexpr std::string_view kDefaultVehicle = "m100";
// Prefix of ROS 2 topics in DDS (rmw_cyclonedds).
inline constexpr std::string_view kRosTopicPrefix = "rt/";

// Topic suffixes (after "rt/<vehicle>/").
namespace topics {
// kestrel_msgs/VehicleStatus, ~2 Hz, latched: the daemon's summary (link, authority, flight status
// ...).
inline constexpr std::string_view kStatus = "kestrel/status";
// kestrel_msgs/LinkHealth, ~2 Hz, latched: N1 serial link counters.
inline constexpr std::string_view kLink = "kestrel/link";
// kestrel_msgs/AutopilotState, 50 Hz, sensor data: each N1 broadcast decoded.
inline constexpr std::string_view kAutopilotState = "autopilot/state";
// kestrel_msgs/Command, ground station -> daemon, reliable.
inline constexpr std::string_view kCommand = "kestrel/command";
// kestrel_msgs/CommandAck, daemon -> ground station, reliable.
inline constexpr std::string_view kCommandAck = "kestrel/command_ack";
// kestrel_msgs/ViSensorStatus, ~2 Hz, latched: the VI-sensor driver's counters, rates and clock.
inline constexpr std::string_view kViSensorStatus = "kestrel/vi_sensor";
// kestrel_msgs/MissionChunk, ground station -> daemon, reliable: mission uploads (the daemon's
// replies travel on kCommandAck, kind KIND_MISSION_UPLOAD).
inline constexpr std::string_view kMissionUpload = "kestrel/mission_upload";
// kestrel_msgs/MissionProgress, ~5 Hz, latched: the mission executor.
inline constexpr std::string_view kMissionProgress = "kestrel/mission_progress";
// std_msgs/String, latched, once at start: the daemon's effective configuration as a JSON
// document {"vehicle", "program", "args": [...], "files": [{"role", "path", "sha256", "bytes",
// "text"}]} (the YAML texts kestreld loaded); recorders store it as attachments and metadata.
inline constexpr std::string_view kConfig = "kestrel/config";
// Standard ROS 2 messages the daemon publishes for ROS tools and loggers (reserved names; the
// producers appear as the stack grows).
inline constexpr std::string_view kAutopilotImu = "autopilot/imu";  // sensor_msgs/Imu
inline constexpr std::string_view kBattery = "battery";             // sensor_msgs/BatteryState
inline constexpr std::string_view kOdometry = "odometry";           // nav_msgs/Odometry
inline constexpr std::string_view kPose = "pose";                   // geometry_msgs/PoseStamped
inline constexpr std::string_view kPath = "path";                   // nav_msgs/Path
inline constexpr std::string_view kGoalPose =
    "goal_pose";  // geometry_msgs/PoseStamped (rviz2 "2D Goal Pose")
inline constexpr std::string_view kDiagnostics = "diagnostics";   // diagnostic_msgs/DiagnosticArray
inline constexpr std::string_view kCameraImage = "camera/image";  // sensor_msgs/Image
inline constexpr std::string_view kCameraImageCompressed =
    "camera/image/compressed";  // sensor_msgs/CompressedImage
inline constexpr std::string_view kExternalWrench =
    "control/external_wrench";  // geometry_msgs/WrenchStamped
// nav_msgs/Odometry, 50 Hz while the position controller flies: the reference at the control step
// (pose: reference position and the attitude it needs; twist: reference velocity, in the child
// frame as nav_msgs has it), stamped with the odometry sample it was computed from.
inline constexpr std::string_view kControlReference = "control/reference";
// Estimator in the loop (daemon/estimation): the fused odometry is kOdometry (50 Hz, child frame
// base_link); the VIO's own pose at the camera rate (nav_msgs/Odometry of the body in the VIO
// frame o, expressed in w through the anchor T_w_o, child frame base_link_vio).
inline constexpr std::string_view kVioOdometry = "vio/odometry";
// sensor_msgs/PointCloud2 at the camera rate: the VIO's landmarks (frame world, through T_w_o),
// one point per active landmark with fields x, y, z (float32, m), distance_sigma_m (float32: the
// landmark's distance sigma along its bearing), id (uint32, stable over the landmark's life),
// tracked_frames (uint32), tracked (uint8: used in the last update). Foxglove draws it in 3D.
inline constexpr std::string_view kVioLandmarks = "vio/landmarks";
// kestrel_msgs/EstimatorHealth, ~2 Hz, latched: VIO features, fusion NIS, estimate vs truth.
inline constexpr std::string_view kEstimatorHealth = "kestrel/estimator";
// nav_msgs/Odometry, 50 Hz: the SIMULATOR'S TRUE STATE (child frame base_link_sim_ground_truth),
// published beside the estimate when the simulator's truth page is there (for review).
inline constexpr std::string_view kGroundTruth = "ground_truth";
// nav_msgs/Odometry, <= 100 Hz (each new truth sample the loop reads), reliable, SIMULATION ONLY
// (kestreld --publish-sim-truth): the simulator's true state for evaluating a flight
// (child_frame_id "base_link_sim_ground_truth"), never an input of the controller.
inline constexpr std::string_view kSimGroundTruth = "sim/ground_truth";
// geometry_msgs/WrenchStamped, with sim/ground_truth, SIMULATION ONLY: the simulator's true
// aerodynamic force on the vehicle (wind and drag; frame "world", N; torque NaN), what the
// disturbance observer (control/external_wrench) estimates.
inline constexpr std::string_view kSimAirForce = "sim/air_force";
// kestrel_msgs/N1Setpoint, 50 Hz while the daemon streams attitude setpoints: what the driver sends
// to the N1 (and the command before compensation); logged for system identification.
inline constexpr std::string_view kN1Setpoint = "control/n1_setpoint";
}  // namespace topics

// The QoS a topic is written and read with (mapped to DDS QoS by kestrel::dds::make_qos).
enum class QosProfile : std::uint8_t {
  kDefault,     // ROS default: reliable, keep last 10, volatile
  kSensorData,  // ROS sensor data: best effort, keep last 5, volatile
  kLatched,     // reliable, keep last 1, transient local (a late reader gets the last sample)
};

struct TopicInfo {
  std::string_view suffix;    // after "rt/<vehicle>/"
  std::string_view ros_type;  // ROS 2 type, "pkg/msg/Name"
  std::string_view dds_type;  // DDS type name, "pkg::msg::dds_::Name_"
  QosProfile qos;
  std::string_view producer;  // which program writes it
};

// Every topic of a vehicle.
std::span<const TopicInfo> all_topics();
// The entry of a suffix, or nullptr if the suffix is not one of ours.
const TopicInfo* find_topic(std::string_view suffix);

// "pkg/msg/Name" -> "pkg::msg::dds_::Name_" (rmw_cyclonedds' rule); "" if the input has not that
// shape.
std::string ros_to_dds_type(std::string_view ros_type);
// "pkg::msg::dds_::Name_" -> "pkg/msg/Name"; "" if the input has not that shape.
std::string dds_to_ros_type(std::string_view dds_type);

}  // namespace kestrel::msgs
