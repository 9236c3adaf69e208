// Helpers shared by the log tests: temporary files, a hand-made geometry_msgs/msg/PoseStamped CDR
// encoder, and a sample multi-channel log with the messages it holds.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "common/log/mcap_reader.h"
#include "common/log/mcap_writer.h"

namespace kestrel::log::test {

// A fresh folder, removed at destruction: under $TMPDIR if set, else in /dev/shm when there is one
// (tests that create thousands of small files would otherwise wait on a disk mounted with online
// discard), else under the system temp folder.
inline std::filesystem::path temp_root() {
  if (const char* t = std::getenv("TMPDIR"); t != nullptr && *t != '\0') return t;
  std::error_code ec;
  if (std::filesystem::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0) {
    return "/dev/shm";
  }
  return std::filesystem::temp_directory_path();
}

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = temp_root() /
            ("kestrel-log-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::vector<uint8_t> read_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

inline void write_file(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline std::span<const uint8_t> as_bytes(std::string_view s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// The ros2msg schema text of geometry_msgs/msg/PoseStamped with its dependencies, as rosbag2 stores
// it: the main definition, then each dependency after a line of 80 '=' and "MSG: pkg/Name".
inline std::string pose_stamped_schema_text() {
  const std::string sep =
      "================================================================================\n";
  return "std_msgs/Header header\n"
         "Pose pose\n" +
         sep +
         "MSG: geometry_msgs/Pose\n"
         "Point position\n"
         "Quaternion orientation\n" +
         sep +
         "MSG: geometry_msgs/Point\n"
         "float64 x\n"
         "float64 y\n"
         "float64 z\n" +
         sep +
         "MSG: geometry_msgs/Quaternion\n"
         "float64 x 0\n"
         "float64 y 0\n"
         "float64 z 0\n"
         "float64 w 1\n" +
         sep +
         "MSG: std_msgs/Header\n"
         "builtin_interfaces/Time stamp\n"
         "string frame_id\n" +
         sep +
         "MSG: builtin_interfaces/Time\n"
         "int32 sec\n"
         "uint32 nanosec\n";
}

struct PoseStamped {
  int32_t sec = 0;
  uint32_t nanosec = 0;
  std::string frame_id;
  double p_x_m = 0, p_y_m = 0, p_z_m = 0;
  double q_x = 0, q_y = 0, q_z = 0, q_w = 1;  // Hamilton, (x, y, z, w) as ROS orders it
};

// XCDR1 little-endian, encapsulation header 00 01 00 00. Alignment of each primitive to its own
// size, counted from the end of the 4-byte header. Strings: u32 length including the NUL, then the
// bytes and the NUL.
inline std::vector<uint8_t> encode_pose_stamped_cdr(const PoseStamped& m) {
  std::vector<uint8_t> out = {0x00, 0x01, 0x00, 0x00};
  constexpr size_t kHeader = 4;
  auto align = [&](size_t n) {
    while ((out.size() - kHeader) % n != 0) out.push_back(0);
  };
  auto put = [&](const void* p, size_t n) {
    align(n);
    const auto* b = static_cast<const uint8_t*>(p);
    out.insert(out.end(), b, b + n);  // the host is little-endian (x86-64, aarch64)
  };
  put(&m.sec, 4);
  put(&m.nanosec, 4);
  const uint32_t len = static_cast<uint32_t>(m.frame_id.size() + 1);
  put(&len, 4);
  out.insert(out.end(), m.frame_id.begin(), m.frame_id.end());
  out.push_back(0);
  for (double v : {m.p_x_m, m.p_y_m, m.p_z_m, m.q_x, m.q_y, m.q_z, m.q_w}) put(&v, 8);
  return out;
}

inline mcap::KeyValueMap ros2_channel_metadata(const Ros2Qos& qos) {
  return {{"offered_qos_profiles", qos.to_offered_qos_yaml()}};
}

struct ExpectedMessage {
  std::string topic;
  uint32_t sequence;
  uint64_t log_time_ns;
  uint64_t publish_time_ns;
  std::vector<uint8_t> data;
};

// Writes a log with three channels at different rates (pose 50 Hz, imu 200 Hz, status 2 Hz) over
// `duration_ns`, plus one metadata record and one attachment, and returns the messages in the order
// they were written (which is log-time order).
inline std::vector<ExpectedMessage> write_sample_log(const std::filesystem::path& path,
                                                     const McapWriterOptions& options,
                                                     int64_t duration_ns = 3'500'000'000,
                                                     uint32_t seed = 7) {
  std::mt19937 rng(seed);
  McapWriter w;
  w.open(path, "ros2", "kestrel-test", options);
  const uint16_t pose_schema =
      w.add_schema("geometry_msgs/msg/PoseStamped", "ros2msg", pose_stamped_schema_text());
  const uint16_t raw_schema =
      w.add_schema("std_msgs/msg/UInt8MultiArray", "ros2msg", std::string_view("uint8[] data\n"));
  const uint16_t pose_ch = w.add_channel(pose_schema, "/kestrel/pose", "cdr",
                                         ros2_channel_metadata(Ros2Qos::default_profile()));
  const uint16_t imu_ch = w.add_channel(raw_schema, "/kestrel/imu_raw", "cdr",
                                        ros2_channel_metadata(Ros2Qos::sensor_data()));
  const uint16_t status_ch = w.add_channel(raw_schema, "/kestrel/status", "cdr",
                                           ros2_channel_metadata(Ros2Qos::default_profile()));
  w.add_metadata("kestrel.config", {{"estimator.rate_hz", "200"}, {"vehicle", "m100"}});

  const int64_t t0_ns = 1'700'000'000'000'000'000;
  std::vector<ExpectedMessage> out;
  uint32_t seq_pose = 0, seq_imu = 0, seq_status = 0;
  constexpr int64_t kStepNs = 5'000'000;  // 200 Hz base tick
  for (int64_t k = 0; k * kStepNs < duration_ns; ++k) {
    const int64_t t = t0_ns + k * kStepNs;
    auto emit = [&](uint16_t ch, const std::string& topic, uint32_t& seq,
                    std::vector<uint8_t> data) {
      w.write(ch, seq, t, t - 1000, data);
      out.push_back(
          {topic, seq, static_cast<uint64_t>(t), static_cast<uint64_t>(t - 1000), std::move(data)});
      ++seq;
    };
    {
      std::vector<uint8_t> imu(24 + rng() % 40);
      for (auto& b : imu) b = static_cast<uint8_t>(rng());
      emit(imu_ch, "/kestrel/imu_raw", seq_imu, std::move(imu));
    }
    if (k % 4 == 0) {
      PoseStamped p;
      p.sec = static_cast<int32_t>(t / 1'000'000'000);
      p.nanosec = static_cast<uint32_t>(t % 1'000'000'000);
      p.frame_id = "world";
      p.p_x_m = 0.01 * static_cast<double>(k);
      p.p_y_m = -0.5;
      p.p_z_m = 1.25;
      emit(pose_ch, "/kestrel/pose", seq_pose, encode_pose_stamped_cdr(p));
    }
    if (k % 100 == 0) {
      std::string s = "status " + std::to_string(k);
      emit(status_ch, "/kestrel/status", seq_status, std::vector<uint8_t>(s.begin(), s.end()));
    }
  }
  const std::string calib = "T_b_c: [1, 0, 0, 0.05]\n";
  w.add_attachment("calibration.yaml", "application/yaml", as_bytes(calib), t0_ns, 0);
  w.close();
  return out;
}

// All messages a streaming reader yields, with topics; stops at the end or at the first error.
inline std::vector<ExpectedMessage> stream_messages(const ByteSource& src,
                                                    std::optional<FormatError>* error = nullptr,
                                                    bool* complete = nullptr) {
  StreamReader r(src);
  std::vector<ExpectedMessage> out;
  MessageView v;
  while (r.next_message(v)) {
    out.push_back({v.channel->topic, v.message->sequence, v.message->log_time_ns,
                   v.message->publish_time_ns, v.message->data});
  }
  if (error != nullptr) *error = r.error();
  if (complete != nullptr) *complete = r.complete();
  return out;
}

inline bool same_messages(const std::vector<ExpectedMessage>& a,
                          const std::vector<ExpectedMessage>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].topic != b[i].topic || a[i].sequence != b[i].sequence ||
        a[i].log_time_ns != b[i].log_time_ns || a[i].publish_time_ns != b[i].publish_time_ns ||
        a[i].data != b[i].data) {
      return false;
    }
  }
  return true;
}

}  // namespace kestrel::log::test
