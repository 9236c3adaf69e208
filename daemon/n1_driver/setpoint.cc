#include "daemon/n1_driver/setpoint.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace kestrel::daemon {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// Clamps v to [lo, hi] and records whether it had to.
double clamp_to(double v, double lo, double hi, bool* hit) {
  if (v < lo) {
    *hit = true;
    return lo;
  }
  if (v > hi) {
    *hit = true;
    return hi;
  }
  return v;
}

}  // namespace

double thrust_pct_from_N(double thrust_N, const N1DriverOptions& options) {
  return options.thrust_offset_pct + options.thrust_gain_pct_per_N * thrust_N;
}

double thrust_N_from_mass_normalised(double thrust_mps2, const N1DriverOptions& options) {
  return options.vehicle_mass_kg * thrust_mps2;
}

MovementCommand attitude_command(const AttitudeThrustSetpoint& sp, const N1DriverOptions& options,
                                 ClampFlags* clamped) {
  ClampFlags c;
  const double tilt = options.max_tilt_deg;
  const double rate = options.max_yaw_rate_dps;
  // FLU -> FRD: roll keeps its sign, pitch and yaw rate flip (common/math/frames.h).
  const double roll_deg = clamp_to(sp.roll_rad * kDegPerRad, -tilt, tilt, &c.roll);
  const double pitch_deg = clamp_to(-sp.pitch_rad * kDegPerRad, -tilt, tilt, &c.pitch);
  const double yaw_rate_dps = clamp_to(-sp.yaw_rate_radps * kDegPerRad, -rate, rate, &c.yaw_rate);
  const double thrust_pct =
      clamp_to(thrust_pct_from_N(sp.thrust_N, options), options.min_thrust_pct, options.max_thrust_pct, &c.thrust);
  if (clamped) *clamped = c;
  return MovementCommand{kFlagAttitudeThrust, static_cast<float>(roll_deg), static_cast<float>(pitch_deg),
                         static_cast<float>(thrust_pct), static_cast<float>(yaw_rate_dps)};
}

MovementCommand velocity_command(const VelocitySetpoint& sp, const N1DriverOptions& options, ClampFlags* clamped) {
  ClampFlags c;
  // NWU -> NED: north stays, west -> east and up -> down flip.
  double vn = sp.vx_w_mps;
  double ve = -sp.vy_w_mps;
  const double horizontal = std::hypot(vn, ve);
  if (horizontal > options.max_horizontal_speed_mps) {
    const double scale = options.max_horizontal_speed_mps / horizontal;
    vn *= scale;
    ve *= scale;
    c.horizontal_speed = true;
  }
  const double vmax = options.max_vertical_speed_mps;
  // The vertical command is up-positive in every frame (DJI Onboard SDK: "vertical velocity,
  // upward positive"), unlike the NED horizontal axes.
  const double vz_up = clamp_to(sp.vz_w_mps, -vmax, vmax, &c.vertical_speed);
  const double rate = options.max_yaw_rate_dps;
  const double yaw_rate_dps = clamp_to(-sp.yaw_rate_radps * kDegPerRad, -rate, rate, &c.yaw_rate);
  if (clamped) *clamped = c;
  return MovementCommand{kFlagVelocityGround, static_cast<float>(vn), static_cast<float>(ve), static_cast<float>(vz_up),
                         static_cast<float>(yaw_rate_dps)};
}

}  // namespace kestrel::daemon
