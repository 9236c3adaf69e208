// The N1 flight controller as the simulator plays it: who is in control (remote or onboard
// computer), the movement-control modes of the flag byte, the tasks, the remote's sticks and mode
// switch, the N1's own velocity loops, and the quirks (auto-trim tilt, dead zone). Its output is
// what the N1's inner attitude/thrust loop is asked to hold (ActuatorInput); M100Dynamics plays
// that inner loop. No I/O.
//
// Command frames (n1-protocol.md): ground = NED, body = FRD. Vertical velocity and vertical
// position are up-positive (m/s up; m above the take-off point), as in DJI's documentation of the
// vertical modes. Angles deg, rates deg/s, thrust percent.
//
// Behaviour worth knowing (documented also in sim/scenarios/README.md):
//  - Setpoint loss: the last onboard setpoint is held for n1.setpoint_hold_s (0.5 s = 25 missed
//    50 Hz setpoints) after its arrival; after that the N1 hovers on its own velocity loop (zero
//    velocity, zero vertical speed, yaw rate 0) until the next setpoint arrives.
//  - Limits: roll/pitch +-30 deg, yaw rate +-100 deg/s, thrust 10-100 %, vertical velocity +-4 m/s,
//    horizontal velocity +-10 m/s; the velocity loop tilts at most n1.velocity_loop.max_tilt_deg.
//  - Dead zone (quirk): an onboard command within +-d of its neutral (0, or the true hover throttle
//    for thrust) is replaced by the neutral; outside it passes unchanged. Remote sticks likewise.
//  - Auto-trim (quirk): the attitude hold settles at k * command + trim, trim from the CoG offset.
//    The N1's velocity loop has an integrator, so velocity modes and hover compensate it; pure
//    attitude commands (0x2A) drift.
//  - Motors: start on a take-off task, on an onboard thrust command above
//    n1.motor_start_throttle_pct, on an onboard climb command (vertical velocity > 0.2 m/s or a
//    height above the current one), or on the remote's throttle stick above 0.3 (a stand-in for
//    DJI's stick combination; the protocol doc lists no arm command). They stop when the vehicle
//    has rested on the ground for n1.landed_confirm_s + n1.motor_off_delay_s without a lift
//    command, or at once on touch-down at the end of a landing task.
//  - Tasks: take-off (on the ground only) climbs to n1.takeoff_height_m and hovers; land (in the
//    air only) descends at n1.landing_descent_mps and stops the motors; go home flies to the
//    take-off point at the current height and lands when GPS is available, otherwise lands here.
//    Movement commands are ignored while a task runs; leaving mode F cancels it.
//  - Remote (when the onboard computer is not in control): in F and P, sticks command velocity
//    (centred = hover); in A, sticks command attitude (+-30 deg) and vertical speed.
//  - Flight status: 1 standby (motors off), 2 taking off, 3 in air (motors on), 4 landing,
//    5 finishing a landing (n1.finish_landing_s after the motors stop), then 1.
#pragma once

#include <cstdint>
#include <string>

#include "common/n1/commands.h"

#include "sim/n1_emulator/autopilot_port.h"
#include "sim/vehicle/dynamics.h"
#include "sim/vehicle/scenario.h"

namespace kestrel::sim {

/// The remote's sticks, normalised -1..1: roll right +, pitch forward +, yaw clockwise +,
/// throttle up + (0 = centred).
struct RcSticks {
  double roll = 0.0, pitch = 0.0, yaw = 0.0, throttle = 0.0;
};

enum class FlightStatus : uint8_t {
  kStandby = 1, kTakeOff = 2, kInAir = 3, kLanding = 4, kFinishLanding = 5
};

/// Limits of the protocol doc (the codec's constants, common/n1/commands.h).
struct N1Limits {
  static constexpr double kMaxAngleDeg = n1::kMaxRollPitchDeg;
  static constexpr double kMaxYawRateDegps = n1::kMaxYawRateDegps;
  static constexpr double kMinThrustPct = n1::kMinThrustPct;
  static constexpr double kMaxThrustPct = n1::kMaxThrustPct;
  static constexpr double kMaxVerticalVelocityMps = n1::kMaxVerticalVelocityMps;
  static constexpr double kMaxHorizontalVelocityMps = n1::kMaxHorizontalVelocityMps;
};

class N1FlightController {
 public:
  N1FlightController(const VehicleParams& vehicle, const QuirkParams& quirks,
                     const N1Params& n1);

