// `kestrel preflight [--vehicle V] [--json] [--timeout S]`: is the vehicle ready for autonomous
// flight? Reads the vehicle's status (kestrel/status, latched) and lists kestreld's pre-arm checks
// that fail, grouped (calibration: missing or stale, and which; estimator; autopilot link;
// battery; geofence; failsafes), the same checks that refuse `kestrel takeoff`. Exit 0 ready,
// 1 not ready (each reason printed), 3 no status within the timeout.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace kestrel::gcs {

struct PreflightArgs {
  std::string vehicle = "m100";
  double timeout_s = 10.0;
  bool json = false;
};

struct PreflightCheck {
  std::string category;  // "calibration", "estimator", "autopilot", "battery", "geofence", "failsafe"
  std::string reason;
};

/// The pre-arm failures of a status' `prearm` field ("a; b; c"), each with its category from
/// `prearm_categories` (the daemon's, same order). A daemon that does not send them (older), or
/// whose lists do not pair up, gets categories guessed from the reasons' words.
std::vector<PreflightCheck> preflight_checks(const std::string& prearm,
                                             const std::string& prearm_categories = "");

int run_preflight(const PreflightArgs& args, std::ostream& out, std::ostream& err);

}  // namespace kestrel::gcs
