// Setpoints of the N1 driver and their conversion to movement-control commands (01/03).
//
// The caller speaks the paper's frames (common/math/frames.h): body b = FLU (x forward, y left,
// z up), world w = north-west-up. The N1 speaks FRD body / NED ground. Conversions:
//   flag 0x2A (angle + thrust + yaw rate, body):   x = roll_deg = deg(roll_rad),
//     y = pitch_deg = -deg(pitch_rad),  z = thrust_pct,  yaw = -deg(yaw_rate_radps)
//   flag 0x48 (velocity + velocity + yaw rate, ground):  (x, y) = (vx_w, -vy_w) [m/s, north, east],
//     z = vz_w [m/s, up-positive: DJI's vertical commands are upward in every frame],
//     yaw = -deg(yaw_rate_radps)
// Thrust map (vehicle-and-sensor-facts.md): thrust_pct = offset + gain * thrust_N
// (8.945 + 0.7389 * thrust_N on the flown vehicle), clipped to the autopilot's 10..100 %.
#pragma once

#include <cstdint>

#include "common/n1/commands.h"
#include "daemon/n1_driver/n1_driver_options.h"

namespace kestrel::daemon {

// Movement-control flags of the driver (the bit layout lives in the codec, n1::MovementFlag).
/// The paper's controller: roll/pitch angle, vertical thrust, yaw rate, body frame.
inline constexpr uint8_t kFlagAttitudeThrust = n1::kFlagAngleThrustYawRateBody;  // 0x2A
/// Hold-like commands: horizontal and vertical velocity, yaw rate, ground (NED) frame.
inline constexpr uint8_t kFlagVelocityGround = n1::kFlagVelocityYawRateGround;  // 0x48

/// The controller's output, paper body frame FLU.
struct AttitudeThrustSetpoint {
  double roll_rad = 0.0;        // about body x (forward)
  double pitch_rad = 0.0;       // about body y (left): positive pitches the nose down
  double thrust_N = 0.0;        // collective thrust along body z
  double yaw_rate_radps = 0.0;  // about body z (up): positive turns left
};

/// A velocity command in the world frame w (north-west-up) with a yaw rate (about z up).
struct VelocitySetpoint {
  double vx_w_mps = 0.0;  // north
  double vy_w_mps = 0.0;  // west
  double vz_w_mps = 0.0;  // up
  double yaw_rate_radps = 0.0;
};

/// The four numbers of a movement-control command as they go on the wire (FRD / NED units of the
/// flag: deg, deg/s, %, m/s).
struct MovementCommand {
  uint8_t flag = 0;
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;
  float yaw = 0.0f;
};

/// Which limits a conversion hit.
struct ClampFlags {
  bool roll = false;
  bool pitch = false;
  bool yaw_rate = false;
  bool thrust = false;
  bool horizontal_speed = false;
  bool vertical_speed = false;
  bool any() const { return roll || pitch || yaw_rate || thrust || horizontal_speed || vertical_speed; }
};

/// thrust_pct = offset + gain * thrust_N, not clipped.
double thrust_pct_from_N(double thrust_N, const N1DriverOptions& options);
/// thrust_N = mass * a for a mass-normalised thrust [m/s^2].
double thrust_N_from_mass_normalised(double thrust_mps2, const N1DriverOptions& options);

/// Flag 0x2A command from a body-frame setpoint, clamped to the options' limits. Inputs must be
/// finite (the driver rejects others before calling).
MovementCommand attitude_command(const AttitudeThrustSetpoint& sp, const N1DriverOptions& options,
                                 ClampFlags* clamped = nullptr);
/// Flag 0x48 command from a world-frame velocity setpoint, clamped to the limits (the
/// horizontal speed keeps its direction).
MovementCommand velocity_command(const VelocitySetpoint& sp, const N1DriverOptions& options,
                                 ClampFlags* clamped = nullptr);

}  // namespace kestrel::daemon
