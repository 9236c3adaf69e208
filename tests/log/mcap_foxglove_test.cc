// Our MCAP files open with Foxglove's own decoders: @mcap/core (indexed and stream readers, with
// CRC checks), @foxglove/rosmsg (the ros2msg schema text) and @foxglove/rosmsg2-serialization (the
// CDR of a hand-made geometry_msgs/msg/PoseStamped). Needs node and npm; the npm packages are
// installed into the build folder from tests/log/foxglove/package-lock.json on first run. Skips,
// saying why, when node or npm is missing or the install fails.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/log/mcap_reader.h"
#include "common/log/mcap_writer.h"
#include "tests/log/mcap_test_util.h"

namespace kestrel::log {
namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code = -1;
  std::string output;
};

CommandResult run(const std::string& command) {
  CommandResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string tail(const std::string& s, size_t n = 1500) {
  return s.size() <= n ? s : "..." + s.substr(s.size() - n);
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Copies the package files into the build folder and installs node_modules when they are missing
// or were installed from another package-lock.json. Returns an empty string on success, else why
// not.
std::string prepare_node_modules(const fs::path& src, const fs::path& work) {
  fs::create_directories(work);
  for (const char* f : {"package.json", "package-lock.json", "read_mcap.mjs"}) {
    fs::copy_file(src / f, work / f, fs::copy_options::overwrite_existing);
  }
  const fs::path stamp = work / "node_modules" / ".kestrel-package-lock.json";
  if (fs::exists(work / "node_modules" / "@mcap" / "core" / "package.json") && fs::exists(stamp) &&
      slurp(stamp) == slurp(work / "package-lock.json")) {
    return "";
  }
  CommandResult r = run("cd " + quoted(work) + " && npm ci --no-audit --no-fund");
  if (r.exit_code != 0) {
    const CommandResult r2 = run("cd " + quoted(work) + " && npm install --no-audit --no-fund");
    if (r2.exit_code != 0) {
      return "npm ci / npm install failed in " + work.string() + ":\n" + tail(r.output) + "\n" +
             tail(r2.output);
    }
  }
  fs::copy_file(work / "package-lock.json", stamp, fs::copy_options::overwrite_existing);
  return "";
}

struct TimedPose {
  int64_t log_time_ns;
  test::PoseStamped pose;
};

struct Sample {
  std::vector<TimedPose> poses;
  uint64_t n_pose = 0;
  uint64_t n_imu = 0;
  uint32_t chunk_count = 0;
  std::string calibration;
};

constexpr const char* kUInt8MultiArraySchema =
    "# raw bytes\nMultiArrayLayout layout\nuint8[] data\n"
    "================================================================================\n"
    "MSG: std_msgs/MultiArrayLayout\nMultiArrayDimension[] dim\nuint32 data_offset\n"
    "================================================================================\n"
    "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n";

// A ros2-profile log: /goal_pose (PoseStamped, 40 Hz) and /kestrel/imu_raw (UInt8MultiArray,
// 200 Hz) over 1.5 s in chunks of 0.2 s, a metadata record and, at the end, an attachment.
Sample write_sample(const fs::path& file) {
  Sample out;
  McapWriterOptions options;
  options.chunk_duration_ns = 200'000'000;
  McapWriter w;
  w.open(file, "ros2", "kestrel-foxglove-test", options);
  const uint16_t pose_schema =
      w.add_schema("geometry_msgs/msg/PoseStamped", "ros2msg", test::pose_stamped_schema_text());
  const uint16_t imu_schema = w.add_schema("std_msgs/msg/UInt8MultiArray", "ros2msg",
                                           std::string_view(kUInt8MultiArraySchema));
  const uint16_t pose_ch = w.add_channel(pose_schema, "/goal_pose", "cdr",
                                         test::ros2_channel_metadata(Ros2Qos::default_profile()));
  const uint16_t imu_ch = w.add_channel(imu_schema, "/kestrel/imu_raw", "cdr",
                                        test::ros2_channel_metadata(Ros2Qos::sensor_data()));
  w.add_metadata("kestrel.config", {{"vehicle", "m100"}, {"estimator.rate_hz", "200"}});
  const int64_t t0_ns = 1'718'000'000'123'456'789;
  for (int k = 0; k < 300; ++k) {
    const int64_t t = t0_ns + k * 5'000'000;
    // std_msgs/UInt8MultiArray: layout {dim: [] (u32 0), data_offset u32}, data: u32 length +
    // bytes.
    std::vector<uint8_t> imu = {0x00, 0x01, 0x00, 0x00, 0, 0, 0, 0, 0, 0, 0, 0, 4, 0, 0, 0};
    for (int b = 0; b < 4; ++b) imu.push_back(static_cast<uint8_t>(k + b));
    w.write(imu_ch, static_cast<uint32_t>(out.n_imu++), t, t, imu);
    if (k % 5 == 0) {
      test::PoseStamped p;
      p.sec = static_cast<int32_t>(t / 1'000'000'000);
      p.nanosec = static_cast<uint32_t>(t % 1'000'000'000);
      p.frame_id = k % 2 == 0 ? "map" : "world";
      p.p_x_m = 0.1 * k;
      p.p_y_m = -2.5 + 0.01 * k;
      p.p_z_m = 1.0 / 3.0;
      p.q_z = std::sin(0.01 * k);
      p.q_w = std::cos(0.01 * k);
      w.write(pose_ch, static_cast<uint32_t>(out.n_pose++), t, t, test::encode_pose_stamped_cdr(p));
      out.poses.push_back({t, p});
    }
  }
  out.calibration = "camera: zr300_fisheye\nT_b_c: [0.05, 0, 0.02]\n";
  w.add_attachment("calibration.yaml", "application/yaml", test::as_bytes(out.calibration), t0_ns,
                   0);
  w.close();
  out.chunk_count = w.statistics().chunk_count;
  return out;
}

// The expectations file read_mcap.mjs checks the log against.
void write_expectations(const fs::path& path, const Sample& s, bool with_attachment) {
  std::ofstream f(path);
  f << "{\n\"profile\": \"ros2\", \"library\": \"kestrel-foxglove-test\",\n"
    << "\"messageCount\": " << (s.n_pose + s.n_imu) << ", \"chunkCount\": " << s.chunk_count
    << ",\n\"poseTopic\": \"/goal_pose\",\n"
    << "\"topics\": {\"/goal_pose\": {\"schema\": \"geometry_msgs/msg/PoseStamped\", \"count\": "
    << s.n_pose << "}, \"/kestrel/imu_raw\": {\"schema\": \"std_msgs/msg/UInt8MultiArray\", "
    << "\"count\": " << s.n_imu << "}},\n"
    << "\"metadata\": {\"name\": \"kestrel.config\", \"entries\": {\"vehicle\": \"m100\", "
    << "\"estimator.rate_hz\": \"200\"}},\n";
  if (with_attachment) {
    f << "\"attachment\": {\"name\": \"calibration.yaml\", \"mediaType\": \"application/yaml\", "
      << "\"text\": " << json_string(s.calibration) << "},\n";
  } else {
    f << "\"attachment\": null,\n";
  }
  f << "\"poses\": [\n";
  for (size_t i = 0; i < s.poses.size(); ++i) {
    const auto& [t, p] = s.poses[i];
    f << (i == 0 ? "" : ",\n") << "{\"logTime\": \"" << t << "\", \"sec\": " << p.sec
      << ", \"nanosec\": " << p.nanosec << ", \"frame_id\": " << json_string(p.frame_id)
      << ", \"x\": " << json_number(p.p_x_m) << ", \"y\": " << json_number(p.p_y_m)
      << ", \"z\": " << json_number(p.p_z_m) << ", \"qx\": " << json_number(p.q_x)
      << ", \"qy\": " << json_number(p.q_y) << ", \"qz\": " << json_number(p.q_z)
      << ", \"qw\": " << json_number(p.q_w) << "}";
  }
  f << "\n]\n}\n";
}

class FoxgloveInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    if (run("command -v node").exit_code != 0 || run("command -v npm").exit_code != 0) {
      GTEST_SKIP() << "node or npm not found on PATH: cannot run Foxglove's decoders";
    }
    const fs::path src = fs::path(KESTREL_SOURCE_DIR) / "tests" / "log" / "foxglove";
    work_ = fs::path(KESTREL_LOG_FOXGLOVE_WORK_DIR);
    if (const std::string why = prepare_node_modules(src, work_); !why.empty()) {
      GTEST_SKIP() << why;
    }
  }
  CommandResult check_with_foxglove(const fs::path& file, const fs::path& expected) {
    return run("node " + quoted(work_ / "read_mcap.mjs") + " " + quoted(file) + " " +
               quoted(expected));
  }
  fs::path work_;
  test::TempDir dir_;
};

TEST_F(FoxgloveInterop, IndexedAndStreamReadersAndCdrDecoderAcceptOurFile) {
  const fs::path file = dir_ / "foxglove.mcap";
  const Sample s = write_sample(file);
  ASSERT_GE(s.chunk_count, 5u);
  write_expectations(dir_ / "expected.json", s, true);
  const CommandResult r = check_with_foxglove(file, dir_ / "expected.json");
  std::cout << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("all checks passed"), std::string::npos);
}

TEST_F(FoxgloveInterop, ARecoveredTruncatedFileOpensToo) {
  const fs::path file = dir_ / "full.mcap";
  Sample s = write_sample(file);
  // Cut the file in the middle of its fourth chunk, as a crash would.
  std::vector<uint8_t> bytes = test::read_file(file);
  uint64_t cut = 0;
  uint64_t kept_end_ns = 0;
  {
    MemorySource src(bytes);
    IndexedReader r;
    ASSERT_TRUE(r.open(src));
    ASSERT_GE(r.chunk_indexes().size(), 5u);
    const auto& ci = r.chunk_indexes()[3];
    cut = ci.chunk_start_offset + ci.chunk_length / 2;
    kept_end_ns = r.chunk_indexes()[2].message_end_time_ns;
  }
  bytes.resize(static_cast<size_t>(cut));
  test::write_file(dir_ / "crashed.mcap", bytes);
  const fs::path recovered = dir_ / "recovered.mcap";
  McapWriterOptions options;
  options.chunk_duration_ns = 200'000'000;
  const RecoverReport rep = recover(dir_ / "crashed.mcap", recovered, options);
  ASSERT_FALSE(rep.input_complete);

  // What should be left: the messages of the first three chunks, no attachment (it came last).
  Sample want = s;
  std::erase_if(want.poses, [&](const TimedPose& p) {
    return static_cast<uint64_t>(p.log_time_ns) > kept_end_ns;
  });
  want.n_pose = want.poses.size();
  want.n_imu = rep.messages - want.n_pose;
  // One imu message every 5 ms from t0 through the end of the third chunk.
  ASSERT_EQ(want.n_imu, (kept_end_ns - 1'718'000'000'123'456'789ull) / 5'000'000 + 1);
  FileSource rec_src(recovered);
  IndexedReader rec;
  ASSERT_TRUE(rec.open(rec_src));
  want.chunk_count = static_cast<uint32_t>(rec.chunk_indexes().size());
  write_expectations(dir_ / "expected.json", want, false);
  const CommandResult r = check_with_foxglove(recovered, dir_ / "expected.json");
  std::cout << r.output;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("all checks passed"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::log
