// A minimal vehicle behind the simulator's N1 emulator for the daemon's tests: a mode switch, who
// is in control, and a record of what arrived. The dynamics are kestrel-sim's job.
#pragma once

#include <vector>

#include "common/time/clock.h"
#include "daemon/n1_driver/setpoint.h"
#include "sim/n1_emulator/autopilot_port.h"
#include "sim/n1_emulator/n1_emulator.h"
#include "daemon/n1_driver/n1_driver_options.h"

namespace kestrel::daemon::testing {

// Just enough vehicle for the protocol: a mode switch, who is in control, what arrived.
class TestVehicle final : public sim::AutopilotPort {
 public:
  explicit TestVehicle(const time::Clock& clock) : clock_(clock) {}
  sim::AutopilotTelemetry telemetry() const override {
    sim::AutopilotTelemetry t;
    t.t_ns = clock_.now_ns();
    t.tick_400hz = static_cast<uint32_t>(t.t_ns / 2'500'000);
    t.v_n_mps = Eigen::Vector3d(0.5, 0.0, -0.1);
    t.rc_mode = mode_f ? 8000 : 0;
    t.control_device = in_control ? 2 : 0;
    t.battery_pct = 93;
    t.flight_status = flight_status;
    return t;
  }
  bool mode_switch_f() const override { return mode_f; }
  void set_onboard_in_control(bool c) override { in_control = c; }
  bool onboard_in_control() const override { return in_control; }
  void movement_control(uint8_t flag, float x, float y, float z, float yaw, int64_t t_ns) override {
    setpoints.push_back({flag, x, y, z, yaw});
    setpoint_times_ns.push_back(t_ns);
  }
  bool start_task(sim::TaskKind task, int64_t) override {
    if (task == sim::TaskKind::kTakeOff) flight_status = 2;
    tasks.push_back(task);
    return true;
  }

  bool mode_f = true;
  bool in_control = false;
  uint8_t flight_status = 1;
  std::vector<MovementCommand> setpoints;
  std::vector<int64_t> setpoint_times_ns;
  std::vector<sim::TaskKind> tasks;

 private:
  const time::Clock& clock_;
};

inline sim::N1EmulatorOptions emulator_options(const N1DriverOptions& driver) {
  sim::N1EmulatorOptions o;
  o.app_id = driver.app_id;
  o.app_key_hex = driver.app_key_hex;
  return o;
}

}  // namespace kestrel::daemon::testing
