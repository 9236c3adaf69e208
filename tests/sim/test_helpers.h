// Shared helpers of the simulator tests: quiet scenarios and a 50 Hz setpoint stream.
#pragma once

#include <cmath>
#include <functional>

#include "sim/vehicle/vehicle.h"

namespace kestrel::sim::testing {

inline constexpr double kDeg = M_PI / 180.0;
inline constexpr uint8_t kFlagAttitudeThrustYawRateBody = 0x2A;  // the paper's flag
inline constexpr int kTicksPer50Hz = 8;

/// The default vehicle without noise, wind or quirks (each test turns on what it examines).
inline Scenario quiet_scenario(bool in_air) {
  Scenario s;
  s.wind = wind_preset("none");
  s.sensors.n1_accel_std_mps2 = s.sensors.n1_gyro_std_radps = 0.0;
  s.sensors.n1_velocity_std_mps = s.sensors.n1_attitude_std_rad = 0.0;
  s.quirks.auto_trim_enabled = false;
  s.quirks.dead_zone_enabled = false;
  if (in_air) s.initial.position_w_m = Eigen::Vector3d(0.0, 0.0, 1.2);
  return s;
}

inline double hover_throttle_pct(const Scenario& s) {
  return s.vehicle.thrust_map_offset_pct +
         s.vehicle.thrust_map_slope_pct_per_N * s.vehicle.mass_kg * s.vehicle.gravity_mps2;
}

/// Streams one setpoint at 50 Hz for `duration_s`, calling `each_step` after every physics step.
inline void stream(SimVehicle& v, uint8_t flag, float x, float y, float z, float yaw,
                   double duration_s, const std::function<void(const SimVehicle&)>& each_step = {}) {
  const int64_t steps = std::llround(duration_s / SimVehicle::kStepS);
  for (int64_t i = 0; i < steps; ++i) {
    if (v.tick() % kTicksPer50Hz == 0) v.movement_control(flag, x, y, z, yaw, v.now_ns());
    v.step();
    if (each_step) each_step(v);
  }
}

/// Runs without setpoints, calling `each_step` after every physics step.
inline void run(SimVehicle& v, double duration_s,
                const std::function<void(const SimVehicle&)>& each_step = {}) {
  const int64_t steps = std::llround(duration_s / SimVehicle::kStepS);
  for (int64_t i = 0; i < steps; ++i) {
    v.step();
    if (each_step) each_step(v);
  }
}

}  // namespace kestrel::sim::testing