  // --- The remote ---
  /// Flips the mode switch; leaving F takes control away from the onboard computer.
  void set_mode_switch(ModeSwitch mode);
  ModeSwitch mode_switch() const { return mode_switch_; }
  void set_rc_sticks(const RcSticks& sticks);
  const RcSticks& rc_sticks() const { return sticks_; }

  // --- The onboard computer (through the N1 emulator) ---
  /// Grants (only in mode F) or releases control.
  void set_onboard_in_control(bool in_control);
  bool onboard_in_control() const { return onboard_in_control_; }
  void movement_control(uint8_t flag, float x, float y, float z, float yaw, int64_t t_ns);
  bool start_task(TaskKind task, int64_t t_ns, const RigidBodyState& s, bool resting);

  /// Starts with the motors on, hovering (a scenario that begins in the air).
  void start_airborne();
  /// Runs the N1's logic for one physics step and returns the inner-loop targets.
  ActuatorInput update(int64_t t_ns, double dt_s, const RigidBodyState& s, bool resting);

  FlightStatus flight_status() const;
  bool motors_on() const { return motors_on_; }
  /// Item 11's mode byte: the flag byte of the onboard setpoint in effect, otherwise 0.
  uint8_t control_mode() const { return control_mode_; }
  /// What the N1 does now, for the simulator's status: "motors off", "take-off", "land",
  /// "go home", "onboard setpoint", "onboard hover (setpoint timeout)", "remote F/P/A".
  const std::string& activity() const { return activity_; }
  /// The attitude trim the auto-trim quirk adds (b frame FLU) [rad].
  double trim_roll_rad() const { return trim_roll_rad_; }
  double trim_pitch_rad() const { return trim_pitch_rad_; }
  /// Throttle of the true hover thrust: the thrust dead zone's neutral [%].
  double hover_throttle_pct() const { return hover_throttle_pct_; }
  uint64_t unsupported_setpoints() const { return unsupported_setpoints_; }

 private:
  enum class Task { kNone, kTakeOff, kLand, kGoHome };
  struct VelocityRequest {
    Eigen::Vector2d v_w_mps = Eigen::Vector2d::Zero();  // horizontal, w frame
    double vz_up_mps = 0.0;
    double yaw_rate_flu_radps = 0.0;
  };

  double dead_zone(double value, double neutral, double width) const;
  double thrust_N_of_pct(double pct) const;
  /// The N1's velocity loop: horizontal and vertical velocity to tilt and thrust targets.
  ActuatorInput velocity_loop(const VelocityRequest& r, double dt_s, const RigidBodyState& s,
                              bool resting, bool horizontal_active = true);
  ActuatorInput onboard_setpoint(double dt_s, const RigidBodyState& s, bool resting);
  ActuatorInput remote(double dt_s, const RigidBodyState& s, bool resting);
  ActuatorInput task_step(double dt_s, const RigidBodyState& s, bool resting);
  void start_motors();
  void add_trim(ActuatorInput& u) const;
  bool lift_requested(const RigidBodyState& s) const;

  VehicleParams vehicle_;
  QuirkParams quirks_;
  N1Params n1_;
  double hover_throttle_pct_;
  double trim_roll_rad_ = 0.0, trim_pitch_rad_ = 0.0;

  ModeSwitch mode_switch_;
  RcSticks sticks_;
  bool onboard_in_control_ = false;

  // The last onboard setpoint, as received.
  bool have_setpoint_ = false;
  uint8_t sp_flag_ = 0;
  float sp_x_ = 0, sp_y_ = 0, sp_z_ = 0, sp_yaw_ = 0;
  int64_t sp_t_ns_ = 0;
  int64_t now_ns_ = 0;

  Task task_ = Task::kNone;
  Eigen::Vector2d home_w_m_ = Eigen::Vector2d::Zero();
  bool motors_on_ = false;
  bool airborne_since_start_ = false;
  double rest_time_s_ = 0.0;
  double no_lift_time_s_ = 0.0;
  double finish_landing_left_s_ = 0.0;
  Eigen::Vector2d integ_h_mps2_ = Eigen::Vector2d::Zero();
  double integ_z_mps2_ = 0.0;
  uint8_t control_mode_ = 0;
  std::string activity_ = "motors off";
  uint64_t unsupported_setpoints_ = 0;
  // What the active command asks for vertically (for the motor logic).
  double requested_throttle_pct_ = 0.0;  // thrust mode; 0 otherwise
  double requested_vz_up_mps_ = 0.0;     // velocity modes
  bool thrust_mode_active_ = false;
};

}  // namespace kestrel::sim
