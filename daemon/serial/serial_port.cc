#include "daemon/serial/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "common/time/clock.h"

namespace kestrel::daemon {
namespace {

std::string errno_text(int err) { return std::string(std::strerror(err)); }

// The standard termios speeds; a rate not listed here goes through termios2/BOTHER.
speed_t standard_speed(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
#ifdef B921600
    case 921600: return B921600;
#endif
#ifdef B1000000
    case 1000000: return B1000000;
#endif
#ifdef B2000000
    case 2000000: return B2000000;
#endif
    default: return B0;
  }
}

int poll_timeout_ms(int64_t timeout_ns) {
  if (timeout_ns < 0) return -1;
  // Round up so that a short positive timeout waits at least 1 ms rather than not at all.
  const int64_t ms = (timeout_ns + time::kNsPerMs - 1) / time::kNsPerMs;
  return static_cast<int>(std::min<int64_t>(ms, 1'000'000));
}

}  // namespace

void SerialOptions::validate() const {
  if (path.empty()) throw std::invalid_argument("serial options: path is empty");
  if (baud <= 0) throw std::invalid_argument("serial options: baud must be > 0, got " + std::to_string(baud));
  if (tx_queue_limit_bytes == 0) throw std::invalid_argument("serial options: tx_queue_limit_bytes must be > 0");
  if (write_poll_timeout_ns < 0) throw std::invalid_argument("serial options: write_poll_timeout_ns must be >= 0");
}

SerialPort SerialPort::open(const std::string& path, int baud) {
  SerialOptions options;
  options.path = path;
  options.baud = baud;
  return open(options);
}

SerialPort SerialPort::open(const SerialOptions& options) {
  options.validate();
  const std::string& path = options.path;
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw std::runtime_error("serial " + path + ": cannot open: " + errno_text(err));
  }
  // From here on the port owns the fd, so every throw below closes it.
  SerialPort port(fd, options);
  auto fail_open = [&](const std::string& step) {
    const int err = errno;
    throw std::runtime_error("serial " + path + ": " + step + ": " + errno_text(err));
  };
  if (!::isatty(fd)) fail_open("not a terminal");
  if (options.exclusive && ::ioctl(fd, TIOCEXCL) != 0) fail_open("cannot lock exclusively (TIOCEXCL)");

  struct termios tio {};
  if (::tcgetattr(fd, &tio) != 0) fail_open("tcgetattr failed");
  ::cfmakeraw(&tio);  // no echo, no line discipline, no translation, 8 data bits
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);  // 8N1, no flow control
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  // VMIN 1 / VTIME 0 with O_NONBLOCK: "no data" is EAGAIN and a read of 0 means the other side
  // hung up (with VMIN 0 both would read as 0).
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  const speed_t speed = standard_speed(options.baud);
  if (speed != B0) {
    if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) fail_open("cannot set baud rate");
  }
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) fail_open("tcsetattr failed");
  if (speed == B0) {
    const int err = detail::set_custom_baud(fd, options.baud);
    if (err != 0) {
      throw std::runtime_error("serial " + path + ": cannot set baud rate " + std::to_string(options.baud) +
                               " (termios2/BOTHER): " + errno_text(err));
    }
  }
  if (options.flush_on_open) ::tcflush(fd, TCIOFLUSH);  // drop what was buffered before the open
  return port;
}

SerialPort::SerialPort(int fd, SerialOptions options)
    : fd_(fd), path_(options.path), options_(std::move(options)) {}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      options_(std::move(other.options_)),
      stats_(other.stats_),
      tx_queue_(std::move(other.tx_queue_)),
      hung_up_(other.hung_up_),
      last_error_(std::move(other.last_error_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close_fd();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    options_ = std::move(other.options_);
    stats_ = other.stats_;
    tx_queue_ = std::move(other.tx_queue_);
    hung_up_ = other.hung_up_;
    last_error_ = std::move(other.last_error_);
  }
  return *this;
}

SerialPort::~SerialPort() { close_fd(); }

void SerialPort::close_fd() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

void SerialPort::fail(const std::string& what, int err) {
  last_error_ = "serial " + path_ + ": " + what + (err != 0 ? ": " + errno_text(err) : std::string());
}

size_t SerialPort::read_available(std::span<uint8_t> buffer) {
  if (fd_ < 0 || hung_up_ || buffer.empty()) return 0;
  size_t total = 0;
  while (total < buffer.size()) {
    const ssize_t n = ::read(fd_, buffer.data() + total, buffer.size() - total);
    if (n > 0) {
      total += static_cast<size_t>(n);
      continue;
    }
    if (n == 0) {  // VMIN 1 + O_NONBLOCK: 0 is end of file, the other side is gone
      hung_up_ = true;
      fail("device hung up (end of file)", 0);
      break;
    }
    const int err = errno;
    if (err == EINTR) continue;
    if (err == EAGAIN || err == EWOULDBLOCK) break;
    ++stats_.read_errors;
    if (err == EIO || err == ENXIO || err == ENODEV) hung_up_ = true;
    fail("read failed", err);
    break;
  }
  stats_.rx_bytes += total;
  return total;
}

