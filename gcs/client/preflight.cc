#include "gcs/client/preflight.h"

#include <chrono>
#include <ostream>

#include "common/dds/participant.h"
#include "common/dds/sample.h"
#include "gcs/client/exit_codes.h"
#include "gcs/client/interrupt.h"
#include "gcs/client/status.h"

namespace kestrel::gcs {
namespace {

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }
bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

std::string category_of(const std::string& r) {
  if (contains(r, "calibration")) return "calibration";
  if (starts_with(r, "estimator")) return "estimator";
  if (contains(r, "N1 telemetry")) return "autopilot";
  if (starts_with(r, "battery")) return "battery";
  if (contains(r, "geofence")) return "geofence";
  return "failsafe";
}

}  // namespace

std::vector<PreflightCheck> preflight_checks(const std::string& prearm) {
  std::vector<PreflightCheck> out;
  size_t from = 0;
  while (from < prearm.size()) {
    size_t end = prearm.find("; ", from);
    if (end == std::string::npos) end = prearm.size();
    const std::string r = prearm.substr(from, end - from);
    if (!r.empty()) out.push_back({category_of(r), r});
    from = end + 2;
  }
  return out;
}

int run_preflight(const PreflightArgs& a, std::ostream& out, std::ostream& err) {
  dds::Participant participant;
  StatusMonitor monitor(participant, a.vehicle);
  install_interrupt_handlers();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.timeout_s);
  const msgs::VehicleStatus* status = nullptr;
  // A daemon that just started publishes before its first N1 broadcast: wait for a status that
  // knows the flight status (or take the last one at the timeout).
  while (std::chrono::steady_clock::now() < deadline && !interrupted()) {
    monitor.poll(50'000'000);
    const auto it = monitor.vehicles().find(a.vehicle);
    if (it == monitor.vehicles().end() || !it->second.status) continue;
    status = &**it->second.status;
    if (status->flight_status != kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_UNKNOWN) break;
  }
  if (interrupted()) return kExitInterrupted;
  if (status == nullptr) {
    err << "kestrel preflight: no status of vehicle '" << a.vehicle << "' within " << a.timeout_s
        << " s (is kestreld running?)\n";
    return kExitTimeout;
  }
  const std::string prearm(dds::str(status->prearm));
  const std::vector<PreflightCheck> checks = preflight_checks(prearm);
  const bool ready = checks.empty();
  if (a.json) {
    nlohmann::json j;
    j["vehicle"] = a.vehicle;
    j["ready"] = ready;
    j["failures"] = nlohmann::json::array();
    for (const PreflightCheck& c : checks) j["failures"].push_back({{"category", c.category}, {"reason", c.reason}});
    j["odometry_source"] = std::string(dds::str(status->odometry_source));
    j["controller_state"] = std::string(dds::str(status->controller_state));
    j["failsafe_state"] = std::string(dds::str(status->failsafe_state));
    j["flight_status"] = status->flight_status;
    out << j.dump() << "\n";
  } else if (ready) {
    out << "vehicle " << a.vehicle << ": ready for autonomous flight (every pre-arm check passes; odometry "
        << dds::str(status->odometry_source) << ")\n";
  } else {
    out << "vehicle " << a.vehicle << ": NOT ready for autonomous flight (take-off is refused):\n";
    for (const PreflightCheck& c : checks) out << "  - " << c.category << ": " << c.reason << "\n";
  }
  return ready ? kExitOk : kExitFailure;
}

}  // namespace kestrel::gcs
