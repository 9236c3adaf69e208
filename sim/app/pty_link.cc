#include "sim/app/pty_link.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace kestrel::sim {

namespace {
[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("pty: " + what + ": " + std::strerror(errno));
}
}  // namespace

PtyLink::PtyLink(const std::string& link_path) : link_path_(link_path) {
  master_fd_ = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_fd_ < 0) fail("posix_openpt");
  if (grantpt(master_fd_) != 0) fail("grantpt");
  if (unlockpt(master_fd_) != 0) fail("unlockpt");
  char name[128];
  if (ptsname_r(master_fd_, name, sizeof name) != 0) fail("ptsname_r");
  slave_path_ = name;
  slave_fd_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (slave_fd_ < 0) fail("open " + slave_path_);
  termios tio{};
  if (tcgetattr(slave_fd_, &tio) != 0) fail("tcgetattr " + slave_path_);
  cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  if (cfsetispeed(&tio, B921600) != 0 || cfsetospeed(&tio, B921600) != 0) fail("cfsetspeed 921600");
  if (tcsetattr(slave_fd_, TCSANOW, &tio) != 0) fail("tcsetattr " + slave_path_);
  // The master side: raw too (no echo processing on our side of the line), non-blocking.
  termios mtio{};
  if (tcgetattr(master_fd_, &mtio) == 0) {
    cfmakeraw(&mtio);
    tcsetattr(master_fd_, TCSANOW, &mtio);
  }
  const int flags = fcntl(master_fd_, F_GETFL);
  if (flags < 0 || fcntl(master_fd_, F_SETFL, flags | O_NONBLOCK) != 0) fail("fcntl O_NONBLOCK");

  struct stat st{};
  if (lstat(link_path_.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) {
      errno = EEXIST;
      fail("refusing to replace " + link_path_ + " (not a symlink)");
    }
    ::unlink(link_path_.c_str());
  }
  if (::symlink(slave_path_.c_str(), link_path_.c_str()) != 0) {
    fail("symlink " + link_path_ + " -> " + slave_path_);
  }
}

PtyLink::~PtyLink() {
  char target[256];
  const ssize_t n = ::readlink(link_path_.c_str(), target, sizeof target - 1);
  if (n > 0 && slave_path_ == std::string(target, static_cast<size_t>(n))) ::unlink(link_path_.c_str());
  if (slave_fd_ >= 0) ::close(slave_fd_);
  if (master_fd_ >= 0) ::close(master_fd_);
}

size_t PtyLink::write_some(std::span<const uint8_t> bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(master_fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;  // EAGAIN: the line is full
    }
  }
  return done;
}

size_t PtyLink::write_all(std::span<const uint8_t> bytes, int timeout_ms) {
  size_t done = write_some(bytes);
  while (done < bytes.size()) {
    pollfd p{master_fd_, POLLOUT, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) break;
    const size_t n = write_some(bytes.subspan(done));
    if (n == 0) break;
    done += n;
  }
  return done;
}

size_t PtyLink::read_available(std::string& out) {
  size_t total = 0;
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(master_fd_, buf, sizeof buf);
    if (n > 0) {
      out.append(buf, static_cast<size_t>(n));
      total += static_cast<size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;
    }
  }
  return total;
}

bool PtyLink::wait_readable(int timeout_ms) const {
  pollfd p{master_fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN);
}

}  // namespace kestrel::sim
