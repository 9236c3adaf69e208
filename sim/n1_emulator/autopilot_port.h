// The boundary between the simulated N1's serial-protocol side (n1_emulator, which speaks the
// OPEN protocol over the pty) and the simulated vehicle (sim/vehicle: the N1 flight controller
// model with its quirks, the M100 dynamics, wind, battery). The emulator never touches physics; the
// vehicle never sees a byte.
//
// Frames: the N1 reports in its own frames, ground = NED (n), body = FRD (d). Units SI unless named.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kestrel::sim {

/// What the N1 knows about itself at one instant: the content of one broadcast (items 0-11).
struct AutopilotTelemetry {
  int64_t t_ns = 0;                        // simulated time of this sample
  uint32_t tick_400hz = 0;                 // item 0: ticks of 1/400 s since power-up
  Eigen::Quaterniond q_n_d = Eigen::Quaterniond::Identity();  // item 1: attitude, FRD body -> NED
  Eigen::Vector3d accel_d_mps2 = Eigen::Vector3d::Zero();  // item 2: specific force, body FRD, m/s^2
  Eigen::Vector3d v_n_mps = Eigen::Vector3d::Zero();       // item 3: velocity in NED
  uint8_t velocity_health = 1;                             // item 3: 1 = valid
  Eigen::Vector3d w_d_radps = Eigen::Vector3d::Zero();     // item 4: angular rate, body FRD
  double latitude_rad = 0.0, longitude_rad = 0.0;          // item 5
  float altitude_m = 0.0f;                                 // item 5: barometric altitude (AMSL)
  float height_m = 0.0f;                                   // item 5: height above take-off point
  uint8_t position_health = 0;                             // item 5: GPS health 0-5 (0 indoors)
  std::array<int16_t, 3> magnetometer{};                   // item 6
  // item 7: remote control, each in -10000..10000 (roll, pitch, yaw, throttle), mode: F = 8000,
  // A = 0, P = -8000 (DJI OSDK), gear: up -10000 / down -4545.
  int16_t rc_roll = 0, rc_pitch = 0, rc_yaw = 0, rc_throttle = 0, rc_mode = 8000, rc_gear = -4545;
  std::array<float, 3> gimbal{};                           // item 8: unused on this vehicle
  uint8_t gimbal_flags = 0;
  uint8_t flight_status = 1;   // item 9: 1 standby, 2 take-off, 3 in air, 4 landing, 5 landed
  uint8_t battery_pct = 100;   // item 10
  uint8_t control_mode = 0;    // item 11: the N1's current control mode (implementation-defined)
  uint8_t control_device = 0;  // item 11: 0 remote, 1 mobile app, 2 onboard computer
};

/// Results of requests that the N1 acknowledges.
enum class AuthorityResult : uint16_t { kRefused = 0, kReleased = 1, kObtained = 2, kInProgress = 3 };
enum class TaskKind : uint8_t { kGoHome = 1, kTakeOff = 4, kLand = 6 };

/// The vehicle as the N1 emulator sees it. Implemented by sim/vehicle.
class AutopilotPort {
 public:
  virtual ~AutopilotPort() = default;
  /// The current broadcast content.
  virtual AutopilotTelemetry telemetry() const = 0;
  /// Remote's mode switch: true when in F (API control possible).
  virtual bool mode_switch_f() const = 0;
  /// Control authority request from the onboard computer (obtain = true, release = false).
  /// The emulator handles the protocol's two-step "in progress" behaviour and the F-mode rule;
  /// this call only changes who is in control.
  virtual void set_onboard_in_control(bool in_control) = 0;
  virtual bool onboard_in_control() const = 0;
  /// A movement-control setpoint (flag byte and the four floats exactly as received, N1 frames),
  /// only called while the onboard computer is in control.
  virtual void movement_control(uint8_t flag, float x, float y, float z, float yaw, int64_t t_ns) = 0;
  /// Starts a task; false when the task cannot start now (e.g. land while on the ground).
  virtual bool start_task(TaskKind task, int64_t t_ns) = 0;
};

}  // namespace kestrel::sim
