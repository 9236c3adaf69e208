// The safety stage wired to kestreld's supervisor and N1 driver: builds SafetyInputs from them
// every control step, executes the monitor's failsafe events as supervisor commands (source
// "safety": hold, go home, land) or as a stop of the position controller, and gates every other
// command through the pre-arm checks and the engaged failsafe (Supervisor::set_command_gate).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "daemon/n1_driver/n1_driver.h"
#include "daemon/safety/estimator_health.h"
#include "daemon/safety/safety_monitor.h"
#include "daemon/supervisor/supervisor.h"

namespace kestrel::safety {

/// The source of the supervisor commands the safety stage sends.
inline constexpr std::string_view kSafetySource = "safety";

/// What an operator command would do to the vehicle, for the gate.
CommandIntent intent_of(daemon::CommandKind kind);

class SafetyStage {
 public:
  /// `supervisor` and `driver` must outlive the stage; installs the supervisor's command gate.
  /// `position_control`: kestreld flies with a position controller; `calibration_present`: its
  /// actuator calibration is loaded.
  SafetyStage(SafetyOptions options, daemon::Supervisor& supervisor, const daemon::N1Driver& driver,
              bool position_control, bool calibration_present);

  void on_gcs_heartbeat(const std::string& source, bool closing, int64_t now_ns) {
    monitor_.on_gcs_heartbeat(source, closing, now_ns);
  }
  /// Once per loop iteration, before the commands: evaluates and executes. `p_w_m`: the position
  /// estimate; `reference_p_w_m`: the position controller's reference while it flies.
  void step(int64_t now_ns, const EstimatorHealth& estimator, const std::optional<Eigen::Vector3d>& p_w_m,
            const std::optional<Eigen::Vector3d>& reference_p_w_m);

  const SafetyMonitor& monitor() const { return monitor_; }
  /// What is stale in the loaded calibration (pre-arm refuses while any); kestreld re-checks it.
  void set_calibration_problems(std::vector<std::string> problems) { calibration_problems_ = std::move(problems); }
  /// The flown mission's geofence (SafetyMonitor::set_mission_fence); nullptr: none.
  void set_mission_fence(const missions::Geofence* fence, const Eigen::Vector2d& home_w_m,
                         const std::string& mission_name) {
    monitor_.set_mission_fence(fence, home_w_m, mission_name);
  }
  /// For the status: "none" or the engaged response; the summary line; the pre-arm failures.
  std::string state() const { return monitor_.state_name(); }
  std::string reason() const { return monitor_.summary(); }
  /// The pre-arm failures joined by "; " (prearm) and their categories in the same order.
  std::string prearm() const;
  std::string prearm_categories() const;
  /// Log lines (the monitor's notes and the actions taken) since the last call.
  std::vector<std::string> take_notes();

 private:
  void execute(const FailsafeEvent& e, int64_t now_ns);

  SafetyMonitor monitor_;
  daemon::Supervisor& supervisor_;
  const daemon::N1Driver& driver_;
  bool position_control_;
  bool calibration_present_;
  std::vector<std::string> calibration_problems_;
  uint64_t next_request_id_ = 1;
  std::vector<std::string> notes_;
};

}  // namespace kestrel::safety
