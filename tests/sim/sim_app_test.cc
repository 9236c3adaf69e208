// kestrel-sim as a program: the real binary, a real pty, the real control socket and the real
// lockstep channel; frames decoded with the common/n1 codec.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "common/time/lockstep.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
constexpr auto kGuard = 20s;  // failure guard only; nothing asserts on speed

// A scratch folder per test.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("kestrel-sim-app-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

class SimProcess {
 public:
  explicit SimProcess(std::vector<std::string> args, const fs::path& log) {
    args.insert(args.begin(), std::string(KESTREL_BIN_DIR) + "/kestrel-sim");
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~SimProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  /// SIGTERM and the exit status.
  int terminate() {
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  bool alive() const { return pid_ > 0 && waitpid(pid_, nullptr, WNOHANG) == 0; }

 private:
  pid_t pid_ = -1;
};

bool wait_for_path(const fs::path& p, const SimProcess& sim) {
  const auto deadline = std::chrono::steady_clock::now() + kGuard;
  std::error_code ec;
  while (!fs::exists(p, ec)) {
    if (std::chrono::steady_clock::now() > deadline || !sim.alive()) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

int open_serial(const fs::path& link) {
  const int fd = ::open(link.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  termios tio{};
  tcgetattr(fd, &tio);
  cfmakeraw(&tio);
  tcsetattr(fd, TCSANOW, &tio);
  return fd;
}

// Line-based JSON requests on the control socket.
class ControlClient {
 public:
  explicit ControlClient(const fs::path& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~ControlClient() { ::close(fd_); }
  bool connected() const { return connected_; }
  nlohmann::json request(const std::string& line) {
    const std::string msg = line + "\n";
    if (::send(fd_, msg.data(), msg.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(msg.size())) return {};
    std::string in;
    char buf[4096];
    while (in.find('\n') == std::string::npos) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 10000) <= 0) return {};
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return {};
      in.append(buf, static_cast<size_t>(n));
    }
    return nlohmann::json::parse(in.substr(0, in.find('\n')));
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// Reads the serial line and decodes frames.
struct SerialReader {
  explicit SerialReader(int serial_fd) : fd(serial_fd) {}
  int fd;
  kestrel::n1::StreamDecoder decoder{kestrel::n1::DecoderOptions{}};
  uint64_t bytes = 0;
  std::vector<kestrel::n1::Frame> frames;

  void read_available() {
    uint8_t buf[4096];
    while (true) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) break;
      bytes += static_cast<uint64_t>(n);
      for (auto& f : decoder.feed(std::span<const uint8_t>(buf, static_cast<size_t>(n)))) {
        frames.push_back(std::move(f));
      }
    }
  }
  void wait_and_read(int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, timeout_ms);
    read_available();
  }
  std::vector<kestrel::n1::Broadcast> broadcasts() const {
    std::vector<kestrel::n1::Broadcast> out;
    for (const auto& f : frames) {
      if (f.header.ack) continue;
      auto b = kestrel::n1::decode_broadcast(f.data, kestrel::n1::BroadcastLayout::kM100);
      if (b) out.push_back(*b);
    }
    return out;
  }
};

void send_frame(int fd, uint8_t session, uint16_t seq, const kestrel::n1::DataBuffer& data) {
  auto frame = kestrel::n1::encode_frame({session, false, seq}, data.bytes());
  ASSERT_TRUE(frame.ok()) << frame.message();
  ASSERT_EQ(::write(fd, frame->data(), frame->size()), static_cast<ssize_t>(frame->size()));
}

TEST(KestrelSim, RealTimeBroadcastsAt50HzAndTheModeSwitchFlips) {
  const fs::path dir = scratch("rt");
  const fs::path link = dir / "n1", ctl = dir / "ctl";
  SimProcess sim({"--pty-link", link, "--control", ctl, "--vehicle", "apptest", "--seed", "3"},
                 dir / "sim.log");
  ASSERT_TRUE(wait_for_path(link, sim)) << "no pty link; log in " << dir;
  ASSERT_TRUE(wait_for_path(ctl, sim));
  SerialReader serial(open_serial(link));
  ASSERT_GE(serial.fd, 0);

  // GIVEN the broadcast frequency set to 50 Hz for every item (session 2, acknowledged)
  send_frame(serial.fd, 2, 7,
             kestrel::n1::encoded(kestrel::n1::SetBroadcastFrequencyRequest::all(kestrel::n1::BroadcastRate::k50Hz)));
  bool acked = false;
  const auto deadline = std::chrono::steady_clock::now() + kGuard;
  while (!acked && std::chrono::steady_clock::now() < deadline) {
    serial.wait_and_read(100);
    for (const auto& f : serial.frames) acked |= f.header.ack && f.header.session == 2 && f.header.seq == 7;
  }
  ASSERT_TRUE(acked);
  serial.frames.clear();
  // WHEN 60 broadcasts have arrived
  while (serial.broadcasts().size() < 60 && std::chrono::steady_clock::now() < deadline) serial.wait_and_read(100);
  const auto b = serial.broadcasts();
  ASSERT_GE(b.size(), 60u);
  // THEN they carry all 12 items, 142 bytes per frame, 8 ticks of 1/400 s apart (50 Hz)
  for (size_t i = 1; i < b.size(); ++i) {
    ASSERT_TRUE(b[i].time && b[i - 1].time);
    EXPECT_EQ(b[i].time->ticks_400hz - b[i - 1].time->ticks_400hz, 8u) << i;
    EXPECT_EQ(b[i].presence(), kestrel::n1::kBroadcastAllItems);
  }
  for (const auto& f : serial.frames) {
    if (!f.header.ack) {
      EXPECT_EQ(f.bytes.size(), 142u);
    }
  }
  EXPECT_EQ(b.back().remote_control->mode, 8000);  // mode F
  EXPECT_EQ(*b.back().flight_status, 1);           // standby on the floor

  // WHEN the mode switch goes to P through the control socket
  ControlClient control(ctl);
  ASSERT_TRUE(control.connected());
  const auto reply = control.request("mode P");
  EXPECT_EQ(reply.value("ok", false), true) << reply.dump();
  EXPECT_EQ(reply.value("mode_switch", ""), "P");
  // THEN the remote-control item reports mode P (-8000) and status agrees
  serial.frames.clear();
  while (serial.broadcasts().size() < 5 && std::chrono::steady_clock::now() < deadline) serial.wait_and_read(100);
  ASSERT_FALSE(serial.broadcasts().empty());
  EXPECT_EQ(serial.broadcasts().back().remote_control->mode, -8000);
  const auto status = control.request("status");
  EXPECT_EQ(status.value("mode_switch", ""), "P");
  EXPECT_EQ(status.value("vehicle", ""), "apptest");
  EXPECT_EQ(status.value("seed", 0), 3);
  EXPECT_EQ(status["position_w_m"].size(), 3u);
  EXPECT_GT(status.value("sim_time_s", 0.0), 0.0);
  EXPECT_EQ(control.request("mode X").value("ok", true), false);
  EXPECT_EQ(control.request("wind fan").value("ok", false), true);
  EXPECT_EQ(control.request("status")["wind"].value("preset", ""), "fan");
  EXPECT_EQ(control.request("fly").value("ok", true), false);

  // AND SIGTERM stops it cleanly: exit 0, symlink and socket removed
  ::close(serial.fd);
  EXPECT_EQ(sim.terminate(), 0);
  std::error_code ec;
  EXPECT_FALSE(fs::exists(fs::symlink_status(link, ec)));
  EXPECT_FALSE(fs::exists(fs::symlink_status(ctl, ec)));
  fs::remove_all(dir);
}

// Runs kestrel-sim in lockstep for `seconds` of simulated time as its consumer and returns the
// broadcasts received.
std::vector<kestrel::n1::Broadcast> lockstep_run(const std::string& name, int seconds, uint64_t seed,
                                                 std::vector<int>* per_second = nullptr) {
  const fs::path dir = scratch(name);
  const fs::path link = dir / "n1", ls = dir / "lockstep";
  SimProcess sim({"--pty-link", link, "--lockstep", ls, "--vehicle", name, "--seed", std::to_string(seed),
                  "--scenario", std::string(KESTREL_SOURCE_DIR) + "/sim/scenarios/outdoor_wind.yaml"},
                 dir / "sim.log");
  EXPECT_TRUE(wait_for_path(link, sim));
  EXPECT_TRUE(wait_for_path(ls, sim));
  SerialReader serial(open_serial(link));
  kestrel::time::LockstepClock clock(ls);
  const int64_t t0 = clock.now_ns();
  constexpr int64_t kPeriodNs = 20'000'000;  // a 50 Hz consumer like kestreld
  size_t counted = 0;
  for (int64_t t = t0 + kPeriodNs; t <= t0 + seconds * kestrel::time::kNsPerS; t += kPeriodNs) {
    if (!clock.sleep_until_ns(t)) break;
    const uint64_t expected = clock.expected_rx_bytes(kestrel::time::LockstepStream::kN1Serial);
    const auto deadline = std::chrono::steady_clock::now() + kGuard;
    while (serial.bytes < expected && std::chrono::steady_clock::now() < deadline) serial.wait_and_read(20);
    EXPECT_EQ(serial.bytes, expected);
    if (per_second && (t - t0) % kestrel::time::kNsPerS == 0) {
      const size_t n = serial.broadcasts().size();
      per_second->push_back(static_cast<int>(n - counted));
      counted = n;
    }
  }
  const auto out = serial.broadcasts();
  ::close(serial.fd);
  EXPECT_EQ(sim.terminate(), 0);
  std::error_code ec;
  EXPECT_FALSE(fs::exists(ls, ec));
  fs::remove_all(dir);
  return out;
}

TEST(KestrelSim, LockstepDeliversExactly50BroadcastsPerSimulatedSecond) {
  std::vector<int> per_second;
  const auto b = lockstep_run("lockstep", 3, 5, &per_second);
  EXPECT_EQ(per_second, (std::vector<int>{50, 50, 50}));
  ASSERT_FALSE(b.empty());
  for (size_t i = 1; i < b.size(); ++i) EXPECT_EQ(b[i].time->ticks_400hz - b[i - 1].time->ticks_400hz, 8u);
}

TEST(KestrelSim, LockstepSameSeedSameTelemetry) {
  auto a = lockstep_run("same-a", 2, 9), b = lockstep_run("same-b", 2, 9), c = lockstep_run("other", 2, 10);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (size_t i = 0; i < a.size(); ++i) {
    // The time item's ns field follows the start's wall time; everything else is the flight.
    a[i].time.reset();
    b[i].time.reset();
    EXPECT_EQ(a[i], b[i]) << i;
  }
  ASSERT_EQ(a.size(), c.size());
  c.back().time.reset();
  EXPECT_NE(a.back().acceleration, c.back().acceleration);  // other seed, other sensor noise
}

}  // namespace
