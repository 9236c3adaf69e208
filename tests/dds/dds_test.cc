// Tests of common/msgs and common/dds on real Cyclone DDS over loopback (CYCLONEDDS_URI is set to
// config/cyclonedds-loopback.xml by ctest, or by the Participant when run by hand).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/dds/discovery.h"
#include "common/dds/error.h"
#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/dds/raw.h"
#include "common/dds/reader.h"
#include "common/dds/sample.h"
#include "common/dds/writer.h"
#include "common/msgs/ros2_msg_definitions.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"

extern char** environ;

namespace {

namespace dds = kestrel::dds;
namespace msgs = kestrel::msgs;

constexpr std::int64_t kWaitNs = 5'000'000'000;  // generous bound for discovery on a loaded machine

// ---------------------------------------------------------------------------------------------
// Names

TEST(TopicNames, ComposesVehicleNamespace) {
  EXPECT_EQ(dds::topic_name("m100", "odometry"), "rt/m100/odometry");
  EXPECT_EQ(dds::topic_name("m100", msgs::topics::kStatus), "rt/m100/kestrel/status");
  EXPECT_EQ(dds::topic_name("uav_2", "camera/image/compressed"),
            "rt/uav_2/camera/image/compressed");
}

TEST(TopicNames, RejectsInvalidNamesWithReason) {
  struct Case {
    std::string vehicle, suffix, expect;
  };
  const std::vector<Case> cases = {
      {"", "odometry", "vehicle name is empty"},
      {"m 100", "odometry", "' ' (space) at position 1"},
      {"1m", "odometry", "must not start with a digit"},
      {"m__1", "odometry", "repeated '_'"},
      {"m/1", "odometry", "not allowed in a single name token"},
      {"m100", "", "topic name is empty"},
      {"m100", "/odometry", "must not start with '/'"},
      {"m100", "odometry/", "must not end with '/'"},
      {"m100", "a//b", "repeated '/'"},
      {"m100", "a/9b", "must not start with a digit at position 2"},
      {"m100", "odo-metry", "character '-' at position 3"},
      {"m100", std::string(300, 'a'), "more than the 255 allowed"},
  };
  for (const Case& c : cases) {
    try {
      dds::topic_name(c.vehicle, c.suffix);
      ADD_FAILURE() << "accepted '" << c.vehicle << "', '" << c.suffix << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos)
          << e.what() << " (expected: " << c.expect << ")";
    }
  }
}

TEST(TopicNames, ParsesBack) {
  auto p = dds::parse_topic_name("rt/m100/kestrel/status");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->vehicle, "m100");
  EXPECT_EQ(p->suffix, "kestrel/status");
  EXPECT_FALSE(dds::parse_topic_name("rq/m100/x"));
  EXPECT_FALSE(dds::parse_topic_name("rt/m100"));
  EXPECT_FALSE(dds::parse_topic_name("DCPSPublication"));
}

// ---------------------------------------------------------------------------------------------
// Type names and the topic table

template <class... T>
std::vector<std::pair<std::string, const dds_topic_descriptor_t*>> type_list() {
  return {{msgs::ros_type_name<T>(), msgs::descriptor<T>()}...};
}

const auto kAllTypes =
    type_list<msgs::Time, msgs::Duration, msgs::Header, msgs::String, msgs::Vector3, msgs::Point,
              msgs::Quaternion, msgs::Pose, msgs::PoseStamped, msgs::PointStamped,
              msgs::Vector3Stamped, msgs::Twist, msgs::TwistStamped, msgs::Accel,
              msgs::PoseWithCovariance, msgs::PoseWithCovarianceStamped, msgs::TwistWithCovariance,
              msgs::Wrench, msgs::WrenchStamped, msgs::Transform, msgs::TransformStamped,
              msgs::Odometry, msgs::Path, msgs::Imu, msgs::BatteryState, msgs::Image,
              msgs::CompressedImage, msgs::RegionOfInterest, msgs::CameraInfo, msgs::PointField,
              msgs::PointCloud2, msgs::KeyValue,
              msgs::DiagnosticStatus, msgs::DiagnosticArray, msgs::VehicleStatus, msgs::LinkHealth,
              msgs::AutopilotState, msgs::CommandAuth, msgs::Command, msgs::CommandAck,
              msgs::ViSensorStatus, msgs::EstimatorHealth, msgs::MissionChunk,
              msgs::MissionProgress, msgs::N1Setpoint>();

TEST(TypeNames, FollowRmwCycloneddsRule) {
  EXPECT_EQ(msgs::ros_to_dds_type("nav_msgs/msg/Odometry"), "nav_msgs::msg::dds_::Odometry_");
  EXPECT_EQ(msgs::dds_to_ros_type("nav_msgs::msg::dds_::Odometry_"), "nav_msgs/msg/Odometry");
  EXPECT_EQ(msgs::ros_to_dds_type("nav_msgs/Odometry"), "");
  EXPECT_EQ(msgs::dds_to_ros_type("nav_msgs::msg::Odometry"), "");
  for (const auto& [ros, desc] : kAllTypes) {
    EXPECT_EQ(std::string(desc->m_typename), msgs::ros_to_dds_type(ros)) << ros;
    EXPECT_EQ(desc->m_nkeys, 0u) << ros << " must be keyless like rmw_cyclonedds types";
  }
}

