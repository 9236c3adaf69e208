// kestreld's DDS edge: publishes the driver's telemetry, status and link health, and carries
// ground-station commands in and their acknowledgements out. Conversion only: no flight logic.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/supervisor/supervisor.h"

namespace kestrel::daemon {

struct DaemonHealth {
  int64_t uptime_ns = 0;
  std::string port;
  std::string controller_state;
  std::string estimator_state = "none";  // no visual-inertial estimator in this build yet
};

class DdsBridge {
 public:
  DdsBridge(dds::Participant& participant, std::string vehicle);
  ~DdsBridge();
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;

  /// Publishes one decoded broadcast (autopilot state, IMU) stamped `stamp_ns`.
  void publish_broadcast(const N1Telemetry& telemetry, int64_t stamp_ns);
  /// Publishes status, link health and battery.
  void publish_status(const N1Driver& driver, const DaemonHealth& health, int64_t stamp_ns);
  /// Commands received since the last call (commands for another vehicle are dropped).
  std::vector<CommandRequest> take_commands();
  void publish_reply(const CommandReply& reply);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel::daemon
