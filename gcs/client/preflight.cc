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

std::vector<std::string> split_list(const std::string& joined) {
  std::vector<std::string> out;
  size_t from = 0;
  while (from < joined.size()) {
    size_t end = joined.find("; ", from);
    if (end == std::string::npos) end = joined.size();
    if (end > from) out.push_back(joined.substr(from, end - from));
    from = end + 2;
  }
  return out;
}

}  // namespace

std::vector<PreflightCheck> preflight_checks(const std::string& prearm,
                                             const std::string& prearm_categories) {
  const std::vector<std::string> reasons = split_list(prearm);
  const std::vector<std::string> categories = split_list(prearm_categories);
  const bool paired = categories.size() == reasons.size();
  std::vector<PreflightCheck> out;
  for (size_t i = 0; i < reasons.size(); ++i) {
    out.push_back({paired ? categories[i] : category_of(reasons[i]), reasons[i]});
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
  const std::vector<PreflightCheck> checks =
      preflight_checks(prearm, std::string(dds::str(status->prearm_categories)));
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