TEST(TopicTable, EveryTopicHasAKnownTypeAndDefinition) {
  for (const msgs::TopicInfo& t : msgs::all_topics()) {
    EXPECT_EQ(msgs::ros_to_dds_type(t.ros_type), t.dds_type) << t.suffix;
    EXPECT_FALSE(dds::topic_suffix_error(t.suffix)) << t.suffix;
    EXPECT_NO_THROW(msgs::ros2_msg_definition(t.ros_type)) << t.ros_type;
    EXPECT_EQ(msgs::find_topic(t.suffix), &t);
  }
  EXPECT_EQ(msgs::find_topic("nope"), nullptr);
  EXPECT_EQ(msgs::find_topic(msgs::topics::kCommand)->dds_type,
            "kestrel_msgs::msg::dds_::Command_");
}

TEST(Ros2MsgDefinitions, ConcatenatedFormAndErrors) {
  const std::string odom = msgs::ros2_msg_definition("nav_msgs/msg/Odometry");
  EXPECT_EQ(odom.rfind("std_msgs/Header header\nstring child_frame_id\n", 0), 0u);
  const std::string sep = std::string(80, '=') + "\nMSG: ";
  for (const char* dep :
       {"std_msgs/Header\n", "builtin_interfaces/Time\n", "geometry_msgs/PoseWithCovariance\n",
        "geometry_msgs/Pose\n", "geometry_msgs/Point\n", "geometry_msgs/Quaternion\n",
        "geometry_msgs/TwistWithCovariance\n", "geometry_msgs/Twist\n",
        "geometry_msgs/Vector3\n"}) {
    const std::size_t at = odom.find(sep + dep);
    EXPECT_NE(at, std::string::npos) << dep;
    EXPECT_EQ(odom.find(sep + dep, at + 1), std::string::npos) << dep << " appears twice";
  }
  EXPECT_EQ(msgs::ros2_msg_definition("nav_msgs/Odometry"), odom);
  EXPECT_EQ(msgs::ros2_msg_types().size(), kAllTypes.size());
  try {
    msgs::ros2_msg_definition("nav_msgs/msg/Nope");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nav_msgs/msg/Nope"), std::string::npos);
  }
}

// A reader of XCDR1 bytes driven by the .msg text alone (what Foxglove / rosbags do with an MCAP
// schema): it must consume every byte that Cyclone produced for the IDL type, so the two agree.
class MsgWalker {
 public:
  explicit MsgWalker(const std::string& concatenated) {
    std::istringstream in(concatenated);
    std::string line, current;
    bool first = true;
    while (std::getline(in, line)) {
      if (line.rfind("====", 0) == 0) continue;
      if (line.rfind("MSG: ", 0) == 0) {
        current = line.substr(5);
        first = false;
        continue;
      }
      if (first) current = "";
      if (line.empty() || line[0] == '#' || line.find('=') != std::string::npos)
        continue;  // constants
      std::istringstream fields(line);
      std::string type, name;
      fields >> type >> name;
      defs_[current].push_back({type, name});
    }
  }
  // Walks the main type over `body` (the CDR after the 4-byte header); returns the end offset.
  std::size_t walk(const std::vector<std::uint8_t>& body, std::string pkg) {
    body_ = &body;
    pos_ = 0;
    walk_type("", pkg);
    return pos_;
  }
  std::map<std::string, double> numbers;  // leaf path -> value (first element for arrays)
  std::map<std::string, std::string> strings;

