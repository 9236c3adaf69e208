// Tests of `kestrel` (the real program, run as a child process) and of kestrel_gcs_client, against
// kestrel_test_vehicle processes over real DDS on loopback.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dds/participant.h"
#include "common/dds/sample.h"
#include "common/msgs/types.h"
#include "gcs/client/exit_codes.h"
#include "gcs/client/names.h"
#include "gcs/client/status.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace kestrel::gcs;

fs::path tests_dir() { return fs::read_symlink("/proc/self/exe").parent_path(); }
std::string kestrel_path() { return std::string(KESTREL_BIN_DIR) + "/kestrel"; }
std::string test_vehicle_path() { return (tests_dir() / "kestrel_test_vehicle").string(); }

struct Output {
  int code = -1;
  std::string out, err;
  std::vector<std::string> lines() const {
    std::vector<std::string> v;
    std::istringstream in(out);
    for (std::string l; std::getline(in, l);) {
      if (!l.empty()) v.push_back(l);
    }
    return v;
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A started program with stdout/stderr in files.
class Proc {
 public:
  explicit Proc(std::vector<std::string> args) {
    static int counter = 0;
    const fs::path base =
        fs::temp_directory_path() /
        ("kestrel_gcs_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    out_ = base.string() + ".out";
    err_ = base.string() + ".err";
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Proc() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::error_code ec;
    fs::remove(out_, ec);
    fs::remove(err_, ec);
  }
  pid_t pid() const { return pid_; }
  std::string out() const { return slurp(out_); }
  // Waits for exit (up to timeout_s, then SIGKILL) and returns the output.
  Output wait(double timeout_s = 60) {
    Output o;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
    o.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    o.out = slurp(out_);
    o.err = slurp(err_);
    return o;
  }
  // Waits until stdout contains `text`; false after timeout_s.
  bool wait_for_output(const std::string& text, double timeout_s) const {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      if (out().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

 private:
  pid_t pid_ = -1;
  std::string out_, err_;
};

Output run(std::vector<std::string> args, double timeout_s = 60) {
  args.insert(args.begin(), kestrel_path());
  return Proc(args).wait(timeout_s);
}

// A stand-in vehicle on DDS for the duration of a test.
class Vehicle {
 public:
  explicit Vehicle(const std::string& name, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {test_vehicle_path(), "--vehicle", name, "--duration", "120"};
    args.insert(args.end(), extra.begin(), extra.end());
    proc_ = std::make_unique<Proc>(args);
  }
  ~Vehicle() {
    if (proc_->pid() > 0) kill(proc_->pid(), SIGTERM);
    proc_->wait(10);
  }

 private:
  std::unique_ptr<Proc> proc_;
};

// ------------------------------------------------------------------ CLI parsing and exit codes

TEST(Cli, HelpListsCommandsAndExitCodes) {
  const Output o = run({"--help"});
  EXPECT_EQ(o.code, kExitOk);
  for (const char* s : {"status", "sim", "takeoff", "land", "hold", "demo", "Exit codes:", "130"}) {
    EXPECT_NE(o.out.find(s), std::string::npos) << s;
  }
}

TEST(Cli, EveryCommandHasHelpAndJson) {
  for (const char* cmd : {"status", "sim", "takeoff", "land", "hold", "demo"}) {
    const Output o = run({cmd, "--help"});
    EXPECT_EQ(o.code, kExitOk) << cmd;
    EXPECT_NE(o.out.find("--json"), std::string::npos) << cmd;
    EXPECT_NE(o.out.find("Exit codes:"), std::string::npos) << cmd;
  }
}

TEST(Cli, UsageErrorsExitWithTwo) {
  const std::vector<std::vector<std::string>> cases = {
      {},                                               // no command
      {"fly"},                                          // unknown command
      {"status", "--bogus"},                            // unknown option
      {"status", "--timeout", "abc"},                   // not a number
      {"status", "--vehicle", "bad name"},              // invalid vehicle name
      {"status", "--timeout", "-1"},                    // out of range
      {"takeoff", "--height", "-1"},                    // out of range
      {"land", "--vehicle", "9lives"},                  // name starts with a digit
      {"sim", "--scenario", "/nonexistent/file.yaml"},  // missing file
      {"demo", "--height", "0.5"},                      // below the airborne threshold
  };
  for (const auto& c : cases) {
    const Output o = run(c);
    std::string joined;
    for (const auto& s : c) joined += s + " ";
    EXPECT_EQ(o.code, kExitUsage) << joined << "\n" << o.err;
    EXPECT_FALSE(o.err.empty()) << joined;
  }
  const Output o = run({"status", "--vehicle", "bad name"});
  EXPECT_NE(o.err.find("vehicle name 'bad name'"), std::string::npos) << o.err;
}

TEST(Cli, NoVehicleIsTimeout) {
  const Output s = run({"status", "--vehicle", "nobody_here", "--timeout", "0.5", "--json"});
  EXPECT_EQ(s.code, kExitTimeout);
  EXPECT_TRUE(s.out.empty());
  EXPECT_NE(s.err.find("nobody_here"), std::string::npos) << s.err;
  const Output c = run({"land", "--vehicle", "nobody_here", "--timeout", "0.5", "--json"});
  EXPECT_EQ(c.code, kExitTimeout);
  const auto j = nlohmann::json::parse(c.out);
  EXPECT_EQ(j["outcome"], "no_vehicle");
  EXPECT_EQ(j["command"], "land");
}

// ------------------------------------------------------------------ status over real DDS

void expect_status_shape(const nlohmann::json& j, const std::string& vehicle) {
  for (const char* key :
       {"vehicle", "stamp_ns", "link_state", "authority", "driver_state", "flight_status",
        "flight_status_code", "battery_pct", "control_device", "control_mode", "mode_switch",
        "broadcast_rate_hz", "setpoint_rate_hz", "estimator_state", "controller_state",
        "firmware_version", "last_error", "uptime_s", "link"}) {
    EXPECT_TRUE(j.contains(key)) << key << " in " << j.dump();
  }
  EXPECT_EQ(j["vehicle"], vehicle);
  EXPECT_EQ(j["link_state"], "up");
  EXPECT_EQ(j["authority"], "obtained");
  EXPECT_EQ(j["flight_status"], "standby");
  EXPECT_EQ(j["flight_status_code"], 1);
  EXPECT_EQ(j["mode_switch"], "F");
  EXPECT_EQ(j["control_device"], "onboard");
  EXPECT_DOUBLE_EQ(j["broadcast_rate_hz"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(j["battery_pct"].get<double>(), 87.0);
  EXPECT_EQ(j["controller_state"], "autopilot_task");
  EXPECT_GE(j["uptime_s"].get<double>(), 0.0);
  ASSERT_TRUE(j["link"].is_object()) << j.dump();
  for (const char* key : {"port", "broadcast_rate_hz", "setpoint_rate_hz", "frames_ok",
                          "frames_sent", "crc16_errors", "crc32_errors", "bytes_discarded",
                          "sequence_gaps", "retransmissions", "ack_timeouts", "last_frame_age_s"}) {
    EXPECT_TRUE(j["link"].contains(key)) << key;
  }
  EXPECT_GT(j["link"]["frames_ok"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(j["link"]["crc16_errors"], 0);
  EXPECT_EQ(j["link"]["port"], "/dev/null");
}

TEST(Status, JsonOfOneVehicle) {
  Vehicle v("gcs_one");
  const Output o = run({"status", "--vehicle", "gcs_one", "--timeout", "10", "--json"});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const auto lines = o.lines();
  ASSERT_EQ(lines.size(), 1u) << o.out;
  expect_status_shape(nlohmann::json::parse(lines[0]), "gcs_one");
}

TEST(Status, EveryVehicleOnTheDomain) {
  Vehicle a("gcs_alpha");
  Vehicle b("gcs_bravo", {"--no-authority"});
  // Discovery runs while the vehicles start; ask until both are listed (bounded).
  std::map<std::string, nlohmann::json> seen;
  for (int attempt = 0; attempt < 5 && !(seen.count("gcs_alpha") && seen.count("gcs_bravo"));
       ++attempt) {
    const Output o = run({"status", "--timeout", "10", "--json"});
    ASSERT_EQ(o.code, kExitOk) << o.err;
    for (const std::string& line : o.lines()) {
      auto j = nlohmann::json::parse(line);
      seen[j["vehicle"].get<std::string>()] = j;
    }
  }
  ASSERT_TRUE(seen.count("gcs_alpha"));
  ASSERT_TRUE(seen.count("gcs_bravo"));
  expect_status_shape(seen["gcs_alpha"], "gcs_alpha");
  EXPECT_EQ(seen["gcs_bravo"]["authority"], "refused");
  EXPECT_EQ(seen["gcs_bravo"]["driver_state"], "authority_refused");

  const Output table = run({"status", "--vehicle", "gcs_bravo", "--timeout", "10"});
  ASSERT_EQ(table.code, kExitOk);
  EXPECT_NE(table.out.find("VEHICLE"), std::string::npos);
  EXPECT_NE(table.out.find("gcs_bravo"), std::string::npos);
  EXPECT_NE(table.out.find("refused"), std::string::npos);
  EXPECT_NE(table.out.find("frames ok"), std::string::npos);
}

TEST(Status, WatchPrintsUpdatesAsJsonLines) {
  Vehicle v("gcs_watch");
  const Output o = run({"status", "--vehicle", "gcs_watch", "--watch", "--timeout", "2", "--json"});
  EXPECT_EQ(o.code, kExitOk) << o.err;
  const auto lines = o.lines();
  ASSERT_GE(lines.size(), 1u);
  for (const std::string& l : lines) EXPECT_EQ(nlohmann::json::parse(l)["vehicle"], "gcs_watch");
}

TEST(Status, JsonOfInvalidValues) {
  kestrel::dds::Sample<kestrel::msgs::VehicleStatus> s;
  s->battery_pct = NAN;
  s->link_state = 9;
  s->control_device = kestrel_msgs_msg_dds__VehicleStatus_Constants_CONTROL_DEVICE_UNKNOWN;
  const auto j = to_json(*s);
  EXPECT_TRUE(j["battery_pct"].is_null());
  EXPECT_EQ(j["link_state"], "unknown(9)");
  EXPECT_EQ(j["control_device"], "unknown");
  EXPECT_EQ(j["vehicle"], "");
  kestrel::msgs::LinkHealth l{};
  l.last_frame_age_ns = -1;
  EXPECT_TRUE(to_json(l)["last_frame_age_s"].is_null());
}

TEST(Names, CommandKindsRoundTrip) {
  for (std::uint8_t k = 1; k <= kestrel_msgs_msg_dds__Command_Constants_KIND_ABORT; ++k) {
    EXPECT_EQ(command_kind_from_name(command_kind_name(k)), k);
  }
  EXPECT_FALSE(command_kind_from_name("fly"));
  EXPECT_EQ(flight_status_name(3), "in_air");
  EXPECT_EQ(ack_state_name(2), "rejected");
}

// ------------------------------------------------------------------ commands with acks

TEST(Commands, TakeoffHoldLandWithAcks) {
  Vehicle v("gcs_cmd");
  const Output rejected = run({"land", "--vehicle", "gcs_cmd", "--timeout", "10", "--json"});
  EXPECT_EQ(rejected.code, kExitRejected) << rejected.err;
  auto j = nlohmann::json::parse(rejected.out);
  EXPECT_EQ(j["outcome"], "rejected");
  EXPECT_EQ(j["reason"], "not in the air");
  EXPECT_GT(j["request_id"].get<std::uint64_t>(), 0u);

  const Output up = run({"takeoff", "--vehicle", "gcs_cmd", "--height", "1.0", "--wait",
                         "--timeout", "20", "--json"});
  ASSERT_EQ(up.code, kExitOk) << up.err;
  j = nlohmann::json::parse(up.out);
  EXPECT_EQ(j["outcome"], "done");
  ASSERT_EQ(j["acks"].size(), 2u);
  EXPECT_EQ(j["acks"][0]["state"], "accepted");
  EXPECT_EQ(j["acks"][1]["state"], "done");

  const Output hold = run({"hold", "--vehicle", "gcs_cmd", "--timeout", "10"});
  EXPECT_EQ(hold.code, kExitOk) << hold.err;
  EXPECT_NE(hold.out.find("gcs_cmd hold: accepted"), std::string::npos) << hold.out;

  const Output down = run({"land", "--vehicle", "gcs_cmd", "--wait", "--timeout", "20", "--json"});
  EXPECT_EQ(down.code, kExitOk) << down.err;
  EXPECT_EQ(nlohmann::json::parse(down.out)["outcome"], "done");
}

TEST(Commands, NoAckIsTimeout) {
  Vehicle v("gcs_mute", {"--ignore-commands"});
  const Output o = run({"takeoff", "--vehicle", "gcs_mute", "--timeout", "3", "--json"});
  EXPECT_EQ(o.code, kExitTimeout) << o.err;
  EXPECT_EQ(nlohmann::json::parse(o.out)["outcome"], "timeout");
}

// ------------------------------------------------------------------ sim and demo process handling

// A folder with stand-ins for kestrel-sim and kestreld (tests/gcs/fake_*.sh).
class FakeBin {
 public:
  FakeBin() {
    dir_ = fs::temp_directory_path() / ("kestrel_fake_bin_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    const fs::path src = fs::path(KESTREL_SOURCE_DIR) / "tests" / "gcs";
    fs::copy_file(src / "fake_kestrel_sim.sh", dir_ / "kestrel-sim",
                  fs::copy_options::overwrite_existing);
    fs::copy_file(src / "fake_kestreld.sh", dir_ / "kestreld",
                  fs::copy_options::overwrite_existing);
    ::setenv("FAKE_TEST_VEHICLE", test_vehicle_path().c_str(), 1);
  }
  ~FakeBin() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
    ::unsetenv("FAKE_SIM_EXIT");
    ::unsetenv("FAKE_DAEMON_EXIT");
  }
  std::string dir() const { return dir_.string(); }

 private:
  fs::path dir_;
};

TEST(Sim, StartsBothAndStopsCleanlyOnSigint) {
  FakeBin bin;
  Proc sim({kestrel_path(), "sim", "--bin-dir", bin.dir(), "--vehicle", "gcs_sim", "--seed", "7",
            "--json"});
  ASSERT_TRUE(sim.wait_for_output("\"running\"", 20)) << sim.out();
  // The daemon stand-in is up: its status is visible.
  const Output st = run({"status", "--vehicle", "gcs_sim", "--timeout", "10", "--json"});
  EXPECT_EQ(st.code, kExitOk) << st.err;
  kill(sim.pid(), SIGINT);
  const Output o = sim.wait(30);
  EXPECT_EQ(o.code, kExitOk) << o.out << o.err;
  std::vector<nlohmann::json> events;
  for (const auto& l : o.lines()) events.push_back(nlohmann::json::parse(l));
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events.front()["event"], "running");
  EXPECT_EQ(events.back()["event"], "stopped");
  EXPECT_EQ(events.back()["detail"], "cleanly");
  const std::string run_dir = events.front()["run_dir"];
  EXPECT_EQ(events.front()["pty_link"], run_dir + "/n1");
}

TEST(Sim, ReportsChildThatDies) {
  FakeBin bin;
  ::setenv("FAKE_DAEMON_EXIT", "4", 1);
  const Output o = run({"sim", "--bin-dir", bin.dir(), "--vehicle", "gcs_die", "--json"}, 30);
  EXPECT_EQ(o.code, kExitChildFailed) << o.out << o.err;
  EXPECT_NE(o.out.find("kestreld exited with status 4"), std::string::npos) << o.out;
}

TEST(Sim, MissingProgramsAreReported) {
  const fs::path empty =
      fs::temp_directory_path() / ("kestrel_empty_bin_" + std::to_string(getpid()));
  fs::create_directories(empty);
  const Output o = run({"sim", "--bin-dir", empty.string(), "--json"}, 30);
  EXPECT_EQ(o.code, kExitChildFailed);
  EXPECT_NE(o.out.find("cannot start kestrel-sim"), std::string::npos) << o.out;
  const Output d = run({"demo", "--bin-dir", empty.string(), "--json"}, 30);
  EXPECT_EQ(d.code, kExitChildFailed);
  EXPECT_EQ(nlohmann::json::parse(d.out)["failed_step"], "start");
  fs::remove_all(empty);
}

TEST(Demo, TakeoffHoldLandAgainstStandIns) {
  FakeBin bin;
  const Output o =
      run({"demo", "--bin-dir", bin.dir(), "--vehicle", "gcs_demo", "--hold", "1", "--json"}, 120);
  ASSERT_EQ(o.code, kExitOk) << o.out << o.err;
  const auto j = nlohmann::json::parse(o.out);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_NEAR(j["max_height_m"].get<double>(), 1.2, 1e-6);  // the default take-off height
  EXPECT_GE(j["hold_s"].get<double>(), 1.0);
  EXPECT_GT(j["autopilot_samples"].get<std::uint64_t>(), 0u);
  EXPECT_DOUBLE_EQ(j["reported_broadcast_rate_hz"].get<double>(), 50.0);
  EXPECT_FALSE(fs::exists(j["run_dir"].get<std::string>()));  // logs removed after success
}

TEST(Demo, FailsWithReasonWithoutAuthority) {
  Vehicle v("gcs_noauth", {"--no-authority"});
  const Output o =
      run({"demo", "--attach", "--vehicle", "gcs_noauth", "--ready-timeout", "2", "--json"}, 60);
  EXPECT_EQ(o.code, kExitTimeout) << o.out << o.err;
  const auto j = nlohmann::json::parse(o.out);
  EXPECT_FALSE(j["ok"].get<bool>());
  EXPECT_EQ(j["failed_step"], "ready");
  EXPECT_NE(j["failure"].get<std::string>().find("authority refused"), std::string::npos)
      << j.dump();
}

}  // namespace
