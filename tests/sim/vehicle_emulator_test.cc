// The simulated vehicle behind the real N1 emulator, in process: OPEN-protocol frames in, the
// vehicle's answer out (AutopilotPort as implemented by SimVehicle).
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "sim/n1_emulator/n1_emulator.h"
#include "sim/vehicle/vehicle.h"
#include "tests/sim/test_helpers.h"

namespace kestrel::sim {
namespace {

using namespace kestrel::sim::testing;

class Bench {
 public:
  explicit Bench(const Scenario& s) : vehicle(s), emulator(vehicle, N1EmulatorOptions{}) {}

  template <class Msg>
  void send(uint8_t session, const Msg& m) {
    const n1::DataBuffer data = n1::encoded(m);
    auto frame = n1::encode_frame({session, false, ++seq_}, data.bytes());
    ASSERT_TRUE(frame.ok()) << frame.message();
    emulator.feed(*frame, vehicle.now_ns());
  }
  /// Sends a reliable request and steps until its ACK; returns the ACK's code.
  template <class Msg>
  std::optional<uint16_t> request(const Msg& m) {
    send(2, m);
    const uint16_t seq = seq_;
    for (int i = 0; i < 400; ++i) {
      step();
      for (const auto& f : frames_) {
        if (f.header.ack && f.header.seq == seq) {
          auto code = n1::decode<n1::CodeReply>(f.data);
          frames_.clear();
          if (code) return code->code;
          return std::nullopt;
        }
      }
    }
    return std::nullopt;
  }
  void step() {
    vehicle.step();
    const auto out = emulator.tick(vehicle.now_ns());
    for (auto& f : decoder_.feed(out)) {
      if (!f.header.ack) {
        if (auto b = n1::decode_broadcast(f.data, n1::BroadcastLayout::kM100)) broadcasts.push_back(*b);
        if (f.data.size() >= 2 && f.data[0] == 0x02 && f.data[1] == 0x01) ++authority_lost_pushes;
      }
      frames_.push_back(std::move(f));
    }
  }
  /// Streams a movement-control setpoint at 50 Hz (session 0) for `duration_s`.
  void stream(const n1::MovementControl& m, double duration_s) {
    const int64_t steps = std::llround(duration_s / SimVehicle::kStepS);
    for (int64_t i = 0; i < steps; ++i) {
      if (vehicle.tick() % kTicksPer50Hz == 0) send(0, m);
      step();
      roll_deg.push_back(vehicle.truth().roll_rad / kDeg);
    }
  }
  void activate_and_obtain() {
    n1::ActivateRequest a;
    a.app_id = N1EmulatorOptions{}.app_id;
    ASSERT_EQ(request(a), std::optional<uint16_t>(0));
    ASSERT_EQ(request(n1::ControlAuthorityRequest{true}), std::optional<uint16_t>(3));  // in progress
    ASSERT_EQ(request(n1::ControlAuthorityRequest{true}), std::optional<uint16_t>(2));  // obtained
    ASSERT_TRUE(vehicle.onboard_in_control());
  }

  SimVehicle vehicle;
  N1Emulator emulator;
  std::vector<n1::Broadcast> broadcasts;
  std::vector<double> roll_deg;
  int authority_lost_pushes = 0;

