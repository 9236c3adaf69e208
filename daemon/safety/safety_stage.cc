#include "daemon/safety/safety_stage.h"

#include <utility>

namespace kestrel::safety {

CommandIntent intent_of(daemon::CommandKind kind) {
  using daemon::CommandKind;
  switch (kind) {
    case CommandKind::kTakeOff: return CommandIntent::kTakeOff;
    case CommandKind::kGoto:
    case CommandKind::kAttitude:
    case CommandKind::kMissionStart:
    case CommandKind::kMissionResume: return CommandIntent::kMove;
    case CommandKind::kHold:
    case CommandKind::kAbort:
    case CommandKind::kMissionPause:
    case CommandKind::kMissionAbort: return CommandIntent::kHold;
    case CommandKind::kGoHome: return CommandIntent::kReturn;
    case CommandKind::kLand: return CommandIntent::kLand;
    default: return CommandIntent::kOther;
  }
}

SafetyStage::SafetyStage(SafetyOptions options, daemon::Supervisor& supervisor, const daemon::N1Driver& driver,
                         bool position_control, bool calibration_present)
    : monitor_(std::move(options)),
      supervisor_(supervisor),
      driver_(driver),
      position_control_(position_control),
      calibration_present_(calibration_present) {
  supervisor_.set_command_gate([this](const daemon::CommandRequest& r, int64_t now_ns) -> std::optional<std::string> {
    if (r.source == kSafetySource) return std::nullopt;
    return monitor_.gate(intent_of(r.kind), now_ns);
  });
}

void SafetyStage::step(int64_t now_ns, const EstimatorHealth& estimator, const std::optional<Eigen::Vector3d>& p_w_m,
                       const std::optional<Eigen::Vector3d>& reference_p_w_m) {
  const daemon::N1Telemetry& t = driver_.telemetry();
  SafetyInputs in;
  in.now_ns = now_ns;
  in.airborne = supervisor_.in_air();
  in.on_ground = supervisor_.on_ground_now();
  in.autopilot_link_up = driver_.link_state() == daemon::LinkState::kStreaming;
  in.link_state = daemon::link_state_name(driver_.link_state());
  in.in_control = driver_.in_control();
  in.control_wanted = driver_.status().want_control;
  in.authority_state = daemon::authority_state_name(driver_.authority_state());
  in.rc_valid = t.rc_valid;
  in.rc_mode_f = t.rc_mode_f;
  in.broadcast_rate_hz = driver_.link_health().broadcast_rate_hz;
  in.battery_valid = t.battery_valid;
  in.battery_pct = t.battery_valid ? static_cast<double>(t.battery_pct) : NAN;
  in.attitude_valid = t.attitude_valid;
  in.roll_rad = t.euler_w_b_rad.x();
  in.pitch_rad = t.euler_w_b_rad.y();
  in.position_control = position_control_;
  in.calibration_present = calibration_present_;
  in.calibration_problems = calibration_problems_;
  in.p_w_m = p_w_m;
  in.height_m = t.position_valid ? t.height_m : NAN;
  in.reference_p_w_m = reference_p_w_m;
  in.estimator = estimator;
  for (const FailsafeEvent& e : monitor_.step(in)) execute(e, now_ns);
}

void SafetyStage::execute(const FailsafeEvent& e, int64_t now_ns) {
  const std::string what = std::string(failsafe_name(e.cause)) + ": " + e.reason;
  if (e.stop_position_control && e.action == Action::kHold) {
    notes_.push_back("failsafe " + what + ": position control stopped, the autopilot holds");
    supervisor_.failsafe_stop(what, now_ns);
    return;
  }
  if (e.stop_position_control) supervisor_.failsafe_stop(what, now_ns);
  daemon::CommandRequest r;
  r.request_id = next_request_id_++;
  r.source = std::string(kSafetySource);
  switch (e.action) {
    case Action::kHold: r.kind = daemon::CommandKind::kHold; break;
    case Action::kReturn: r.kind = daemon::CommandKind::kGoHome; break;
    case Action::kLand: r.kind = daemon::CommandKind::kLand; break;
    case Action::kReport: return;
  }
  r.target_height_m = NAN;
  r.yaw_w_rad = NAN;
  notes_.push_back("failsafe " + what + ": " + action_name(e.action));
  supervisor_.submit(r, now_ns);
}

std::string SafetyStage::prearm() const {
  std::string s;
  for (const PrearmFailure& f : monitor_.prearm_failures()) s += (s.empty() ? "" : "; ") + f.reason;
  return s;
}

std::string SafetyStage::prearm_categories() const {
  std::string s;
  for (const PrearmFailure& f : monitor_.prearm_failures()) {
    s += (s.empty() ? "" : "; ") + f.category;
  }
  return s;
}

std::vector<std::string> SafetyStage::take_notes() {
  std::vector<std::string> out = std::exchange(notes_, {});
  for (std::string& n : monitor_.take_notes()) out.push_back("safety: " + n);
  return out;
}

}  // namespace kestrel::safety
