// Interoperability: Foxglove's own decoders (@foxglove/rosmsg + @foxglove/rosmsg2-serialization,
// the code Foxglove uses for MCAP "ros2msg"/"cdr" channels) read the CDR bytes of our types using
// only the .msg texts of kestrel::msgs::ros2_msg_definition, and find the values we wrote.
// Needs node and npm; the packages are installed into the build folder on first run (npm ci from
// tests/dds/foxglove/package-lock.json). Skips, saying why, when node/npm are missing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/dds/raw.h"
#include "common/dds/sample.h"
#include "common/msgs/ros2_msg_definitions.h"
#include "common/msgs/types.h"

namespace {

namespace fs = std::filesystem;
namespace dds = kestrel::dds;
namespace msgs = kestrel::msgs;
using nlohmann::json;

struct Result {
  int code = -1;
  std::string output;
};

Result sh(const std::string& cmd) {
  Result r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string hex(const std::vector<std::uint8_t>& bytes) {
  static const char* k = "0123456789abcdef";
  std::string s;
  for (std::uint8_t b : bytes) {
    s.push_back(k[b >> 4]);
    s.push_back(k[b & 15]);
  }
  return s;
}

template <class... T>
std::vector<std::pair<std::string, const dds_topic_descriptor_t*>> type_list() {
  return {{msgs::ros_type_name<T>(), msgs::descriptor<T>()}...};
}

std::vector<std::pair<std::string, const dds_topic_descriptor_t*>> all_types() {
  return type_list<msgs::Time, msgs::Duration, msgs::Header, msgs::String, msgs::Vector3,
                   msgs::Point, msgs::Quaternion, msgs::Pose, msgs::PoseStamped, msgs::PointStamped,
                   msgs::Vector3Stamped, msgs::Twist, msgs::TwistStamped, msgs::Accel,
                   msgs::PoseWithCovariance, msgs::PoseWithCovarianceStamped,
                   msgs::TwistWithCovariance, msgs::Wrench, msgs::WrenchStamped, msgs::Transform,
                   msgs::TransformStamped, msgs::Odometry, msgs::Path, msgs::Imu,
                   msgs::BatteryState, msgs::Image, msgs::CompressedImage, msgs::RegionOfInterest,
                   msgs::CameraInfo, msgs::PointField, msgs::PointCloud2, msgs::KeyValue, msgs::DiagnosticStatus, msgs::DiagnosticArray,
                   msgs::VehicleStatus, msgs::LinkHealth, msgs::AutopilotState, msgs::Command,
                   msgs::CommandAck, msgs::ViSensorStatus, msgs::EstimatorHealth,
                   msgs::CommandAuth, msgs::MissionChunk, msgs::MissionProgress,
                   msgs::N1Setpoint>();
}

class Foxglove : public ::testing::Test {
 protected:
  void SetUp() override {
    if (sh("command -v node").code != 0 || sh("command -v npm").code != 0) {
      GTEST_SKIP() << "node or npm not found on PATH: cannot run Foxglove's decoders";
    }
    const fs::path src = fs::path(KESTREL_SOURCE_DIR) / "tests" / "dds" / "foxglove";
    work_ = KESTREL_DDS_FOXGLOVE_WORK_DIR;
    fs::create_directories(work_);
    for (const char* f : {"package.json", "package-lock.json", "decode_cdr.mjs"}) {
      fs::copy_file(src / f, work_ / f, fs::copy_options::overwrite_existing);
    }
    const fs::path stamp = work_ / "node_modules" / ".kestrel-package-lock.json";
    if (!(fs::exists(work_ / "node_modules" / "@foxglove" / "rosmsg2-serialization" /
                     "package.json") &&
          fs::exists(stamp) && slurp(stamp) == slurp(work_ / "package-lock.json"))) {
      const Result r = sh("cd " + quoted(work_) + " && npm ci --no-audit --no-fund");
      if (r.code != 0) GTEST_SKIP() << "npm ci failed in " << work_ << ":\n" << r.output;
      fs::copy_file(work_ / "package-lock.json", stamp, fs::copy_options::overwrite_existing);
    }
  }

  // Decodes each (type, bytes) with Foxglove's reader; returns the messages by type.
  std::map<std::string, json> decode(
      const std::vector<std::pair<std::string, std::vector<std::uint8_t>>>& samples) {
    json input = json::array();
    for (const auto& [type, cdr] : samples) {
      input.push_back(
          {{"type", type}, {"definition", msgs::ros2_msg_definition(type)}, {"cdr_hex", hex(cdr)}});
    }
    const fs::path in = work_ / "input.json";
    std::ofstream(in) << input.dump();
    const Result r = sh("node " + quoted(work_ / "decode_cdr.mjs") + " " + quoted(in));
    EXPECT_EQ(r.code, 0) << r.output;
    std::map<std::string, json> out;
    std::istringstream lines(r.output);
    for (std::string line; std::getline(lines, line);) {
      if (line.empty()) continue;
      json j = json::parse(line);
      EXPECT_FALSE(j.contains("error")) << j.dump();
      out[j["type"].get<std::string>()] = j.value("message", json());
    }
    return out;
  }

  fs::path work_;
};

TEST_F(Foxglove, DecodesEveryTypeFromOurDefinitions) {
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> samples;

  dds::Sample<msgs::Odometry> odom;
  odom->header.stamp = {12, 345};
  dds::set_string(odom->header.frame_id, "odom");
  dds::set_string(odom->child_frame_id, "base_link");
  odom->pose.pose.position.z = 1.5;
  odom->pose.pose.orientation.w = 1.0;
  odom->pose.covariance[35] = 0.25;
  odom->twist.twist.angular.z = -0.5;
  samples.emplace_back("nav_msgs/msg/Odometry", dds::serialize(*odom));

  dds::Sample<msgs::Path> path;
  auto poses = dds::alloc_sequence(path->poses, 2);
  poses[1].pose.position.y = -2.0;
  dds::set_string(poses[1].header.frame_id, "world");
  samples.emplace_back("nav_msgs/msg/Path", dds::serialize(*path));

  dds::Sample<msgs::BatteryState> bat;
  bat->percentage = 0.5f;
  bat->present = true;
  const float cells[] = {4.0f, 3.5f};
  dds::assign_sequence(bat->cell_voltage, std::span<const float>(cells));
  dds::set_string(bat->serial_number, "SN1");
  samples.emplace_back("sensor_msgs/msg/BatteryState", dds::serialize(*bat));

  dds::Sample<msgs::CameraInfo> cam;
  cam->width = 640;
  dds::set_string(cam->distortion_model, "equidistant");
  const double d[] = {-0.00188837, 0.00666532, -0.00225766, -0.000250205};
  dds::assign_sequence(cam->d, std::span<const double>(d));
  cam->k[0] = 276.766;
  cam->roi.do_rectify = true;
  samples.emplace_back("sensor_msgs/msg/CameraInfo", dds::serialize(*cam));

  dds::Sample<msgs::DiagnosticArray> diag;
  auto st = dds::alloc_sequence(diag->status, 1);
  st[0].level = 1;
  dds::set_string(st[0].name, "n1");
  auto kv = dds::alloc_sequence(st[0].values, 1);
  dds::set_string(kv[0].key, "crc16_errors");
  dds::set_string(kv[0].value, "3");
  samples.emplace_back("diagnostic_msgs/msg/DiagnosticArray", dds::serialize(*diag));

  dds::Sample<msgs::VehicleStatus> vs;
  dds::set_string(vs->vehicle, "m100");
  vs->link_state = 2;
  vs->authority_state = 3;
  vs->battery_pct = 87.5f;
  vs->broadcast_rate_hz = 50.0f;
  dds::set_string(vs->last_error, "none");
  vs->uptime_ns = 9'000'000'001;
  samples.emplace_back("kestrel_msgs/msg/VehicleStatus", dds::serialize(*vs));

  msgs::LinkHealth link{};
  link.frames_ok = 123456789012ull;
  link.last_frame_age_ns = -1;
  samples.emplace_back("kestrel_msgs/msg/LinkHealth", dds::serialize(link));

  dds::Sample<msgs::AutopilotState> ap;
  ap->broadcast_seq = 65535;
  ap->q_ned_frd.w = 1.0;
  ap->height_m = 1.25f;
  ap->magnetometer[1] = -7;
  ap->rc_mode = 8000;
  ap->control_device = 2;
  samples.emplace_back("kestrel_msgs/msg/AutopilotState", dds::serialize(*ap));

  dds::Sample<msgs::Command> cmd;
  cmd->request_id = 18446744073709551615ull;
  dds::set_string(cmd->kind_name, "takeoff");
  cmd->kind = 1;
  cmd->target_height_m = 1.2;
  const double params[] = {7.0};
  dds::assign_sequence(cmd->params, std::span<const double>(params));
  samples.emplace_back("kestrel_msgs/msg/Command", dds::serialize(*cmd));

  dds::Sample<msgs::CommandAck> ack;
  ack->request_id = 5;
  ack->state = 3;
  dds::set_string(ack->reason, "landed");
  samples.emplace_back("kestrel_msgs/msg/CommandAck", dds::serialize(*ack));

  // Every other type of the table, zeroed (null strings, empty sequences): must decode too.
  for (const auto& [type, desc] : all_types()) {
    bool have = false;
    for (const auto& sample : samples) have = have || sample.first == type;
    if (have) continue;
    std::vector<std::uint8_t> zero(desc->m_size, 0);
    samples.emplace_back(type, dds::serialize(zero.data(), desc));
  }
  ASSERT_EQ(samples.size(), msgs::ros2_msg_types().size());

  auto m = decode(samples);
  ASSERT_EQ(m.size(), samples.size());
  EXPECT_EQ(m["nav_msgs/msg/Odometry"]["header"]["stamp"]["sec"], 12);
  EXPECT_EQ(m["nav_msgs/msg/Odometry"]["header"]["stamp"]["nanosec"], 345);
  EXPECT_EQ(m["nav_msgs/msg/Odometry"]["child_frame_id"], "base_link");
  EXPECT_EQ(m["nav_msgs/msg/Odometry"]["pose"]["pose"]["position"]["z"], 1.5);
  EXPECT_EQ(m["nav_msgs/msg/Odometry"]["pose"]["covariance"][35], 0.25);
  EXPECT_EQ(m["nav_msgs/msg/Odometry"]["twist"]["twist"]["angular"]["z"], -0.5);
  EXPECT_EQ(m["nav_msgs/msg/Path"]["poses"].size(), 2u);
  EXPECT_EQ(m["nav_msgs/msg/Path"]["poses"][1]["pose"]["position"]["y"], -2.0);
  EXPECT_EQ(m["nav_msgs/msg/Path"]["poses"][1]["header"]["frame_id"], "world");
  EXPECT_EQ(m["sensor_msgs/msg/BatteryState"]["percentage"], 0.5);
  EXPECT_EQ(m["sensor_msgs/msg/BatteryState"]["present"], true);
  EXPECT_EQ(m["sensor_msgs/msg/BatteryState"]["cell_voltage"][1], 3.5);
  EXPECT_EQ(m["sensor_msgs/msg/BatteryState"]["serial_number"], "SN1");
  EXPECT_EQ(m["sensor_msgs/msg/CameraInfo"]["width"], 640);
  EXPECT_EQ(m["sensor_msgs/msg/CameraInfo"]["distortion_model"], "equidistant");
  EXPECT_EQ(m["sensor_msgs/msg/CameraInfo"]["d"][3], -0.000250205);
  EXPECT_EQ(m["sensor_msgs/msg/CameraInfo"]["k"][0], 276.766);
  EXPECT_EQ(m["sensor_msgs/msg/CameraInfo"]["roi"]["do_rectify"], true);
  EXPECT_EQ(m["diagnostic_msgs/msg/DiagnosticArray"]["status"][0]["level"], 1);
  EXPECT_EQ(m["diagnostic_msgs/msg/DiagnosticArray"]["status"][0]["values"][0]["value"], "3");
  EXPECT_EQ(m["kestrel_msgs/msg/VehicleStatus"]["vehicle"], "m100");
  EXPECT_EQ(m["kestrel_msgs/msg/VehicleStatus"]["authority_state"], 3);
  EXPECT_EQ(m["kestrel_msgs/msg/VehicleStatus"]["battery_pct"], 87.5);
  EXPECT_EQ(m["kestrel_msgs/msg/VehicleStatus"]["last_error"], "none");
  EXPECT_EQ(m["kestrel_msgs/msg/VehicleStatus"]["uptime_ns"], "9000000001");
  EXPECT_EQ(m["kestrel_msgs/msg/LinkHealth"]["frames_ok"], "123456789012");
  EXPECT_EQ(m["kestrel_msgs/msg/LinkHealth"]["last_frame_age_ns"], "-1");
  EXPECT_EQ(m["kestrel_msgs/msg/AutopilotState"]["broadcast_seq"], 65535);
  EXPECT_EQ(m["kestrel_msgs/msg/AutopilotState"]["height_m"], 1.25);
  EXPECT_EQ(m["kestrel_msgs/msg/AutopilotState"]["magnetometer"][1], -7);
  EXPECT_EQ(m["kestrel_msgs/msg/AutopilotState"]["rc_mode"], 8000);
  EXPECT_EQ(m["kestrel_msgs/msg/AutopilotState"]["control_device"], 2);
  EXPECT_EQ(m["kestrel_msgs/msg/Command"]["request_id"], "18446744073709551615");
  EXPECT_EQ(m["kestrel_msgs/msg/Command"]["kind_name"], "takeoff");
  EXPECT_EQ(m["kestrel_msgs/msg/Command"]["target_height_m"], 1.2);
  EXPECT_EQ(m["kestrel_msgs/msg/Command"]["params"][0], 7.0);
  EXPECT_EQ(m["kestrel_msgs/msg/CommandAck"]["state"], 3);
  EXPECT_EQ(m["kestrel_msgs/msg/CommandAck"]["reason"], "landed");
}

}  // namespace
