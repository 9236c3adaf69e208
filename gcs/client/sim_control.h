// A client of kestrel-sim's control socket (sim/app/control_commands.h): one line of JSON per
// request (status, mode, wind, rc, fault, pilot ...). Used by `kestrel calib excite --remote
// --sim-pilot` and by the end-to-end tests; the socket is kestrel-sim's --control path
// (default /tmp/kestrel-<vehicle>-sim.sock).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace kestrel::gcs {

std::string default_sim_control_path(const std::string& vehicle);

class SimControlClient {
 public:
  /// Connects, retrying for up to `connect_timeout_ms` (the simulator may be starting).
  explicit SimControlClient(const std::string& path, int connect_timeout_ms = 4000);
  ~SimControlClient();
  SimControlClient(const SimControlClient&) = delete;
  SimControlClient& operator=(const SimControlClient&) = delete;

  bool connected() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }
  /// Sends `line` and returns the reply; on a failure (not connected, closed, no reply within
  /// `timeout_ms`, not JSON) {"ok": false, "error": what happened}.
  nlohmann::json request(const std::string& line, int timeout_ms = 10000);

 private:
  std::string path_;
  int fd_ = -1;
  std::string buffer_;
};

}  // namespace kestrel::gcs