 private:
  struct Field {
    std::string type, name;
  };
  void align(std::size_t n) { pos_ = (pos_ + n - 1) / n * n; }
  void need(std::size_t n) {
    if (pos_ + n > body_->size())
      throw std::runtime_error("CDR body too short at " + std::to_string(pos_));
  }
  template <class V>
  V read() {
    align(sizeof(V));
    need(sizeof(V));
    V v;
    std::memcpy(&v, body_->data() + pos_, sizeof(V));
    pos_ += sizeof(V);
    return v;
  }
  void walk_leaf(const std::string& path, const std::string& type, const std::string& pkg) {
    static const std::map<std::string, int> kSizes = {
        {"bool", 1},   {"byte", 1},  {"uint8", 1},  {"int8", 1},  {"char", 1},
        {"uint16", 2}, {"int16", 2}, {"uint32", 4}, {"int32", 4}, {"float32", 4},
        {"uint64", 8}, {"int64", 8}, {"float64", 8}};
    if (type == "string") {
      const auto n = read<std::uint32_t>();
      need(n);
      strings[path] =
          std::string(reinterpret_cast<const char*>(body_->data() + pos_), n > 0 ? n - 1 : 0);
      pos_ += n;
      return;
    }
    auto it = kSizes.find(type);
    if (it == kSizes.end()) {
      walk_type(path, type.find('/') == std::string::npos ? pkg + "/" + type : type);
      return;
    }
    double v = 0;
    if (type == "float64")
      v = read<double>();
    else if (type == "float32")
      v = read<float>();
    else if (type == "int64")
      v = static_cast<double>(read<std::int64_t>());
    else if (type == "uint64")
      v = static_cast<double>(read<std::uint64_t>());
    else if (type == "int32")
      v = read<std::int32_t>();
    else if (type == "uint32")
      v = read<std::uint32_t>();
    else if (type == "int16")
      v = read<std::int16_t>();
    else if (type == "uint16")
      v = read<std::uint16_t>();
    else
      v = read<std::uint8_t>();
    if (!numbers.count(path)) numbers[path] = v;
  }
  void walk_type(const std::string& prefix, const std::string& type) {
    const std::string key = defs_.count(type) ? type : "";
    if (!defs_.count(type) && !prefix.empty()) throw std::runtime_error("no definition of " + type);
    const std::string pkg = type.substr(0, type.find('/'));
    for (const Field& f : defs_[key]) {
      const std::string path = prefix.empty() ? f.name : prefix + "." + f.name;
      const std::size_t br = f.type.find('[');
      if (br == std::string::npos) {
        walk_leaf(path, f.type, pkg);
        continue;
      }
      const std::string elem = f.type.substr(0, br);
      const std::string count = f.type.substr(br + 1, f.type.size() - br - 2);
      const std::uint32_t n =
          count.empty() ? read<std::uint32_t>() : static_cast<std::uint32_t>(std::stoul(count));
      if (count.empty()) numbers[path + ".size"] = n;
      for (std::uint32_t i = 0; i < n; ++i)
        walk_leaf(path + "[" + std::to_string(i) + "]", elem, pkg);
    }
  }
  std::map<std::string, std::vector<Field>> defs_;
  const std::vector<std::uint8_t>* body_ = nullptr;
  std::size_t pos_ = 0;
};

std::size_t walk_bytes(const std::string& ros_type, const std::vector<std::uint8_t>& cdr,
                       MsgWalker& w) {
  std::vector<std::uint8_t> body(cdr.begin() + 4, cdr.end());
  return w.walk(body, ros_type.substr(0, ros_type.find('/'))) + 4;
}

TEST(Ros2MsgDefinitions, AgreeWithIdlOnEveryTypesBytes) {
  for (const auto& [ros, desc] : kAllTypes) {
    // A zeroed sample (null strings, empty sequences) of every type.
    std::vector<std::uint8_t> mem(desc->m_size, 0);
    const std::vector<std::uint8_t> cdr = dds::serialize(mem.data(), desc);
    MsgWalker w(msgs::ros2_msg_definition(ros));
    std::size_t end = 0;
    ASSERT_NO_THROW(end = walk_bytes(ros, cdr, w)) << ros;
    // XCDR1 may pad the body to a multiple of 4.
    EXPECT_EQ((end + 3) / 4 * 4, (cdr.size() + 3) / 4 * 4) << ros;
  }
}

TEST(Ros2MsgDefinitions, AgreeWithIdlOnFilledSamples) {
  dds::Sample<msgs::DiagnosticArray> diag;
  dds::set_string(diag->header.frame_id, "base");
  auto statuses = dds::alloc_sequence(diag->status, 2);
  statuses[1].level = 2;
  dds::set_string(statuses[1].name, "n1 link");
  auto values = dds::alloc_sequence(statuses[1].values, 3);
  dds::set_string(values[2].key, "crc16_errors");
  dds::set_string(values[2].value, "7");
  const auto cdr = dds::serialize(*diag);
  MsgWalker w(msgs::ros2_msg_definition("diagnostic_msgs/msg/DiagnosticArray"));
  EXPECT_EQ((walk_bytes("diagnostic_msgs/msg/DiagnosticArray", cdr, w) + 3) / 4,
            (cdr.size() + 3) / 4);
  EXPECT_EQ(w.strings["header.frame_id"], "base");
  EXPECT_EQ(w.numbers["status.size"], 2);
  EXPECT_EQ(w.numbers["status[1].level"], 2);
  EXPECT_EQ(w.strings["status[1].name"], "n1 link");
  EXPECT_EQ(w.strings["status[1].values[2].key"], "crc16_errors");
  EXPECT_EQ(w.strings["status[1].values[2].value"], "7");

  dds::Sample<msgs::AutopilotState> st;
  st->broadcast_seq = 513;
  st->q_ned_frd.w = 0.5;
  st->height_m = 1.25f;
  st->magnetometer[2] = -300;
  st->rc_gear = -4545;
  st->control_device = 2;
  const auto cdr2 = dds::serialize(*st);
  MsgWalker w2(msgs::ros2_msg_definition("kestrel_msgs/msg/AutopilotState"));
  EXPECT_EQ((walk_bytes("kestrel_msgs/msg/AutopilotState", cdr2, w2) + 3) / 4,
            (cdr2.size() + 3) / 4);
  EXPECT_EQ(w2.numbers["broadcast_seq"], 513);
  EXPECT_EQ(w2.numbers["q_ned_frd.w"], 0.5);
  EXPECT_EQ(w2.numbers["height_m"], 1.25);
  EXPECT_EQ(w2.numbers["magnetometer[2]"], -300);
  EXPECT_EQ(w2.numbers["rc_gear"], -4545);
  EXPECT_EQ(w2.numbers["control_device"], 2);

  dds::Sample<msgs::MissionProgress> mp;
  dds::set_string(mp->vehicle, "m100");
  mp->version = 3;
  mp->state = 4;
  mp->waypoint_index = -1;
  mp->fraction = 0.25f;
  dds::set_string(mp->reason, "paused");
  const auto cdr3 = dds::serialize(*mp);
  MsgWalker w3(msgs::ros2_msg_definition("kestrel_msgs/msg/MissionProgress"));
  EXPECT_EQ((walk_bytes("kestrel_msgs/msg/MissionProgress", cdr3, w3) + 3) / 4,
            (cdr3.size() + 3) / 4);
  EXPECT_EQ(w3.strings["vehicle"], "m100");
  EXPECT_EQ(w3.numbers["version"], 3);
  EXPECT_EQ(w3.numbers["state"], 4);
  EXPECT_EQ(w3.numbers["waypoint_index"], -1);
  EXPECT_EQ(w3.numbers["fraction"], 0.25);
  EXPECT_EQ(w3.strings["reason"], "paused");
}

