#include "common/msgs/ros2_msg_definitions.h"

#include <array>
#include <stdexcept>

namespace kestrel::msgs {
namespace {

struct Definition {
  std::string_view name;  // "pkg/Name" (the form of MSG: lines)
  std::string_view text;  // own .msg text, fields and constants
};

// Kept in the field order of common/msgs/idl/*.idl (tests/dds checks the two agree on the CDR
// bytes).
constexpr std::array kDefinitions = {
    Definition{"builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"},
    Definition{"builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"},
    Definition{"std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"},
    Definition{"std_msgs/String", "string data\n"},
    Definition{"geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"},
    Definition{"geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"},
    Definition{"geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"},
    Definition{"geometry_msgs/Pose",
               "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"},
    Definition{"geometry_msgs/PoseStamped", "std_msgs/Header header\ngeometry_msgs/Pose pose\n"},
    Definition{"geometry_msgs/PointStamped", "std_msgs/Header header\ngeometry_msgs/Point point\n"},
    Definition{"geometry_msgs/Vector3Stamped",
               "std_msgs/Header header\ngeometry_msgs/Vector3 vector\n"},
    Definition{"geometry_msgs/Twist",
               "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"},
    Definition{"geometry_msgs/TwistStamped", "std_msgs/Header header\ngeometry_msgs/Twist twist\n"},
    Definition{"geometry_msgs/Accel",
               "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"},
    Definition{"geometry_msgs/PoseWithCovariance",
               "geometry_msgs/Pose pose\nfloat64[36] covariance\n"},
    Definition{"geometry_msgs/PoseWithCovarianceStamped",
               "std_msgs/Header header\ngeometry_msgs/PoseWithCovariance pose\n"},
    Definition{"geometry_msgs/TwistWithCovariance",
               "geometry_msgs/Twist twist\nfloat64[36] covariance\n"},
    Definition{"geometry_msgs/Wrench",
               "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n"},
    Definition{"geometry_msgs/WrenchStamped",
               "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n"},
    Definition{"geometry_msgs/Transform",
               "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"},
    Definition{
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"},
    Definition{
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
        "geometry_msgs/TwistWithCovariance twist\n"},
    Definition{"nav_msgs/Path", "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n"},
    Definition{
        "sensor_msgs/Imu",
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] "
        "orientation_covariance\n"
        "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
        "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n"},
    Definition{
        "sensor_msgs/BatteryState",
        "uint8 POWER_SUPPLY_STATUS_UNKNOWN=0\nuint8 POWER_SUPPLY_STATUS_CHARGING=1\n"
        "uint8 POWER_SUPPLY_STATUS_DISCHARGING=2\nuint8 POWER_SUPPLY_STATUS_NOT_CHARGING=3\n"
        "uint8 POWER_SUPPLY_STATUS_FULL=4\nuint8 POWER_SUPPLY_HEALTH_UNKNOWN=0\n"
        "uint8 POWER_SUPPLY_HEALTH_GOOD=1\nuint8 POWER_SUPPLY_HEALTH_OVERHEAT=2\n"
        "uint8 POWER_SUPPLY_HEALTH_DEAD=3\nuint8 POWER_SUPPLY_HEALTH_OVERVOLTAGE=4\n"
        "uint8 POWER_SUPPLY_HEALTH_UNSPEC_FAILURE=5\nuint8 POWER_SUPPLY_HEALTH_COLD=6\n"
        "uint8 POWER_SUPPLY_HEALTH_WATCHDOG_TIMER_EXPIRE=7\nuint8 "
        "POWER_SUPPLY_HEALTH_SAFETY_TIMER_EXPIRE=8\n"
        "uint8 POWER_SUPPLY_TECHNOLOGY_UNKNOWN=0\nuint8 POWER_SUPPLY_TECHNOLOGY_NIMH=1\n"
        "uint8 POWER_SUPPLY_TECHNOLOGY_LION=2\nuint8 POWER_SUPPLY_TECHNOLOGY_LIPO=3\n"
        "uint8 POWER_SUPPLY_TECHNOLOGY_LIFE=4\nuint8 POWER_SUPPLY_TECHNOLOGY_NICD=5\n"
        "uint8 POWER_SUPPLY_TECHNOLOGY_LIMN=6\n"
        "std_msgs/Header header\nfloat32 voltage\nfloat32 temperature\nfloat32 current\nfloat32 "
        "charge\n"
        "float32 capacity\nfloat32 design_capacity\nfloat32 percentage\nuint8 power_supply_status\n"
        "uint8 power_supply_health\nuint8 power_supply_technology\nbool present\nfloat32[] "
        "cell_voltage\n"
        "float32[] cell_temperature\nstring location\nstring serial_number\n"},
    Definition{
        "sensor_msgs/Image",
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
        "uint32 step\nuint8[] data\n"},
    Definition{"sensor_msgs/CompressedImage",
               "std_msgs/Header header\nstring format\nuint8[] data\n"},
    Definition{"sensor_msgs/RegionOfInterest",
               "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"},
    Definition{"sensor_msgs/CameraInfo",
               "std_msgs/Header header\nuint32 height\nuint32 width\nstring "
               "distortion_model\nfloat64[] d\n"
               "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n"
               "sensor_msgs/RegionOfInterest roi\n"},
    Definition{"sensor_msgs/PointField",
               "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\n"
               "uint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\n"
               "uint8 datatype\nuint32 count\n"},
    Definition{"sensor_msgs/PointCloud2",
               "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] "
               "fields\nbool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\n"
               "bool is_dense\n"},
    Definition{"diagnostic_msgs/KeyValue", "string key\nstring value\n"},
    Definition{"diagnostic_msgs/DiagnosticStatus",
               "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring "
               "name\nstring message\n"
               "string hardware_id\ndiagnostic_msgs/KeyValue[] values\n"},
    Definition{"diagnostic_msgs/DiagnosticArray",
               "std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status\n"},
    Definition{
        "kestrel_msgs/VehicleStatus",
        "uint8 LINK_DOWN=0\nuint8 LINK_CONNECTING=1\nuint8 LINK_UP=2\nuint8 LINK_LOST=3\n"
        "uint8 AUTHORITY_UNKNOWN=0\nuint8 AUTHORITY_RELEASED=1\nuint8 AUTHORITY_REQUESTING=2\n"
        "uint8 AUTHORITY_OBTAINED=3\nuint8 AUTHORITY_REFUSED=4\nuint8 AUTHORITY_LOST=5\n"
        "uint8 FLIGHT_STATUS_UNKNOWN=0\nuint8 FLIGHT_STATUS_STANDBY=1\nuint8 "
        "FLIGHT_STATUS_TAKING_OFF=2\n"
        "uint8 FLIGHT_STATUS_IN_AIR=3\nuint8 FLIGHT_STATUS_LANDING=4\nuint8 "
        "FLIGHT_STATUS_FINISHED_LANDING=5\n"
        "uint8 CONTROL_DEVICE_REMOTE=0\nuint8 CONTROL_DEVICE_MOBILE=1\nuint8 "
        "CONTROL_DEVICE_ONBOARD=2\n"
        "uint8 CONTROL_DEVICE_UNKNOWN=255\n"
        "uint8 MODE_SWITCH_UNKNOWN=0\nuint8 MODE_SWITCH_F=1\nuint8 MODE_SWITCH_A=2\nuint8 "
        "MODE_SWITCH_P=3\n"
        "std_msgs/Header header\nstring vehicle\nuint8 link_state\nuint8 authority_state\n"
        "string driver_state\nuint8 flight_status\nfloat32 battery_pct\nuint8 control_device\n"
        "uint8 control_mode\nuint8 mode_switch\nfloat32 broadcast_rate_hz\nfloat32 "
        "setpoint_rate_hz\n"
        "string estimator_state\nstring controller_state\nstring firmware_version\nstring "
        "last_error\n"
        "int64 uptime_ns\n"
        "string odometry_source\nint64 odometry_age_ns\ngeometry_msgs/Point position_w_m\n"
        "geometry_msgs/Vector3 external_force_w_n\nfloat32 latency_p50_ms\nfloat32 "
        "latency_p99_ms\n"
        "uint32 latency_samples\nfloat32 nmpc_solve_p99_ms\n"
        "float32 image_latency_p50_ms\nfloat32 image_latency_p99_ms\n"
        "uint32 image_latency_samples\n"
        "string failsafe_state\nstring failsafe_reason\nstring prearm\n"
        "float32 image_arrival_latency_p50_ms\nfloat32 image_arrival_latency_p99_ms\n"
        "string prearm_categories\n"},
    Definition{
        "kestrel_msgs/LinkHealth",
        "std_msgs/Header header\nstring vehicle\nstring port\nfloat32 broadcast_rate_hz\n"
        "float32 setpoint_rate_hz\nuint64 frames_ok\nuint64 frames_sent\nuint64 crc16_errors\n"
        "uint64 crc32_errors\nuint64 bytes_discarded\nuint64 sequence_gaps\nuint64 "
        "retransmissions\n"
        "uint64 ack_timeouts\nint64 last_frame_age_ns\n"},
    Definition{
        "kestrel_msgs/AutopilotState",
        "uint32 HAS_TIME=1\nuint32 HAS_ATTITUDE=2\nuint32 HAS_ACCELERATION=4\nuint32 "
        "HAS_VELOCITY=8\n"
        "uint32 HAS_ANGULAR_RATE=16\nuint32 HAS_POSITION=32\nuint32 HAS_MAGNETOMETER=64\n"
        "uint32 HAS_RC=128\nuint32 HAS_GIMBAL=256\nuint32 HAS_FLIGHT_STATUS=512\n"
        "uint32 HAS_BATTERY=1024\nuint32 HAS_CONTROL_INFO=2048\n"
        "std_msgs/Header header\nuint32 presence\nuint16 broadcast_seq\nuint32 time_ticks\n"
        "uint32 time_ns\nuint8 time_sync_flag\ngeometry_msgs/Quaternion q_ned_frd\n"
        "geometry_msgs/Vector3 acceleration\ngeometry_msgs/Vector3 v_ned_mps\nuint8 "
        "velocity_health\n"
        "geometry_msgs/Vector3 w_frd_radps\nfloat64 latitude_rad\nfloat64 longitude_rad\n"
        "float32 altitude_m\nfloat32 height_m\nuint8 position_health\nint16[3] magnetometer\n"
        "int16 rc_roll\nint16 rc_pitch\nint16 rc_yaw\nint16 rc_throttle\nint16 rc_mode\nint16 "
        "rc_gear\n"
        "geometry_msgs/Vector3 gimbal_rpy_deg\nuint8 gimbal_flags\nuint8 flight_status\n"
        "uint8 battery_pct\nuint8 control_mode\nuint8 control_device\n"},
    Definition{
        "kestrel_msgs/Command",
        "uint8 KIND_NONE=0\nuint8 KIND_TAKEOFF=1\nuint8 KIND_LAND=2\nuint8 KIND_HOLD=3\nuint8 "
        "KIND_GOTO=4\n"
        "uint8 KIND_RELEASE=5\nuint8 KIND_OBTAIN=6\nuint8 KIND_GO_HOME=7\nuint8 KIND_ABORT=8\n"
        "std_msgs/Header header\nuint64 request_id\nstring source\nstring vehicle\nuint8 kind\n"
        "string kind_name\nfloat64 target_height_m\ngeometry_msgs/Point position_w_m\n"
        "float64 yaw_w_rad\nfloat64[] params\nkestrel_msgs/CommandAuth auth\n"},
    Definition{
        "kestrel_msgs/CommandAuth",
        "uint8 VERSION_UNSIGNED=0\nuint8 VERSION_ED25519_V1=1\n"
        "uint8 version\nuint8[8] key_id\nuint64 sequence_number\nint64 stamp_ns\nuint8[64] signature\n"},
    Definition{
        "kestrel_msgs/ViSensorStatus",
        "std_msgs/Header header\nstring vehicle\nstring source\nbool connected\n"
        "float32 image_rate_hz\nfloat32 gyro_rate_hz\nfloat32 accel_rate_hz\nfloat32 imu_rate_hz\n"
        "uint64 images_received\nuint64 syncs_received\nuint64 images_matched\n"
        "uint64 images_unmatched\nuint64 syncs_unmatched\nuint64 images_late\n"
        "uint64 image_seq_gaps\nuint64 gyro_received\nuint64 accel_received\n"
        "uint64 imu_delivered\nuint64 gyro_dropped\nuint64 out_of_order\n"
        "uint64 queue_dropped_images\nuint64 queue_dropped_imu\nbool clock_valid\n"
        "int64 clock_offset_ns\nfloat64 clock_drift_ppm\n"},
    Definition{
        "kestrel_msgs/EstimatorHealth",
        "std_msgs/Header header\nstring vehicle\nstring state\nbool vio_initialised\n"
        "bool fusion_initialised\nuint64 frames\nuint32 active_features\n"
        "uint32 tracked_features\nuint32 outlier_features\nuint32 lost_features\n"
        "bool vio_static\nfloat32 mean_patch_error\nfloat32 frame_cpu_p50_ms\n"
        "float32 frame_cpu_p99_ms\nuint64 poses_applied\nuint64 poses_rejected\n"
        "float32 last_nis\nfloat32 recent_nis\nfloat32 pose_delay_ms\n"
        "float32 truth_position_error_m\nfloat32 truth_position_rms_m\n"
        "float32 truth_yaw_error_deg\nuint32 gated_features\nfloat32 vio_mean_gate_nis\n"
        "float32 vio_max_gate_nis\n"},
    Definition{
        "kestrel_msgs/MissionProgress",
        "uint8 STATE_NONE=0\nuint8 STATE_READY=1\nuint8 STATE_TAKING_OFF=2\nuint8 STATE_RUNNING=3\n"
        "uint8 STATE_PAUSED=4\nuint8 STATE_LANDING=5\nuint8 STATE_DONE=6\nuint8 STATE_ABORTED=7\n"
        "uint8 STATE_FAILED=8\n"
        "std_msgs/Header header\nstring vehicle\nuint32 version\nstring name\nuint8 state\n"
        "int32 waypoint_index\nint32 waypoint_count\nfloat32 fraction\nfloat32 distance_to_go_m\n"
        "float32 elapsed_s\nfloat32 duration_s\nstring reason\n"},
    Definition{
        "kestrel_msgs/CommandAck",
        "uint8 STATE_NONE=0\nuint8 STATE_ACCEPTED=1\nuint8 STATE_REJECTED=2\nuint8 STATE_DONE=3\n"
        "uint8 STATE_FAILED=4\n"
        "std_msgs/Header header\nuint64 request_id\nstring source\nuint8 kind\nuint8 state\nstring "
        "reason\n"},
    Definition{
        "kestrel_msgs/MissionChunk",
        "std_msgs/Header header\nstring vehicle\nstring source\nuint64 upload_id\nuint32 version\n"
        "string name\nuint32 chunk_index\nuint32 chunk_count\nuint32 total_size\n"
        "uint32 total_crc32\nuint32 chunk_crc32\nuint8[] data\nkestrel_msgs/CommandAuth auth\n"},
    Definition{
        "kestrel_msgs/N1Setpoint",
        "uint8 SOURCE_CONTROLLER=1\nuint8 SOURCE_CALIBRATION=2\n"
        "std_msgs/Header header\nuint8 flag\nuint8 source\nstring activity\nfloat64 roll_deg\n"
        "float64 pitch_deg\nfloat64 thrust_pct\nfloat64 yaw_rate_degps\nfloat64 desired_roll_deg\n"
        "float64 desired_pitch_deg\nfloat64 desired_thrust_pct\nfloat64 desired_yaw_rate_degps\n"},
};

// "pkg/msg/Name" or "pkg/Name" -> "pkg/Name".
std::string short_name(std::string_view ros_type) {
  constexpr std::string_view kMsg = "/msg/";
  const std::size_t pos = ros_type.find(kMsg);
  if (pos == std::string_view::npos) return std::string(ros_type);
  std::string out(ros_type.substr(0, pos));
  out.push_back('/');
  out.append(ros_type.substr(pos + kMsg.size()));
  return out;
}

const Definition* find(std::string_view short_type) {
  for (const Definition& d : kDefinitions) {
    if (d.name == short_type) return &d;
  }
  return nullptr;
}

const Definition& lookup(std::string_view ros_type) {
  const Definition* d = find(short_name(ros_type));
  if (d == nullptr) {
    throw std::invalid_argument("ros2_msg_definition: unknown message type '" +
                                std::string(ros_type) +
                                "' (expected e.g. 'nav_msgs/msg/Odometry', one of common/msgs)");
  }
  return *d;
}

// Field types of a definition that name other messages ("pkg/Name", array suffix removed).
std::vector<std::string> nested_types(std::string_view text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    std::string_view type = line.substr(0, line.find(' '));
    type = type.substr(0, type.find('['));
    if (type.find('/') != std::string_view::npos) out.emplace_back(type);
  }
  return out;
}

void append_dependencies(const Definition& def, std::vector<std::string>& seen, std::string& out) {
  for (const std::string& dep : nested_types(def.text)) {
    bool already = false;
    for (const std::string& s : seen) already = already || s == dep;
    if (already) continue;
    seen.push_back(dep);
    const Definition& nested = lookup(dep);
    out.append(80, '=');
    out.append("\nMSG: ");
    out.append(nested.name);
    out.push_back('\n');
    out.append(nested.text);
    append_dependencies(nested, seen, out);
  }
}

}  // namespace

std::string ros2_msg_definition(std::string_view ros_type) {
  const Definition& def = lookup(ros_type);
  std::string out(def.text);
  std::vector<std::string> seen{std::string(def.name)};
  append_dependencies(def, seen, out);
  return out;
}

std::string_view ros2_msg_own_definition(std::string_view ros_type) {
  return lookup(ros_type).text;
}

std::vector<std::string> ros2_msg_types() {
  std::vector<std::string> out;
  for (const Definition& d : kDefinitions) {
    const std::size_t slash = d.name.find('/');
    out.push_back(std::string(d.name.substr(0, slash)) + "/msg/" +
                  std::string(d.name.substr(slash + 1)));
  }
  return out;
}

}  // namespace kestrel::msgs
