// The simulated pilot on the remote control: what a person does to record an identification
// flight (the paper's sec. V-A: "we record input and output data from manual flights"). On
// request it flips the mode switch to A (sticks command attitude, yaw rate and vertical speed),
// flies doublets and a chirp on each chosen stick in turn (calib/sysid/excitation.h, the same
// manoeuvres as `kestrel calib excite`) and, as any pilot does, keeps the vehicle near where the
// manoeuvre began with gentle corrections on every stick (position and velocity on roll/pitch,
// height on the throttle, heading on the yaw stick). The sticks it sets are all the N1 sees, and
// the N1 broadcasts them: the log of such a flight holds the complete input of the response.
// At the end it centres the sticks and flips the switch back (F by default: an onboard computer
// that wants control gets it back). It stops early, sticks centred and switch back, on `stop()`
// or when the vehicle comes below `min_height_m` or tilts more than `max_tilt_deg`.
//
// Frames: w world (x north, y west, z up), b body FLU; sticks normalised -1..1 (roll right +,
// pitch forward +, yaw clockwise +, throttle up +). No I/O.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "calib/sysid/excitation.h"
#include "sim/vehicle/vehicle.h"

namespace kestrel::sim {

enum class PilotAxis { kRoll, kPitch, kYaw };
const char* to_string(PilotAxis axis);

struct PilotOptions {
  std::vector<PilotAxis> axes{PilotAxis::kRoll, PilotAxis::kPitch, PilotAxis::kYaw};
  // Each axis' manoeuvre (amplitude as a fraction of full stick, doublet widths, chirp, rests);
  // dt_s is the rate at which the pilot moves the sticks.
  calib::sysid::ExcitationOptions excitation;
  double settle_s = 2.0;  // in A, sticks centred (and corrections on) before and after
  // Corrections: stick per metre / per m/s of the position and velocity error in the heading
  // frame (0.177 / 0.247 at 30 deg full stick: a 1 rad/s position loop, damping 0.7), throttle
  // stick per metre of height error, yaw stick per radian of heading error. Each correction is
  // limited to `max_correction` of full stick.
  double position_gain_per_m = 0.177;
  double velocity_gain_per_mps = 0.247;
  double height_gain_per_m = 0.3;
  double heading_gain_per_rad = 0.6;
  double max_correction = 0.15;
  ModeSwitch mode = ModeSwitch::kA;         // the mode flown
  ModeSwitch return_mode = ModeSwitch::kF;  // the switch at the end
  double min_height_m = 0.5;                // below this (above the floor): stop
  double max_tilt_deg = 40.0;               // more tilt than this: stop

  /// What is wrong, or nothing.
  std::optional<std::string> validate() const;
};

/// Parses "pilot excite" arguments: axes=roll,pitch,yaw amplitude=0.25 chirp_s=14
/// chirp_start_hz=0.15 chirp_end_hz=2 doublets=0.3,0.6,1.2 rest_s=1.5 settle_s=2 return=F.
/// Throws std::invalid_argument naming the bad word.
PilotOptions parse_pilot_options(const std::vector<std::string>& words);

class SimPilot {
 public:
  enum class Phase { kIdle, kSettling, kManoeuvre, kSettlingAfter, kDone, kStopped };

  /// Starts a manoeuvre now; refused (the reason returned) when one is running, the options are
  /// invalid or the vehicle is not flying.
  std::optional<std::string> start(const PilotOptions& options, const TrueState& truth);
  /// Ends a running manoeuvre: sticks centred, switch back.
  void stop(const std::string& why);
  /// Once per physics step, before the vehicle steps: sets the sticks and the switch.
  void step(SimVehicle& vehicle);

  bool active() const { return phase_ == Phase::kSettling || phase_ == Phase::kManoeuvre ||
                               phase_ == Phase::kSettlingAfter; }
  Phase phase() const { return phase_; }
  /// Phase, axis flown, progress (s done of s total), why it stopped, the sticks.
  nlohmann::json status() const;
  /// Notes for the simulator's log (started, each axis, done, stopped), taken once.
  std::vector<std::string> take_notes();

 private:
  RcSticks corrections(const TrueState& t) const;
  void finish(SimVehicle& vehicle);

  PilotOptions options_;
  Phase phase_ = Phase::kIdle;
  std::vector<double> manoeuvre_;  // one axis' excitation, normalised, at excitation.dt_s
  int64_t phase_start_ns_ = 0;
  int64_t started_ns_ = -1;
  int64_t last_ns_ = -1;
  size_t axis_index_ = 0;
  bool switched_ = false;
  Eigen::Vector3d hold_p_w_m_ = Eigen::Vector3d::Zero();
  double hold_yaw_rad_ = 0.0;
  RcSticks sticks_;
  std::string stop_reason_;
  double total_s_ = 0.0;
  std::vector<std::string> notes_;
};

/// The control socket's `pilot` commands, answered with one line of JSON:
///   pilot excite [key=value ...]  starts the excitation (keys of parse_pilot_options)
///   pilot stop                    ends it (sticks centred, switch back)
///   pilot [status]                the pilot's status()
std::string handle_pilot_command(const std::string& line, SimPilot& pilot, const TrueState& truth);

}  // namespace kestrel::sim