// ---------------------------------------------------------------------------------------------
// Serialization without DDS

TEST(Serialize, XcdrOneHeaderAndRoundTrip) {
  dds::Sample<msgs::Command> cmd;
  cmd->request_id = 0x0102030405060708ull;
  dds::set_string(cmd->source, "kestrel@test");
  cmd->kind = kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF;
  cmd->target_height_m = 1.5;
  const double params[] = {1.0, -2.0, 3.5};
  dds::assign_sequence(cmd->params, std::span<const double>(params));
  const auto cdr = dds::serialize(*cmd);
  ASSERT_GE(cdr.size(), 4u);
  EXPECT_EQ(cdr[0], 0x00);
  EXPECT_EQ(cdr[1], 0x01);
  EXPECT_EQ(cdr[2], 0x00);
  EXPECT_EQ(cdr[3], 0x00);
  auto back = dds::deserialize<msgs::Command>(cdr);
  EXPECT_EQ(back->request_id, 0x0102030405060708ull);
  EXPECT_EQ(dds::str(back->source), "kestrel@test");
  EXPECT_EQ(dds::str(back->vehicle), "");
  EXPECT_EQ(back->target_height_m, 1.5);
  ASSERT_EQ(back->params._length, 3u);
  EXPECT_EQ(back->params._buffer[2], 3.5);
}

TEST(Serialize, RejectsBadBytes) {
  const std::vector<std::uint8_t> short_buf = {0x00, 0x01};
  EXPECT_THROW(dds::deserialize<msgs::Command>(short_buf), std::invalid_argument);
  const std::vector<std::uint8_t> xcdr2 = {0x00, 0x07, 0x00, 0x00, 0, 0, 0, 0};
  try {
    dds::deserialize<msgs::Command>(xcdr2);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not XCDR1"), std::string::npos);
  }
  dds::Sample<msgs::String> s;
  dds::set_string(s->data, "hello");
  auto cdr = dds::serialize(*s);
  cdr[4] = 0xff;  // string length far beyond the buffer
  EXPECT_THROW(dds::deserialize<msgs::String>(cdr), std::invalid_argument);
}

