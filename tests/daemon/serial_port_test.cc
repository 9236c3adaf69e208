// SerialPort against a real pseudo-terminal (openpty): the simulator's side is the master.
#include "daemon/serial/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace kestrel::daemon {
namespace {

// One pty pair; the test plays the simulator on the master side.
class Pty {
 public:
  Pty() {
    char name[256] = {};
    if (::openpty(&master_, &slave_, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    slave_path_ = name;
    // Raw master side so that bytes pass unchanged in both directions.
    struct termios tio {};
    ::tcgetattr(slave_, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave_, TCSANOW, &tio);
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() {
    close_master();
    if (slave_ >= 0) ::close(slave_);
  }
  // The test keeps its own slave fd open only until the port has opened the path, so that a
  // hang-up is seen once the master closes.
  void close_slave() {
    if (slave_ >= 0) ::close(slave_);
    slave_ = -1;
  }
  void close_master() {
    if (master_ >= 0) ::close(master_);
    master_ = -1;
  }
  int master() const { return master_; }
  const std::string& slave_path() const { return slave_path_; }

  // Reads everything the master can get within `timeout_ms`.
  std::vector<uint8_t> read_master(size_t want, int timeout_ms = 1000) {
    std::vector<uint8_t> out;
    while (out.size() < want) {
      struct pollfd pfd {master_, POLLIN, 0};
      if (::poll(&pfd, 1, timeout_ms) <= 0) break;
      uint8_t buf[4096];
      const ssize_t n = ::read(master_, buf, sizeof(buf));
      if (n <= 0) break;
      out.insert(out.end(), buf, buf + n);
    }
    return out;
  }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

std::vector<uint8_t> pattern(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + i * 7);
  return v;
}

TEST(SerialPort, OpenMissingPathNamesThePath) {
  try {
    SerialPort::open("/nonexistent/ttyKESTREL0");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyKESTREL0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
}

TEST(SerialPort, OpenRegularFileIsNotATerminal) {
  char path[] = "/tmp/kestrel-serial-test-XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  try {
    SerialPort::open(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a terminal"), std::string::npos) << e.what();
  }
  ::unlink(path);
}

TEST(SerialPort, InvalidOptionsAreRejected) {
  SerialOptions options;
  EXPECT_THROW(options.validate(), std::invalid_argument);  // empty path
  options.path = "/dev/null";
  options.baud = 0;
  EXPECT_THROW(options.validate(), std::invalid_argument);
}

TEST(SerialPort, ConfiguresRaw8N1At921600) {
  Pty pty;
  SerialPort port = SerialPort::open(pty.slave_path(), 921600);
  struct termios tio {};
  ASSERT_EQ(::tcgetattr(port.fd(), &tio), 0);
  EXPECT_EQ(::cfgetispeed(&tio), static_cast<speed_t>(B921600));
  EXPECT_EQ(::cfgetospeed(&tio), static_cast<speed_t>(B921600));
  EXPECT_EQ(tio.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(tio.c_cflag & (PARENB | CSTOPB), 0u);
  EXPECT_EQ(tio.c_lflag & (ICANON | ECHO | ISIG), 0u);
  EXPECT_EQ(tio.c_iflag & (IXON | ICRNL), 0u);
  EXPECT_EQ(tio.c_oflag & OPOST, 0u);
  const int flags = ::fcntl(port.fd(), F_GETFL);
  EXPECT_NE(flags & O_NONBLOCK, 0);
  EXPECT_NE(::fcntl(port.fd(), F_GETFD) & FD_CLOEXEC, 0);
}

TEST(SerialPort, NonStandardBaudGoesThroughTermios2) {
  Pty pty;
  // 250000 has no B* constant: it must be set with BOTHER and not fail.
  EXPECT_NO_THROW(SerialPort::open(pty.slave_path(), 250000));
}

TEST(SerialPort, ReadIsNonBlockingAndCountsBytes) {
  Pty pty;
  SerialPort port = SerialPort::open(pty.slave_path());
  std::vector<uint8_t> buf(4096);
  // Nothing sent yet: returns at once with nothing.
  EXPECT_FALSE(port.wait_readable(0));
  EXPECT_EQ(port.read_available(buf), 0u);
  EXPECT_FALSE(port.hung_up());

  // Includes bytes a cooked tty would translate or act on (CR, ^C, ^S, ^D, 0xFF).
  std::vector<uint8_t> sent = pattern(1000, 3);
  sent[0] = '\r';
  sent[1] = 0x03;
  sent[2] = 0x13;
  sent[3] = 0x04;
  sent[4] = 0xFF;
  ASSERT_EQ(::write(pty.master(), sent.data(), sent.size()), static_cast<ssize_t>(sent.size()));
  std::vector<uint8_t> got;
  while (got.size() < sent.size()) {
    ASSERT_TRUE(port.wait_readable(1'000'000'000)) << "timed out after " << got.size() << " bytes";
    const size_t n = port.read_available(buf);
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  EXPECT_EQ(got, sent);
  EXPECT_EQ(port.rx_bytes_total(), sent.size());
  EXPECT_EQ(port.read_available(buf), 0u);
  EXPECT_EQ(port.stats().read_errors, 0u);
}

TEST(SerialPort, WriteReachesTheMasterAndCountsBytes) {
  Pty pty;
  SerialPort port = SerialPort::open(pty.slave_path());
  const std::vector<uint8_t> a = pattern(35, 1);
  const std::vector<uint8_t> b = pattern(142, 9);
  EXPECT_EQ(port.write_all(a), WriteResult::kWritten);
  EXPECT_EQ(port.write_all(b), WriteResult::kWritten);
  EXPECT_EQ(port.tx_bytes_total(), a.size() + b.size());
  std::vector<uint8_t> expect = a;
  expect.insert(expect.end(), b.begin(), b.end());
  EXPECT_EQ(pty.read_master(expect.size()), expect);
}

TEST(SerialPort, FullTtyQueuesThenDropsWithoutBlocking) {
  Pty pty;
  SerialOptions options;
  options.path = pty.slave_path();
  options.tx_queue_limit_bytes = 1024;
  options.write_poll_timeout_ns = 0;  // never wait: the test itself is the slow reader
  SerialPort port = SerialPort::open(options);
  // Nobody reads the master: the kernel buffers fill, then the queue, then messages drop.
  const std::vector<uint8_t> msg = pattern(100, 5);
  int written = 0, queued = 0, dropped = 0;
  for (int i = 0; i < 5000 && dropped < 10; ++i) {
    switch (port.write_all(msg)) {
      case WriteResult::kWritten: ++written; break;
      case WriteResult::kQueued: ++queued; break;
      case WriteResult::kDropped: ++dropped; break;
      case WriteResult::kError: FAIL() << port.last_error();
    }
  }
  EXPECT_GT(written, 0);
  EXPECT_GT(queued, 0);
  EXPECT_EQ(dropped, 10);
  EXPECT_EQ(port.stats().tx_dropped_messages, 10u);
  EXPECT_EQ(port.stats().tx_dropped_bytes, 10u * msg.size());
  EXPECT_GT(port.stats().tx_would_block, 0u);
  // The queue may exceed the limit only by the remainder of one started message.
  EXPECT_LE(port.stats().tx_queue_peak_bytes, options.tx_queue_limit_bytes + msg.size());
  const uint64_t accepted = static_cast<uint64_t>(written + queued) * msg.size();
  EXPECT_EQ(port.tx_bytes_total() + port.stats().tx_queued_bytes, accepted);

  // Now the simulator reads: the master receives whole messages only, in order, and flush()
  // empties the queue.
  std::vector<uint8_t> got;
  for (int round = 0; round < 1000 && got.size() < accepted; ++round) {
    std::vector<uint8_t> part = pty.read_master(accepted - got.size(), 50);
    got.insert(got.end(), part.begin(), part.end());
    port.flush(1'000'000);
  }
  EXPECT_TRUE(port.flush(0));
  ASSERT_EQ(got.size(), accepted);
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i], msg[i % msg.size()]) << "byte " << i;
  }
  EXPECT_EQ(port.tx_bytes_total(), accepted);
  EXPECT_EQ(port.stats().tx_queued_bytes, 0u);
}

TEST(SerialPort, MasterClosingIsAHangUpNotACrash) {
  Pty pty;
  SerialPort port = SerialPort::open(pty.slave_path());
  pty.close_slave();
  pty.close_master();
  EXPECT_TRUE(port.wait_readable(1'000'000'000));
  std::vector<uint8_t> buf(64);
  EXPECT_EQ(port.read_available(buf), 0u);
  EXPECT_TRUE(port.hung_up());
  EXPECT_NE(port.last_error().find(pty.slave_path()), std::string::npos) << port.last_error();
  EXPECT_EQ(port.write_all(pattern(10, 0)), WriteResult::kError);
}

TEST(SerialPort, MoveKeepsTheDeviceOpen) {
  Pty pty;
  SerialPort a = SerialPort::open(pty.slave_path());
  SerialPort b = std::move(a);
  EXPECT_EQ(a.fd(), -1);
  EXPECT_EQ(b.write_all(pattern(4, 0)), WriteResult::kWritten);
  EXPECT_EQ(pty.read_master(4), pattern(4, 0));
}

}  // namespace
}  // namespace kestrel::daemon
