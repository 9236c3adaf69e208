#include "gcs/client/sim_control.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

namespace kestrel::gcs {

std::string default_sim_control_path(const std::string& vehicle) { return "/tmp/kestrel-" + vehicle + "-sim.sock"; }

SimControlClient::SimControlClient(const std::string& path, int connect_timeout_ms) : path_(path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) return;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(connect_timeout_ms);
  while (true) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return;
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
      fd_ = fd;
      return;
    }
    ::close(fd);
    if (std::chrono::steady_clock::now() >= deadline) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

SimControlClient::~SimControlClient() {
  if (fd_ >= 0) ::close(fd_);
}

nlohmann::json SimControlClient::request(const std::string& line, int timeout_ms) {
  auto failure = [&](const std::string& what) {
    return nlohmann::json{{"ok", false}, {"error", path_ + ": " + what}};
  };
  if (fd_ < 0) return failure("not connected (is kestrel-sim running with this control socket?)");
  const std::string msg = line + "\n";
  if (::send(fd_, msg.data(), msg.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(msg.size())) {
    return failure("send failed");
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  char buf[4096];
  while (buffer_.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return failure("no reply within " + std::to_string(timeout_ms) + " ms");
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return failure("closed by the simulator");
    buffer_.append(buf, static_cast<size_t>(n));
  }
  const size_t end = buffer_.find('\n');
  const std::string reply = buffer_.substr(0, end);
  buffer_.erase(0, end + 1);
  nlohmann::json j = nlohmann::json::parse(reply, nullptr, false);
  if (j.is_discarded()) return failure("reply is not JSON: " + reply.substr(0, 80));
  return j;
}

}  // namespace kestrel::gcs
