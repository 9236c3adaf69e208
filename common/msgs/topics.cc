#include "common/msgs/topics.h"

#include <array>

namespace kestrel::msgs {
namespace {

using enum QosProfile;

constexpr std::array kTopics = {
    TopicInfo{topics::kStatus, "kestrel_msgs/msg/VehicleStatus",
              "kestrel_msgs::msg::dds_::VehicleStatus_", kLatched, "kestreld"},
    TopicInfo{topics::kLink, "kestrel_msgs/msg/LinkHealth", "kestrel_msgs::msg::dds_::LinkHealth_",
              kLatched, "kestreld"},
    TopicInfo{topics::kAutopilotState, "kestrel_msgs/msg/AutopilotState",
              "kestrel_msgs::msg::dds_::AutopilotState_", kSensorData, "kestreld"},
    TopicInfo{topics::kCommand, "kestrel_msgs/msg/Command", "kestrel_msgs::msg::dds_::Command_",
              kDefault, "kestrel"},
    TopicInfo{topics::kCommandAck, "kestrel_msgs/msg/CommandAck",
              "kestrel_msgs::msg::dds_::CommandAck_", kDefault, "kestreld"},
    TopicInfo{topics::kViSensorStatus, "kestrel_msgs/msg/ViSensorStatus",
              "kestrel_msgs::msg::dds_::ViSensorStatus_", kLatched, "kestreld"},
    TopicInfo{topics::kAutopilotImu, "sensor_msgs/msg/Imu", "sensor_msgs::msg::dds_::Imu_",
              kSensorData, "kestreld"},
    TopicInfo{topics::kBattery, "sensor_msgs/msg/BatteryState",
              "sensor_msgs::msg::dds_::BatteryState_", kDefault, "kestreld"},
    TopicInfo{topics::kOdometry, "nav_msgs/msg/Odometry", "nav_msgs::msg::dds_::Odometry_",
              kSensorData, "kestreld"},
    TopicInfo{topics::kPose, "geometry_msgs/msg/PoseStamped",
              "geometry_msgs::msg::dds_::PoseStamped_", kSensorData, "kestreld"},
    TopicInfo{topics::kPath, "nav_msgs/msg/Path", "nav_msgs::msg::dds_::Path_", kDefault,
              "kestreld"},
    TopicInfo{topics::kGoalPose, "geometry_msgs/msg/PoseStamped",
              "geometry_msgs::msg::dds_::PoseStamped_", kDefault, "kestrel / rviz2"},
    TopicInfo{topics::kDiagnostics, "diagnostic_msgs/msg/DiagnosticArray",
              "diagnostic_msgs::msg::dds_::DiagnosticArray_", kDefault, "kestreld"},
    TopicInfo{topics::kCameraImage, "sensor_msgs/msg/Image", "sensor_msgs::msg::dds_::Image_",
              kSensorData, "kestreld"},
    TopicInfo{topics::kCameraImageCompressed, "sensor_msgs/msg/CompressedImage",
              "sensor_msgs::msg::dds_::CompressedImage_", kSensorData, "kestreld"},
    TopicInfo{topics::kExternalWrench, "geometry_msgs/msg/WrenchStamped",
              "geometry_msgs::msg::dds_::WrenchStamped_", kDefault, "kestreld"},
    TopicInfo{topics::kControlReference, "nav_msgs/msg/Odometry", "nav_msgs::msg::dds_::Odometry_",
              kDefault, "kestreld"},
    TopicInfo{topics::kVioOdometry, "nav_msgs/msg/Odometry", "nav_msgs::msg::dds_::Odometry_",
              kSensorData, "kestreld"},
    TopicInfo{topics::kVioLandmarks, "sensor_msgs/msg/PointCloud2",
              "sensor_msgs::msg::dds_::PointCloud2_", kSensorData, "kestreld"},
    TopicInfo{topics::kEstimatorHealth, "kestrel_msgs/msg/EstimatorHealth",
              "kestrel_msgs::msg::dds_::EstimatorHealth_", kLatched, "kestreld"},
    TopicInfo{topics::kGroundTruth, "nav_msgs/msg/Odometry", "nav_msgs::msg::dds_::Odometry_",
              kSensorData, "kestreld"},
    TopicInfo{topics::kMissionUpload, "kestrel_msgs/msg/MissionChunk",
              "kestrel_msgs::msg::dds_::MissionChunk_", kDefault, "kestrel"},
    TopicInfo{topics::kMissionProgress, "kestrel_msgs/msg/MissionProgress",
              "kestrel_msgs::msg::dds_::MissionProgress_", kLatched, "kestreld"},
    TopicInfo{topics::kConfig, "std_msgs/msg/String", "std_msgs::msg::dds_::String_", kLatched,
              "kestreld"},
    TopicInfo{topics::kSimGroundTruth, "nav_msgs/msg/Odometry", "nav_msgs::msg::dds_::Odometry_",
              kDefault, "kestreld --publish-sim-truth"},
    TopicInfo{topics::kSimAirForce, "geometry_msgs/msg/WrenchStamped",
              "geometry_msgs::msg::dds_::WrenchStamped_", kDefault, "kestreld --publish-sim-truth"},
    TopicInfo{topics::kN1Setpoint, "kestrel_msgs/msg/N1Setpoint",
              "kestrel_msgs::msg::dds_::N1Setpoint_", kSensorData, "kestreld"},
};

}  // namespace

std::span<const TopicInfo> all_topics() { return kTopics; }

const TopicInfo* find_topic(std::string_view suffix) {
  for (const TopicInfo& t : kTopics) {
    if (t.suffix == suffix) return &t;
  }
  return nullptr;
}

std::string ros_to_dds_type(std::string_view ros_type) {
  const std::size_t first = ros_type.find('/');
  if (first == std::string_view::npos || first == 0) return {};
  const std::size_t second = ros_type.find('/', first + 1);
  if (second == std::string_view::npos || second == first + 1 || second + 1 >= ros_type.size())
    return {};
  if (ros_type.find('/', second + 1) != std::string_view::npos) return {};
  std::string out;
  out.append(ros_type.substr(0, first));
  out.append("::");
  out.append(ros_type.substr(first + 1, second - first - 1));
  out.append("::dds_::");
  out.append(ros_type.substr(second + 1));
  out.push_back('_');
  return out;
}

std::string dds_to_ros_type(std::string_view dds_type) {
  // pkg::sub::dds_::Name_
  const std::size_t a = dds_type.find("::");
  if (a == std::string_view::npos || a == 0) return {};
  const std::size_t b = dds_type.find("::", a + 2);
  if (b == std::string_view::npos || b == a + 2) return {};
  constexpr std::string_view kMid = "::dds_::";
  if (dds_type.substr(b, kMid.size()) != kMid) return {};
  std::string_view name = dds_type.substr(b + kMid.size());
  if (name.size() < 2 || name.back() != '_' || name.find(':') != std::string_view::npos) return {};
  name.remove_suffix(1);
  std::string out;
  out.append(dds_type.substr(0, a));
  out.push_back('/');
  out.append(dds_type.substr(a + 2, b - a - 2));
  out.push_back('/');
  out.append(name);
  return out;
}

}  // namespace kestrel::msgs