long SerialPort::write_some(const uint8_t* data, size_t size) {
  size_t written = 0;
  while (written < size) {
    const ssize_t n = ::write(fd_, data + written, size - written);
    if (n > 0) {
      written += static_cast<size_t>(n);
      continue;
    }
    const int err = errno;
    if (n < 0 && err == EINTR) continue;
    if (n == 0 || err == EAGAIN || err == EWOULDBLOCK) {
      ++stats_.tx_would_block;
      break;
    }
    ++stats_.write_errors;
    if (err == EIO || err == ENXIO || err == ENODEV || err == EPIPE) hung_up_ = true;
    fail("write failed", err);
    stats_.tx_bytes += written;
    return -1;
  }
  stats_.tx_bytes += written;
  return static_cast<long>(written);
}

bool SerialPort::drain_queue() {
  uint8_t chunk[512];
  while (!tx_queue_.empty()) {
    const size_t n = std::min(tx_queue_.size(), sizeof(chunk));
    std::copy_n(tx_queue_.begin(), n, chunk);
    const long written = write_some(chunk, n);
    if (written < 0) return false;
    tx_queue_.erase(tx_queue_.begin(), tx_queue_.begin() + written);
    if (static_cast<size_t>(written) < n) break;  // the tty is full
  }
  stats_.tx_queued_bytes = tx_queue_.size();
  return true;
}

bool SerialPort::wait_writable(int64_t timeout_ns) const {
  struct pollfd pfd {fd_, POLLOUT, 0};
  int rc;
  do {
    rc = ::poll(&pfd, 1, poll_timeout_ms(timeout_ns));
  } while (rc < 0 && errno == EINTR);
  return rc > 0 && (pfd.revents & POLLOUT) != 0;
}

WriteResult SerialPort::write_all(std::span<const uint8_t> bytes) {
  if (fd_ < 0 || hung_up_) return WriteResult::kError;
  if (bytes.empty()) return tx_queue_.empty() ? WriteResult::kWritten : WriteResult::kQueued;
  // Older bytes first: a message never overtakes the queue.
  if (!drain_queue()) return WriteResult::kError;
  if (!tx_queue_.empty() && options_.write_poll_timeout_ns > 0 && wait_writable(options_.write_poll_timeout_ns)) {
    if (!drain_queue()) return WriteResult::kError;
  }
  size_t offset = 0;
  if (tx_queue_.empty()) {
    const long written = write_some(bytes.data(), bytes.size());
    if (written < 0) return WriteResult::kError;
    offset = static_cast<size_t>(written);
    if (offset < bytes.size() && options_.write_poll_timeout_ns > 0 && wait_writable(options_.write_poll_timeout_ns)) {
      const long more = write_some(bytes.data() + offset, bytes.size() - offset);
      if (more < 0) return WriteResult::kError;
      offset += static_cast<size_t>(more);
    }
    if (offset == bytes.size()) return WriteResult::kWritten;
  }
  const size_t rest = bytes.size() - offset;
  if (offset == 0 && tx_queue_.size() + rest > options_.tx_queue_limit_bytes) {
    // Nothing of this message went out: drop it whole.
    ++stats_.tx_dropped_messages;
    stats_.tx_dropped_bytes += rest;
    return WriteResult::kDropped;
  }
  // A started message is always completed (a partial frame would corrupt the stream), even if
  // that exceeds the limit by up to one message.
  tx_queue_.insert(tx_queue_.end(), bytes.begin() + static_cast<std::ptrdiff_t>(offset), bytes.end());
  stats_.tx_queued_bytes = tx_queue_.size();
  stats_.tx_queue_peak_bytes = std::max(stats_.tx_queue_peak_bytes, tx_queue_.size());
  return WriteResult::kQueued;
}

bool SerialPort::flush(int64_t timeout_ns) {
  if (fd_ < 0 || hung_up_) return false;
  const int64_t deadline_ns = time::monotonic_ns() + std::max<int64_t>(timeout_ns, 0);
  while (true) {
    if (!drain_queue()) return false;
    if (tx_queue_.empty()) return true;
    const int64_t left_ns = deadline_ns - time::monotonic_ns();
    if (left_ns <= 0 || !wait_writable(left_ns)) return tx_queue_.empty();
  }
}

bool SerialPort::wait_readable(int64_t timeout_ns) const {
  if (fd_ < 0) return false;
  if (hung_up_) return true;
  struct pollfd pfd {fd_, POLLIN, 0};
  int rc;
  do {
    rc = ::poll(&pfd, 1, timeout_ns == 0 ? 0 : poll_timeout_ms(timeout_ns));
  } while (rc < 0 && errno == EINTR);
  return rc > 0 && (pfd.revents & (POLLIN | POLLHUP | POLLERR)) != 0;
}

}  // namespace kestrel::daemon
