// A broadcast with all 12 M100 items set to distinct, plausible values: one sample shared by the
// codec's tests and benchmarks (so that what is measured is what is tested).
#pragma once

#include "common/n1/broadcast.h"
#include "common/n1/commands.h"

namespace kestrel::n1 {

inline Broadcast example_full_broadcast() {
  Broadcast b;
  b.time = TimeItem{123456, 987654321, 1};
  b.attitude = QuaternionItem{0.9f, 0.1f, -0.2f, 0.3f};
  b.acceleration = Vector3fItem{0.1f, -0.2f, -9.81f};
  b.velocity = VelocityItem{1.0f, -2.0f, 0.5f, 1};
  b.angular_rate_radps = Vector3fItem{0.01f, -0.02f, 0.3f};
  b.position = PositionItem{0.8267, 0.1491, 420.5f, 2.25f, 4};
  b.magnetometer = MagnetometerItem{-120, 340, -560};
  b.remote_control = RemoteControlItem{100, -200, 300, -10000, kRcModeF, -4545};
  b.gimbal = GimbalItem{1.0f, -2.0f, 3.0f, 7};
  b.flight_status = 3;
  b.battery_pct = 87;
  b.control_info = ControlInfoItem{12, kControlDeviceOnboard};
  return b;
}

}  // namespace kestrel::n1