 private:
  n1::StreamDecoder decoder_{n1::DecoderOptions{}};
  std::vector<n1::Frame> frames_;
  uint16_t seq_ = 0;
};

double roll_of(const n1::QuaternionItem& q) {
  return std::atan2(2.0 * (q.w * q.x + q.y * q.z), 1.0 - 2.0 * (q.x * q.x + q.y * q.y)) / kDeg;
}

TEST(VehicleBehindEmulator, RollStepThroughTheProtocolFollowsTheSecondOrderModel) {
  // GIVEN the vehicle hovering, the onboard computer activated and in control
  const Scenario s = quiet_scenario(true);
  Bench bench(s);
  bench.activate_and_obtain();
  const float hover = static_cast<float>(hover_throttle_pct(s));
  bench.stream({0x2A, 0.f, 0.f, hover, 0.f}, 0.5);
  bench.roll_deg.clear();
  // WHEN 0x2A frames command roll 10 deg at 50 Hz
  bench.stream({0x2A, 10.f, 0.f, hover, 0.f}, 3.0);
  // THEN the roll overshoots by exp(-zeta pi / sqrt(1 - zeta^2)) = 8.35 % and settles at 9.7 deg
  const double peak = *std::max_element(bench.roll_deg.begin(), bench.roll_deg.end());
  EXPECT_NEAR(bench.roll_deg.back(), 9.7, 1e-3);
  EXPECT_NEAR(peak / 9.7 - 1.0, std::exp(-0.62 * M_PI / std::sqrt(1.0 - 0.62 * 0.62)), 3e-3);
  // AND the broadcasts at 50 Hz report it (FRD roll, float precision)
  ASSERT_FALSE(bench.broadcasts.empty());
  EXPECT_NEAR(roll_of(*bench.broadcasts.back().attitude), 9.7, 1e-3);
  EXPECT_EQ(bench.broadcasts.back().control_info->device, 2);
  EXPECT_EQ(bench.broadcasts.back().control_info->mode, 0x2A);
  EXPECT_EQ(*bench.broadcasts.back().flight_status, 3);

  // WHEN the pilot flips the mode switch to P
  const double speed_before = bench.vehicle.truth().v_w_b_mps.norm();
  EXPECT_GT(speed_before, 3.0);  // rolled right for 3 s
  bench.vehicle.set_mode_switch(ModeSwitch::kP);
  bench.broadcasts.clear();
  bench.stream({0x2A, -10.f, 0.f, hover, 0.f}, 1.0);
  // THEN the N1 pushes "control authority lost" once, ignores setpoints, the remote hovers it
  EXPECT_EQ(bench.authority_lost_pushes, 1);
  EXPECT_FALSE(bench.vehicle.onboard_in_control());
  EXPECT_GT(bench.emulator.counters().setpoints_ignored, 0u);
  EXPECT_EQ(bench.broadcasts.back().remote_control->mode, -8000);  // P
  EXPECT_EQ(bench.broadcasts.back().control_info->device, 0);
  // Braking (rolling left, against the motion, up to the velocity loop's 25 deg), not following.
  EXPECT_LT(bench.vehicle.truth().v_w_b_mps.norm(), speed_before - 2.0);
  EXPECT_LT(bench.roll_deg.back(), -10.0);
  // AND obtaining control in P is refused
  EXPECT_EQ(bench.request(n1::ControlAuthorityRequest{true}), std::optional<uint16_t>(0));
}

TEST(VehicleBehindEmulator, TakeOffAndLandTasksThroughTheProtocol) {
  Bench bench(quiet_scenario(false));
  bench.activate_and_obtain();
  EXPECT_EQ(bench.request(n1::TaskRequest{1, static_cast<uint8_t>(n1::Task::kLand)}),
            std::optional<uint16_t>(1));  // failed: on the ground
  EXPECT_EQ(bench.request(n1::TaskRequest{2, static_cast<uint8_t>(n1::Task::kTakeOff)}),
            std::optional<uint16_t>(2));  // started
  for (int i = 0; i < 40; ++i) bench.step();
  EXPECT_EQ(*bench.broadcasts.back().flight_status, 2);
  for (int i = 0; i < 8 * 400; ++i) bench.step();
  EXPECT_EQ(*bench.broadcasts.back().flight_status, 3);
  EXPECT_NEAR(bench.broadcasts.back().position->height_m, 1.2, 0.1);
  EXPECT_EQ(bench.request(n1::TaskRequest{3, static_cast<uint8_t>(n1::Task::kLand)}),
            std::optional<uint16_t>(2));
  for (int i = 0; i < 6 * 400; ++i) bench.step();
  EXPECT_EQ(*bench.broadcasts.back().flight_status, 1);
  EXPECT_EQ(bench.broadcasts.back().position->height_m, 0.0f);
}

}  // namespace
}  // namespace kestrel::sim