TEST(Time, RosTimeConversion) {
  EXPECT_EQ(dds::to_ros_time(1'500'000'000).sec, 1);
  EXPECT_EQ(dds::to_ros_time(1'500'000'000).nanosec, 500'000'000u);
  EXPECT_EQ(dds::to_ros_time(-1).sec, -1);
  EXPECT_EQ(dds::to_ros_time(-1).nanosec, 999'999'999u);
  EXPECT_EQ(dds::from_ros_time(dds::to_ros_time(-123'456'789'012)), -123'456'789'012);
}

// ---------------------------------------------------------------------------------------------
// Participant and QoS

TEST(Participant, DomainFromEnvironment) {
  ::setenv("ROS_DOMAIN_ID", "7", 1);
  EXPECT_EQ(dds::domain_id_from_environment(), 7u);
  ::setenv("ROS_DOMAIN_ID", "x7", 1);
  EXPECT_THROW(dds::domain_id_from_environment(), std::invalid_argument);
  ::setenv("ROS_DOMAIN_ID", "233", 1);
  EXPECT_THROW(dds::domain_id_from_environment(), std::invalid_argument);
  ::unsetenv("ROS_DOMAIN_ID");
  EXPECT_EQ(dds::domain_id_from_environment(), 0u);
}

TEST(Participant, FindsLoopbackConfig) {
  const std::string path = dds::default_config_path();
  EXPECT_NE(path.find("config/cyclonedds-loopback.xml"), std::string::npos) << path;
}

TEST(Participant, SetsLoopbackConfigOnlyWhenUnset) {
  const char* before = std::getenv("CYCLONEDDS_URI");
  const std::string saved = before != nullptr ? before : "";
  ::unsetenv("CYCLONEDDS_URI");
  const std::string uri = dds::ensure_default_config();
  EXPECT_EQ(uri, "file://" + dds::default_config_path());
  ASSERT_NE(std::getenv("CYCLONEDDS_URI"), nullptr);
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), uri);
  ::setenv("CYCLONEDDS_URI", "file:///users/own.xml", 1);
  EXPECT_EQ(dds::ensure_default_config(), "file:///users/own.xml");  // never overridden
  if (before != nullptr) {
    ::setenv("CYCLONEDDS_URI", saved.c_str(), 1);
  } else {
    ::unsetenv("CYCLONEDDS_URI");
  }
}

TEST(Qos, PresetsPinXcdr1) {
  for (auto p :
       {msgs::QosProfile::kDefault, msgs::QosProfile::kSensorData, msgs::QosProfile::kLatched}) {
    const dds::Qos q = dds::make_qos(p);
    uint32_t n = 0;
    dds_data_representation_id_t* ids = nullptr;
    ASSERT_TRUE(dds_qget_data_representation(q.get(), &n, &ids));
    ASSERT_EQ(n, 1u);
    EXPECT_EQ(ids[0], DDS_DATA_REPRESENTATION_XCDR1);
    dds_free(ids);
    dds_reliability_kind_t rel;
    dds_duration_t blocking;
    ASSERT_TRUE(dds_qget_reliability(q.get(), &rel, &blocking));
    EXPECT_EQ(rel, p == msgs::QosProfile::kSensorData ? DDS_RELIABILITY_BEST_EFFORT
                                                      : DDS_RELIABILITY_RELIABLE);
    dds_history_kind_t hist;
    int32_t depth = 0;
    ASSERT_TRUE(dds_qget_history(q.get(), &hist, &depth));
    EXPECT_EQ(depth, p == msgs::QosProfile::kDefault      ? 10
                     : p == msgs::QosProfile::kSensorData ? 5
                                                          : 1);
    dds_durability_kind_t dur;
    ASSERT_TRUE(dds_qget_durability(q.get(), &dur));
    EXPECT_EQ(dur, p == msgs::QosProfile::kLatched ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                   : DDS_DURABILITY_VOLATILE);
  }
}

TEST(Errors, ClearMessageFromCyclone) {
  try {
    dds::check(DDS_RETCODE_BAD_PARAMETER, "dds_write on rt/m100/x");
    ADD_FAILURE();
  } catch (const dds::Error& e) {
    EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_NE(std::string(e.what()).find("dds_write on rt/m100/x: Bad Parameter"),
              std::string::npos)
        << e.what();
  }
  dds::Participant p;
  // Cyclone refuses the name; the error names the call, the topic and the type.
  try {
    dds::Writer<msgs::String> w(p, "rt/bad*name");
    ADD_FAILURE();
  } catch (const dds::Error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "dds_create_topic 'rt/bad*name' (type std_msgs::msg::dds_::String_)"),
              std::string::npos)
        << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Publish / subscribe between two participants

class PubSub : public ::testing::Test {
 protected:
  dds::Participant pub_;
  dds::Participant sub_;

  template <class T>
  dds::Sample<T> round_trip(const std::string& suffix, const T& sample,
                            msgs::QosProfile qos = msgs::QosProfile::kDefault) {
    const std::string topic = dds::topic_name("pubsub", suffix);
    dds::Reader<T> reader(sub_, topic, qos);
    dds::Writer<T> writer(pub_, topic, qos);
    EXPECT_TRUE(writer.wait_for_readers(1, kWaitNs)) << topic;
    EXPECT_TRUE(reader.wait_for_writers(1, kWaitNs)) << topic;
    writer.write(sample);
    auto got = reader.take(kWaitNs);
    if (!got) {
      ADD_FAILURE() << "no sample on " << topic;
      return dds::Sample<T>();
    }
    return std::move(*got);
  }
};

TEST_F(PubSub, GeometryAndNav) {
  dds::Sample<msgs::Odometry> odom;
  odom->header.stamp = dds::to_ros_time(1'700'000'000'123'456'789);
  dds::set_string(odom->header.frame_id, "odom");
  dds::set_string(odom->child_frame_id, "base_link");
  odom->pose.pose.position.z = 1.5;
  odom->pose.pose.orientation.w = 1.0;
  odom->pose.covariance[35] = 0.25;
  odom->twist.twist.angular.z = -0.5;
  auto got = round_trip("odometry", *odom, msgs::QosProfile::kSensorData);
  EXPECT_EQ(dds::from_ros_time(got->header.stamp), 1'700'000'000'123'456'789);
  EXPECT_EQ(dds::str(got->header.frame_id), "odom");
  EXPECT_EQ(dds::str(got->child_frame_id), "base_link");
  EXPECT_EQ(got->pose.pose.position.z, 1.5);
  EXPECT_EQ(got->pose.covariance[35], 0.25);
  EXPECT_EQ(got->twist.twist.angular.z, -0.5);

  dds::Sample<msgs::Path> path;
  auto poses = dds::alloc_sequence(path->poses, 3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    poses[i].pose.position.x = i;
    dds::set_string(poses[i].header.frame_id, "world");
  }
  auto got_path = round_trip("path", *path);
  ASSERT_EQ(got_path->poses._length, 3u);
  EXPECT_EQ(got_path->poses._buffer[2].pose.position.x, 2.0);
  EXPECT_EQ(dds::str(got_path->poses._buffer[1].header.frame_id), "world");

  msgs::WrenchStamped wrench{};
  wrench.wrench.force.x = 3.0;
  auto got_wrench = round_trip("wrench", wrench);
  EXPECT_EQ(got_wrench->wrench.force.x, 3.0);
  EXPECT_EQ(dds::str(got_wrench->header.frame_id), "");
}

TEST_F(PubSub, Sensors) {
  dds::Sample<msgs::Imu> imu;
  imu->linear_acceleration.z = 9.81;
  imu->orientation_covariance[0] = -1;
  EXPECT_EQ(round_trip("autopilot/imu", *imu, msgs::QosProfile::kSensorData)->linear_acceleration.z,
            9.81);

  dds::Sample<msgs::BatteryState> bat;
  bat->percentage = 0.87f;
  bat->voltage = NAN;
  const float cells[] = {4.1f, 4.0f, 3.9f, 4.1f, 4.0f, 3.9f};
  dds::assign_sequence(bat->cell_voltage, std::span<const float>(cells));
  auto got_bat = round_trip("battery", *bat);
  EXPECT_FLOAT_EQ(got_bat->percentage, 0.87f);
  EXPECT_TRUE(std::isnan(got_bat->voltage));
  ASSERT_EQ(got_bat->cell_voltage._length, 6u);
  EXPECT_FLOAT_EQ(got_bat->cell_voltage._buffer[2], 3.9f);

  dds::Sample<msgs::Image> img;
  img->width = 64;
  img->height = 48;
  img->step = 64;
  dds::set_string(img->encoding, "mono8");
  auto pixels = dds::alloc_sequence(img->data, 64 * 48);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(i * 7);
  auto got_img = round_trip("camera/image", *img, msgs::QosProfile::kSensorData);
  ASSERT_EQ(got_img->data._length, 64u * 48u);
  EXPECT_EQ(got_img->data._buffer[1000], static_cast<std::uint8_t>(1000 * 7));
  EXPECT_EQ(dds::str(got_img->encoding), "mono8");

  dds::Sample<msgs::CompressedImage> jpg;
  dds::set_string(jpg->format, "jpeg");
  const std::uint8_t soi[] = {0xff, 0xd8, 0xff};
  dds::assign_sequence(jpg->data, std::span<const std::uint8_t>(soi));
  auto got_jpg = round_trip("camera/image/compressed", *jpg, msgs::QosProfile::kSensorData);
  ASSERT_EQ(got_jpg->data._length, 3u);
  EXPECT_EQ(got_jpg->data._buffer[1], 0xd8);
}

TEST_F(PubSub, Diagnostics) {
  dds::Sample<msgs::DiagnosticArray> diag;
  auto st = dds::alloc_sequence(diag->status, 1);
  st[0].level = kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP;
  dds::set_string(st[0].name, "kestreld: n1");
  auto kv = dds::alloc_sequence(st[0].values, 1);
  dds::set_string(kv[0].key, "broadcast_rate_hz");
  dds::set_string(kv[0].value, "50.0");
  auto got = round_trip("diagnostics", *diag);
  ASSERT_EQ(got->status._length, 1u);
  EXPECT_EQ(dds::str(got->status._buffer[0].name), "kestreld: n1");
  ASSERT_EQ(got->status._buffer[0].values._length, 1u);
  EXPECT_EQ(dds::str(got->status._buffer[0].values._buffer[0].value), "50.0");
}

TEST_F(PubSub, KestrelMessages) {
  dds::Sample<msgs::VehicleStatus> s;
  dds::set_string(s->vehicle, "pubsub");
  s->link_state = kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP;
  s->authority_state = kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED;
  s->battery_pct = NAN;
  s->broadcast_rate_hz = 50.0f;
  s->uptime_ns = 12'345'678'901;
  auto got = round_trip(std::string(msgs::topics::kStatus), *s, msgs::QosProfile::kLatched);
  EXPECT_EQ(dds::str(got->vehicle), "pubsub");
  EXPECT_EQ(got->authority_state, kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED);
  EXPECT_TRUE(std::isnan(got->battery_pct));
  EXPECT_EQ(got->uptime_ns, 12'345'678'901);

  msgs::LinkHealth l{};
  l.crc32_errors = 3;
  l.last_frame_age_ns = -1;
  auto got_l = round_trip(std::string(msgs::topics::kLink), l, msgs::QosProfile::kLatched);
  EXPECT_EQ(got_l->crc32_errors, 3u);
  EXPECT_EQ(got_l->last_frame_age_ns, -1);

  dds::Sample<msgs::AutopilotState> a;
  a->presence = kestrel_msgs_msg_dds__AutopilotState_Constants_HAS_POSITION;
  a->height_m = 0.9f;
  a->latitude_rad = 0.8;
  auto got_a =
      round_trip(std::string(msgs::topics::kAutopilotState), *a, msgs::QosProfile::kSensorData);
  EXPECT_FLOAT_EQ(got_a->height_m, 0.9f);
  EXPECT_EQ(got_a->latitude_rad, 0.8);

  dds::Sample<msgs::Command> c;
  c->request_id = 99;
  dds::set_string(c->kind_name, "goto");
  c->kind = kestrel_msgs_msg_dds__Command_Constants_KIND_GOTO;
  c->position_w_m = {1, 2, 3};
  auto got_c = round_trip(std::string(msgs::topics::kCommand), *c);
  EXPECT_EQ(got_c->request_id, 99u);
  EXPECT_EQ(got_c->position_w_m.z, 3.0);
  EXPECT_EQ(dds::str(got_c->kind_name), "goto");

  dds::Sample<msgs::CommandAck> k;
  k->request_id = 99;
  k->state = kestrel_msgs_msg_dds__CommandAck_Constants_STATE_REJECTED;
  dds::set_string(k->reason, "not in the air");
  auto got_k = round_trip(std::string(msgs::topics::kCommandAck), *k);
  EXPECT_EQ(dds::str(got_k->reason), "not in the air");
}

TEST_F(PubSub, LatchedStatusReachesLateReader) {
  const std::string topic = dds::topic_name("latched", msgs::topics::kStatus);
  dds::Writer<msgs::VehicleStatus> writer(pub_, topic, msgs::QosProfile::kLatched);
  dds::Sample<msgs::VehicleStatus> s;
  dds::set_string(s->vehicle, "latched");
  s->uptime_ns = 1;
  writer.write(*s);
  s->uptime_ns = 2;
  writer.write(*s);
  dds::Reader<msgs::VehicleStatus> late(sub_, topic, msgs::QosProfile::kLatched);
  auto got = late.take(kWaitNs);
  ASSERT_TRUE(got);
  EXPECT_EQ((*got)->uptime_ns, 2);  // keep last 1: only the newest
  EXPECT_FALSE(late.take(100'000'000));
}

TEST_F(PubSub, RawCdrHasXcdr1HeaderAndMatchesSerialize) {
  const std::string topic = dds::topic_name("raw", "odometry");
  dds::RawReader raw(sub_, topic, msgs::descriptor<msgs::Odometry>(), msgs::QosProfile::kDefault);
  dds::Writer<msgs::Odometry> writer(pub_, topic);
  ASSERT_TRUE(writer.wait_for_readers(1, kWaitNs));
  dds::Sample<msgs::Odometry> odom;
  dds::set_string(odom->child_frame_id, "base_link");  // 10 bytes with NUL: the body needs padding
  odom->pose.pose.position.x = 4.0;
  writer.write(*odom, 1'000'000'007);
  auto got = raw.take(kWaitNs);
  ASSERT_TRUE(got);
  ASSERT_GE(got->cdr.size(), 4u);
  EXPECT_EQ(got->cdr[0], 0x00);
  EXPECT_EQ(got->cdr[1], 0x01);
  EXPECT_EQ(got->cdr[2], 0x00);
  EXPECT_EQ(got->cdr[3], 0x00);
  EXPECT_EQ(got->source_time_ns, 1'000'000'007);
  EXPECT_EQ(got->cdr, dds::serialize(*odom));
  auto back = dds::deserialize<msgs::Odometry>(got->cdr);
  EXPECT_EQ(back->pose.pose.position.x, 4.0);
  EXPECT_EQ(dds::str(back->child_frame_id), "base_link");
}

TEST_F(PubSub, VehiclesAreKeptApart) {
  dds::Writer<msgs::VehicleStatus> w1(pub_, dds::topic_name("alpha", msgs::topics::kStatus),
                                      msgs::QosProfile::kLatched);
  dds::Writer<msgs::VehicleStatus> w2(pub_, dds::topic_name("bravo", msgs::topics::kStatus),
                                      msgs::QosProfile::kLatched);
  dds::Reader<msgs::VehicleStatus> r1(sub_, dds::topic_name("alpha", msgs::topics::kStatus),
                                      msgs::QosProfile::kLatched);
  dds::Reader<msgs::VehicleStatus> r2(sub_, dds::topic_name("bravo", msgs::topics::kStatus),
                                      msgs::QosProfile::kLatched);
  ASSERT_TRUE(w1.wait_for_readers(1, kWaitNs));
  ASSERT_TRUE(w2.wait_for_readers(1, kWaitNs));
  EXPECT_EQ(w1.matched_readers(), 1u);  // only its own vehicle's reader
  dds::Sample<msgs::VehicleStatus> s;
  for (int i = 0; i < 3; ++i) {
    dds::set_string(s->vehicle, "alpha");
    w1.write(*s);
  }
  dds::set_string(s->vehicle, "bravo");
  w2.write(*s);
  auto a = r1.take(kWaitNs);
  auto b = r2.take(kWaitNs);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(dds::str((*a)->vehicle), "alpha");
  EXPECT_EQ(dds::str((*b)->vehicle), "bravo");
  EXPECT_FALSE(r2.take(100'000'000));
}

TEST_F(PubSub, TakeEachAndTimeout) {
  const std::string topic = dds::topic_name("each", "kestrel/command");
  dds::Reader<msgs::Command> reader(sub_, topic);
  dds::Writer<msgs::Command> writer(pub_, topic);
  ASSERT_TRUE(writer.wait_for_readers(1, kWaitNs));
  EXPECT_FALSE(reader.take(50'000'000));  // nothing yet: times out
  msgs::Command c{};
  for (std::uint64_t i = 1; i <= 5; ++i) {
    c.request_id = i;
    writer.write(c);
  }
  std::vector<std::uint64_t> ids;
  while (ids.size() < 5 && reader.wait_for_data(kWaitNs)) {
    reader.take_each(
        [&](const msgs::Command& cmd, const dds_sample_info_t&) { ids.push_back(cmd.request_id); });
  }
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{1, 2, 3, 4, 5}));
}

TEST_F(PubSub, DiscoveryListsVehicles) {
  dds::PublicationWatcher watcher(sub_);
  auto w1 = std::make_unique<dds::Writer<msgs::VehicleStatus>>(
      pub_, dds::topic_name("disc_a", msgs::topics::kStatus), msgs::QosProfile::kLatched);
  dds::Writer<msgs::VehicleStatus> w2(pub_, dds::topic_name("disc_b", msgs::topics::kStatus),
                                      msgs::QosProfile::kLatched);
  std::set<std::string> seen;
  for (int i = 0; i < 100 && !(seen.count("disc_a") && seen.count("disc_b")); ++i) {
    watcher.poll(50'000'000);
    seen = watcher.vehicles_with(std::string(msgs::topics::kStatus));
  }
  EXPECT_TRUE(seen.count("disc_a"));
  EXPECT_TRUE(seen.count("disc_b"));
  w1.reset();
  for (int i = 0; i < 100 && seen.count("disc_a"); ++i) {
    watcher.poll(50'000'000);
    seen = watcher.vehicles_with(std::string(msgs::topics::kStatus));
  }
  EXPECT_FALSE(seen.count("disc_a"));
  EXPECT_TRUE(seen.count("disc_b"));
}

// ---------------------------------------------------------------------------------------------
// Across processes: the test vehicle program publishes and answers commands.

class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
  }
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
  }
  bool ok() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

// Beside this test program (build/tests/).
std::string test_vehicle_path() {
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "kestrel_test_vehicle")
      .string();
}

TEST(CrossProcess, StatusAndCommandAck) {
  Child vehicle({test_vehicle_path(), "--vehicle", "xproc", "--duration", "60"});
  ASSERT_TRUE(vehicle.ok());
  dds::Participant p;
  dds::Reader<msgs::VehicleStatus> status(p, dds::topic_name("xproc", msgs::topics::kStatus),
                                          msgs::QosProfile::kLatched);
  dds::Reader<msgs::CommandAck> acks(p, dds::topic_name("xproc", msgs::topics::kCommandAck));
  dds::Writer<msgs::Command> commands(p, dds::topic_name("xproc", msgs::topics::kCommand));
  auto s = status.take(kWaitNs);
  ASSERT_TRUE(s);
  EXPECT_EQ(dds::str((*s)->vehicle), "xproc");
  EXPECT_EQ((*s)->link_state, kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP);
  ASSERT_TRUE(commands.wait_for_readers(1, kWaitNs));
  ASSERT_TRUE(acks.wait_for_writers(1, kWaitNs));
  dds::Sample<msgs::Command> c;
  c->request_id = 4242;
  dds::set_string(c->source, "dds_test");
  c->kind = kestrel_msgs_msg_dds__Command_Constants_KIND_LAND;
  dds::set_string(c->kind_name, "land");
  commands.write(*c);
  auto ack = acks.take(kWaitNs);
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)->request_id, 4242u);
  EXPECT_EQ(dds::str((*ack)->source), "dds_test");
  EXPECT_EQ((*ack)->state, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_REJECTED);
  EXPECT_EQ(dds::str((*ack)->reason), "not in the air");
}

}  // namespace
