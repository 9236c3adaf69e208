// The simulated N1's protocol side, driven with the codec over an in-memory byte path against a
// small fake AutopilotPort (a unit test of protocol logic; the pty test is an integration test).
#include <gtest/gtest.h>

#include <random>

#include "common/n1/aes.h"
#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "common/n1/session.h"
#include "sim/n1_emulator/n1_emulator.h"

namespace kestrel::sim {
namespace {

using namespace kestrel::n1;
constexpr int64_t kMs = 1'000'000;

class FakePort : public AutopilotPort {
 public:
  AutopilotTelemetry telemetry() const override {
    AutopilotTelemetry t = telemetry_;
    t.rc_mode = mode_f ? 8000 : 0;
    return t;
  }
  bool mode_switch_f() const override { return mode_f; }
  void set_onboard_in_control(bool c) override { in_control = c; ++authority_changes; }
  bool onboard_in_control() const override { return in_control; }
  void movement_control(uint8_t flag, float x, float y, float z, float yaw, int64_t t_ns) override {
    setpoints.push_back({flag, x, y, z, yaw});
    setpoint_t_ns.push_back(t_ns);
  }
  bool start_task(TaskKind task, int64_t) override {
    tasks.push_back(task);
    return task_result;
  }

  bool mode_f = true;
  bool in_control = false;
  bool task_result = true;
  int authority_changes = 0;
  std::vector<MovementControl> setpoints;
  std::vector<int64_t> setpoint_t_ns;
  std::vector<TaskKind> tasks;
  AutopilotTelemetry telemetry_;
};

constexpr uint32_t kAppId = 1234567;
const std::string kKeyHex = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

N1EmulatorOptions quiet_options() {
  N1EmulatorOptions o;
  o.app_id = kAppId;
  o.power_up_rates.fill(BroadcastRate::kOff);
  return o;
}

// The onboard computer's end of the in-memory line.
struct Line {
  FakePort port;
  N1Emulator emu;
  StreamDecoder rx;
  std::vector<Frame> acks, pushes;
  int64_t now_ns = 0;
  const Aes256Ecb* cipher = nullptr;

  explicit Line(N1EmulatorOptions o = quiet_options()) : emu(port, std::move(o)) {}

  void send(const Bytes& bytes) { emu.feed(bytes, now_ns); }
  Bytes frame(uint8_t session, uint16_t seq, std::span<const uint8_t> data, const Aes256Ecb* c = nullptr) {
    return *encode_frame(FrameParams{session, false, seq}, data, c);
  }
  template <typename T>
  Bytes frame(uint8_t session, uint16_t seq, const T& m, const Aes256Ecb* c = nullptr) {
    return frame(session, seq, encoded(m).bytes(), c);
  }
  // Ticks once at now_ns and sorts what came back.
  void tick() {
    const auto out = emu.tick(now_ns);
    for (auto& f : rx.feed(out)) (f.header.ack ? acks : pushes).push_back(std::move(f));
  }
  // Sends a request and returns the one ACK (or nothing).
  std::optional<Frame> request(uint8_t session, uint16_t seq, const Bytes& data, const Aes256Ecb* c = nullptr) {
    acks.clear();
    send(frame(session, seq, std::span<const uint8_t>(data), c));
    tick();
    if (acks.empty()) return std::nullopt;
    EXPECT_EQ(acks.size(), 1u);
    return acks.back();
  }
  template <typename T>
  std::optional<Frame> request(uint8_t session, uint16_t seq, const T& m, const Aes256Ecb* c = nullptr) {
    return request(session, seq, encoded(m).to_vector(), c);
  }
  uint16_t code_of(const std::optional<Frame>& ack) {
    EXPECT_TRUE(ack.has_value());
    if (!ack) return 0xFFFF;
    std::array<uint8_t, 1100> scratch;
    auto plain = plain_data(ack->view(), cipher, scratch);
    EXPECT_TRUE(plain) << plain.message();
    auto c = decode<CodeReply>(*plain);
    EXPECT_TRUE(c) << c.message();
    return c ? c->code : 0xFFFF;
  }
  void activate() {
    ASSERT_EQ(code_of(request(2, 900, ActivateRequest{kAppId, 2, kM100FirmwareVersion, "kestrel"})), 0);
  }
  void obtain() {
    ASSERT_EQ(code_of(request(3, 901, ControlAuthorityRequest{true})), 3);
    ASSERT_EQ(code_of(request(3, 902, ControlAuthorityRequest{true})), 2);
  }
};

TEST(N1Emulator, VersionReplyNamesAnM100AndSelectsTheLayout) {
  Line line;
  auto ack = line.request(2, 7, GetVersionRequest{});
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->header.session, 2);
  EXPECT_EQ(ack->header.seq, 7);
  EXPECT_TRUE(ack->header.ack);
  auto v = decode<VersionReply>(ack->data);
  ASSERT_TRUE(v) << v.message();
  EXPECT_EQ(v->ack_code, 0);
  EXPECT_EQ(v->version_name, "SDK-v1.0 BETA M100-03.01.10.00");
  EXPECT_EQ(v->serial_number, "KSIM-M100-0001");
  EXPECT_EQ(*layout_from_version_name(v->version_name), BroadcastLayout::kM100);
}

TEST(N1Emulator, ActivationCodes) {
  Line line;
  EXPECT_EQ(line.code_of(line.request(2, 1, ActivateRequest{999, 2, kM100FirmwareVersion, ""})),
            static_cast<uint16_t>(ActivationCode::kServerRefused));
  EXPECT_EQ(line.code_of(line.request(2, 2, ActivateRequest{kAppId, 2, 0x02030A00, ""})),
            static_cast<uint16_t>(ActivationCode::kWrongSdkVersion));
  EXPECT_FALSE(line.emu.activated());
  // Control before activation: no authorization.
  EXPECT_EQ(line.code_of(line.request(3, 3, ControlAuthorityRequest{true})), kAckNoAuthorization);
  EXPECT_EQ(line.emu.counters().not_activated, 1u);
  EXPECT_EQ(line.code_of(line.request(2, 4, ActivateRequest{kAppId, 2, kM100FirmwareVersion, "x"})), 0);
  EXPECT_TRUE(line.emu.activated());
}

TEST(N1Emulator, ControlAuthorityTwoRequestsAndStoredAckForRepeats) {
  Line line;
  line.activate();
  auto first = line.request(2, 10, ControlAuthorityRequest{true});
  EXPECT_EQ(line.code_of(first), static_cast<uint16_t>(AuthorityCode::kObtainInProgress));
  // The sender's retransmission (same session and SEQ) gets the stored ACK, byte for byte, and is
  // not the second request.
  auto repeat = line.request(2, 10, ControlAuthorityRequest{true});
  ASSERT_TRUE(repeat);
  EXPECT_EQ(repeat->bytes, first->bytes);
  EXPECT_FALSE(line.port.in_control);
  EXPECT_EQ(line.emu.counters().duplicate_requests, 1u);
  EXPECT_EQ(line.code_of(line.request(2, 11, ControlAuthorityRequest{true})), static_cast<uint16_t>(AuthorityCode::kObtained));
  EXPECT_TRUE(line.port.in_control);
  // Already in control: obtained at once.
  EXPECT_EQ(line.code_of(line.request(2, 12, ControlAuthorityRequest{true})), static_cast<uint16_t>(AuthorityCode::kObtained));
  EXPECT_EQ(line.code_of(line.request(4, 13, ControlAuthorityRequest{false})), static_cast<uint16_t>(AuthorityCode::kReleaseInProgress));
  EXPECT_TRUE(line.port.in_control);
  EXPECT_EQ(line.code_of(line.request(4, 14, ControlAuthorityRequest{false})), static_cast<uint16_t>(AuthorityCode::kReleased));
  EXPECT_FALSE(line.port.in_control);
  line.tick();
  EXPECT_TRUE(line.pushes.empty());  // a release is no loss: no 02/01
  // Not in mode F: refused.
  line.port.mode_f = false;
  EXPECT_EQ(line.code_of(line.request(2, 15, ControlAuthorityRequest{true})), static_cast<uint16_t>(AuthorityCode::kRefused));
  EXPECT_EQ(line.code_of(line.request(2, 16, ControlAuthorityRequest{true})), static_cast<uint16_t>(AuthorityCode::kRefused));
  EXPECT_FALSE(line.port.in_control);
}

TEST(N1Emulator, AuthorityLostPushWhenModeLeavesF) {
  Line line;
  line.activate();
  line.obtain();
  line.tick();
  EXPECT_TRUE(line.pushes.empty());
  line.port.mode_f = false;
  line.now_ns += 5 * kMs;
  line.tick();
  ASSERT_EQ(line.pushes.size(), 1u);
  EXPECT_EQ(line.pushes[0].header.session, 0);
  auto lost = decode<ControlAuthorityLost>(line.pushes[0].data);
  ASSERT_TRUE(lost) << lost.message();
  EXPECT_EQ(lost->reason, 0x04);
  EXPECT_FALSE(line.port.in_control);
  line.now_ns += 5 * kMs;
  line.tick();
  EXPECT_EQ(line.pushes.size(), 1u);  // once
  EXPECT_EQ(line.emu.counters().authority_lost_pushes, 1u);
  // Setpoints now ignored; back in F the onboard computer must obtain again.
  line.send(line.frame(0, 50, MovementControl{}));
  EXPECT_TRUE(line.port.setpoints.empty());
  line.port.mode_f = true;
  line.obtain();
  EXPECT_TRUE(line.port.in_control);
  // The vehicle dropping authority by itself also pushes 02/01.
  line.port.in_control = false;
  line.tick();
  EXPECT_EQ(line.pushes.size(), 2u);
}

TEST(N1Emulator, TasksForwardedOnlyInControl) {
  Line line;
  line.activate();
  EXPECT_EQ(line.code_of(line.request(2, 20, TaskRequest{1, 4})), static_cast<uint16_t>(TaskCode::kFailed));
  EXPECT_TRUE(line.port.tasks.empty());
  line.obtain();
  EXPECT_EQ(line.code_of(line.request(2, 21, TaskRequest{2, 4})), static_cast<uint16_t>(TaskCode::kStarted));
  EXPECT_EQ(line.code_of(line.request(2, 22, TaskRequest{3, 6})), static_cast<uint16_t>(TaskCode::kStarted));
  EXPECT_EQ(line.code_of(line.request(2, 23, TaskRequest{4, 1})), static_cast<uint16_t>(TaskCode::kStarted));
  ASSERT_EQ(line.port.tasks.size(), 3u);
  EXPECT_EQ(line.port.tasks[0], TaskKind::kTakeOff);
  EXPECT_EQ(line.port.tasks[1], TaskKind::kLand);
  EXPECT_EQ(line.port.tasks[2], TaskKind::kGoHome);
  line.port.task_result = false;
  EXPECT_EQ(line.code_of(line.request(2, 24, TaskRequest{5, 4})), static_cast<uint16_t>(TaskCode::kFailed));
  EXPECT_EQ(line.code_of(line.request(2, 25, TaskRequest{6, 9})), static_cast<uint16_t>(TaskCode::kFailed));
  EXPECT_EQ(line.port.tasks.size(), 4u);  // unknown task 9 never reaches the vehicle
  EXPECT_EQ(line.emu.counters().tasks_started, 3u);
  EXPECT_EQ(line.emu.counters().tasks_failed, 3u);
}

TEST(N1Emulator, MovementControlOnlyWhileInControlNeverAcked) {
  Line line;
  line.activate();
  const MovementControl m{0x2A, 5.0f, -3.0f, 42.5f, 10.0f};
  line.send(line.frame(0, 0x42, m));
  EXPECT_TRUE(line.port.setpoints.empty());
  EXPECT_EQ(line.emu.counters().setpoints_ignored, 1u);
  line.obtain();
  line.now_ns = 123 * kMs;
  line.acks.clear();
  line.send(line.frame(0, 0x43, m));
  line.send(line.frame(0, 0x43, m));  // session 0: no de-duplication, applied again
  line.send(line.frame(0, 0x44, MovementControl{0xFF, 0, 0, 0, 0}));
  line.tick();
  EXPECT_TRUE(line.acks.empty());
  ASSERT_EQ(line.port.setpoints.size(), 2u);
  EXPECT_EQ(line.port.setpoints[0], m);
  EXPECT_EQ(line.port.setpoint_t_ns[0], 123 * kMs);
  EXPECT_EQ(line.emu.counters().setpoints_applied, 2u);
  EXPECT_EQ(line.emu.counters().setpoints_invalid, 1u);
  // Velocity mode flags are forwarded as received.
  const MovementControl vel{0x4A, 1.0f, 0.5f, -0.2f, 3.0f};
  line.send(line.frame(0, 0x45, vel));
  ASSERT_EQ(line.port.setpoints.size(), 3u);
  EXPECT_EQ(line.port.setpoints[2], vel);
}

TEST(N1Emulator, BroadcastAt50HzGivesExactly500FramesIn10s) {
  Line line;
  auto ack = line.request(2, 1, SetBroadcastFrequencyRequest::all(BroadcastRate::k50Hz));
  EXPECT_EQ(line.code_of(ack), 0);
  // The slot grid starts at the first tick (t = 0, which also carried the ACK): [0, 10 s).
  for (int64_t t = 0; t < 10'000 * kMs; t += kMs) {
    line.now_ns = t;
    line.tick();
  }
  ASSERT_EQ(line.pushes.size(), 500u);
  EXPECT_EQ(line.emu.counters().broadcasts_sent, 500u);
  for (const Frame& f : line.pushes) {
    EXPECT_EQ(f.bytes.size(), 142u);
    EXPECT_EQ(f.header.session, 0);
    auto b = decode_broadcast(f.data, BroadcastLayout::kM100);
    ASSERT_TRUE(b) << b.message();
    EXPECT_EQ(b->presence(), kBroadcastAllItems);
  }
  // SEQ counts up by one per frame.
  EXPECT_EQ(static_cast<uint16_t>(line.pushes.back().header.seq - line.pushes.front().header.seq), 499);
}

TEST(N1Emulator, PerItemRatesAndUnchanged) {
  Line line;
  SetBroadcastFrequencyRequest f = SetBroadcastFrequencyRequest::all(BroadcastRate::kOff);
  f.rates[static_cast<size_t>(BroadcastItem::kAttitude)] = BroadcastRate::k100Hz;
  f.rates[static_cast<size_t>(BroadcastItem::kVelocity)] = BroadcastRate::k50Hz;
  f.rates[static_cast<size_t>(BroadcastItem::kFlightStatus)] = BroadcastRate::k10Hz;
  f.rates[static_cast<size_t>(BroadcastItem::kBattery)] = BroadcastRate::k1Hz;
  EXPECT_EQ(line.code_of(line.request(2, 1, f)), 0);
  // "unchanged" everywhere keeps the rates.
  SetBroadcastFrequencyRequest keep;
  keep.rates.fill(BroadcastRate::kUnchanged);
  EXPECT_EQ(line.code_of(line.request(2, 2, keep)), 0);
  EXPECT_EQ(line.emu.broadcast_rates(), f.rates);
  int counts[kBroadcastItemCount] = {};
  for (int64_t t = 0; t < 10'000 * kMs; t += 2 * kMs) {
    line.now_ns = t;
    line.tick();
  }
  for (const Frame& fr : line.pushes) {
    auto b = decode_broadcast(fr.data, BroadcastLayout::kM100);
    ASSERT_TRUE(b) << b.message();
    for (size_t i = 0; i < kBroadcastItemCount; ++i) counts[i] += b->has(static_cast<BroadcastItem>(i));
  }
  EXPECT_EQ(line.pushes.size(), 1000u);
  EXPECT_EQ(counts[1], 1000);
  EXPECT_EQ(counts[3], 500);
  EXPECT_EQ(counts[9], 100);
  EXPECT_EQ(counts[10], 10);
  EXPECT_EQ(counts[0] + counts[2] + counts[11], 0);
}

TEST(N1Emulator, PowerUpRatesAndNoBurstAfterLateTick) {
  FakePort port;
  N1EmulatorOptions o;  // defaults: 12 items at 50 Hz from power-up
  N1Emulator emu(port, o);
  StreamDecoder rx;
  EXPECT_EQ(rx.feed(emu.tick(0)).size(), 1u);
  EXPECT_EQ(rx.feed(emu.tick(1 * kMs)).size(), 0u);
  EXPECT_EQ(rx.feed(emu.tick(1'000 * kMs)).size(), 1u);  // late: one frame, not 50
  EXPECT_EQ(rx.feed(emu.tick(1'020 * kMs)).size(), 1u);
}

TEST(N1Emulator, BroadcastContentFollowsTelemetryAndAuthority) {
  Line line;
  line.port.telemetry_.tick_400hz = 4000;
  line.port.telemetry_.q_n_d = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  line.port.telemetry_.v_n_mps = Eigen::Vector3d(1.0, -2.0, 0.5);
  line.port.telemetry_.battery_pct = 77;
  line.activate();
  line.obtain();
  EXPECT_EQ(line.code_of(line.request(2, 1, SetBroadcastFrequencyRequest::all(BroadcastRate::k50Hz))), 0);
  line.pushes.clear();
  line.now_ns += 20 * kMs;
  line.tick();
  ASSERT_FALSE(line.pushes.empty());
  auto b = decode_broadcast(line.pushes.back().data, BroadcastLayout::kM100);
  ASSERT_TRUE(b) << b.message();
  EXPECT_EQ(b->time->ticks_400hz, 4000u);
  EXPECT_FLOAT_EQ(b->attitude->w, static_cast<float>(std::cos(0.15)));
  EXPECT_FLOAT_EQ(b->attitude->z, static_cast<float>(std::sin(0.15)));
  EXPECT_FLOAT_EQ(b->velocity->y, -2.0f);
  EXPECT_EQ(*b->battery_pct, 77);
  EXPECT_EQ(b->remote_control->mode, kRcModeF);
  EXPECT_EQ(b->control_info->device, kControlDeviceOnboard);
}

TEST(N1Emulator, OlderFirmwareUsesOlderLayout) {
  N1EmulatorOptions o = quiet_options();
  o.firmware_version = make_version(2, 3, 10, 0);
  o.power_up_rates = N1EmulatorOptions::default_power_up_rates();
  Line line(o);
  auto ack = line.request(2, 1, GetVersionRequest{});
  ASSERT_TRUE(ack);
  auto v = decode<VersionReply>(ack->data);
  ASSERT_TRUE(v);
  ASSERT_EQ(*layout_from_version_name(v->version_name), BroadcastLayout::kM100Pre31);
  ASSERT_FALSE(line.pushes.empty());
  EXPECT_EQ(line.pushes[0].bytes.size(), 142u - 7u);
  EXPECT_TRUE(decode_broadcast(line.pushes[0].data, BroadcastLayout::kM100Pre31));
  EXPECT_FALSE(decode_broadcast(line.pushes[0].data, BroadcastLayout::kM100));
}

TEST(N1Emulator, SessionZeroNeverAckedUnknownCommandsFreeTheSession) {
  Line line;
  EXPECT_FALSE(line.request(0, 1, GetVersionRequest{}));
  EXPECT_FALSE(line.request(5, 2, Bytes{0x09, 0x09, 0x01}));
  EXPECT_EQ(line.emu.counters().unknown_commands, 1u);
  EXPECT_FALSE(line.request(5, 2, Bytes{0x09, 0x09, 0x01}));  // repeat: ignored
  EXPECT_EQ(line.emu.counters().unknown_commands, 1u);
  EXPECT_TRUE(line.request(5, 3, GetVersionRequest{}));  // new SEQ on that session is served
  // A malformed payload of a known command: counted, not acked.
  EXPECT_FALSE(line.request(6, 4, Bytes{0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(line.emu.counters().malformed_payloads, 1u);
  // ACK frames sent to the N1 are ignored.
  line.send(*encode_frame(FrameParams{2, true, 1}, Bytes{0, 0}));
  EXPECT_EQ(line.emu.counters().acks_received, 1u);
}

TEST(N1Emulator, GarbageOnTheLineBetweenRequests) {
  Line line;
  std::mt19937 rng(77);
  int answered = 0;
  for (uint16_t i = 0; i < 200; ++i) {
    Bytes g(rng() % 64);
    for (auto& b : g) b = static_cast<uint8_t>(rng() % 8 == 0 ? kSof : rng());
    line.send(g);
    Bytes req = line.frame(static_cast<uint8_t>(2 + i % 30), i, GetVersionRequest{});
    // Some requests arrive split in two chunks.
    const size_t cut = rng() % req.size();
    line.send(Bytes(req.begin(), req.begin() + static_cast<long>(cut)));
    line.send(Bytes(req.begin() + static_cast<long>(cut), req.end()));
    line.acks.clear();
    line.tick();
    answered += static_cast<int>(line.acks.size());
  }
  // A garbage tail may still hide a request behind a bogus header until more bytes come; flush.
  line.send(Bytes(kMaxFrameLen + 1, 0));
  line.acks.clear();
  line.tick();
  answered += static_cast<int>(line.acks.size());
  EXPECT_EQ(answered, 200);
  const auto& c = line.emu.counters();
  EXPECT_EQ(c.frames_in, 200u);
  EXPECT_GT(c.decoder.crc16_errors, 100u);
  EXPECT_GT(c.decoder.discarded_bytes, 1000u);
}

TEST(N1Emulator, EncryptionOnlyAfterActivation) {
  N1EmulatorOptions o = quiet_options();
  o.encryption = true;
  o.app_key_hex = kKeyHex;
  o.power_up_rates = N1EmulatorOptions::default_power_up_rates();
  Line line(o);
  Aes256Ecb aes(*parse_app_key(kKeyHex));
  // Encrypted before activation: cannot be used -> key error (plain ACK).
  auto early = line.request(3, 1, ControlAuthorityRequest{true}, &aes);
  ASSERT_TRUE(early);
  EXPECT_EQ(early->header.enc, Encryption::kNone);
  EXPECT_EQ(line.code_of(early), kAckKeyError);
  EXPECT_EQ(line.emu.counters().decrypt_failures, 1u);
  EXPECT_EQ(line.pushes.back().header.enc, Encryption::kNone);
  line.activate();  // plain, as activation frames always are
  EXPECT_TRUE(line.emu.encryption_active());
  line.cipher = &aes;
  auto ack = line.request(3, 2, ControlAuthorityRequest{true}, &aes);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->header.enc, Encryption::kAes256);
  EXPECT_EQ(line.code_of(ack), static_cast<uint16_t>(AuthorityCode::kObtainInProgress));
  // Plain requests are still answered plainly.
  auto plain = line.request(3, 3, ControlAuthorityRequest{true});
  EXPECT_EQ(plain->header.enc, Encryption::kNone);
  EXPECT_EQ(line.code_of(plain), static_cast<uint16_t>(AuthorityCode::kObtained));
  // Encrypted setpoints are applied; broadcasts are encrypted now.
  line.send(line.frame(0, 9, MovementControl{0x2A, 1, 2, 30, 4}, &aes));
  ASSERT_EQ(line.port.setpoints.size(), 1u);
  EXPECT_EQ(line.port.setpoints[0].z, 30.0f);
  line.pushes.clear();
  line.now_ns += 40 * kMs;
  line.tick();
  ASSERT_FALSE(line.pushes.empty());
  const Frame& bc = line.pushes.back();
  EXPECT_EQ(bc.header.enc, Encryption::kAes256);
  std::array<uint8_t, 1100> scratch;
  auto data = plain_data(bc.view(), &aes, scratch);
  ASSERT_TRUE(data);
  EXPECT_TRUE(decode_broadcast(*data, BroadcastLayout::kM100));
}

// The whole handshake driven by the codec's ReliableSender over a lossy in-memory line (seeded
// drops in both directions): retransmissions get stored ACKs, the two-request authority rule needs
// new requests, and every step completes.
TEST(N1Emulator, HandshakeWithReliableSenderOverLossyLine) {
  FakePort port;
  N1EmulatorOptions o = quiet_options();
  N1Emulator emu(port, o);
  ReliableSender sender;
  StreamDecoder rx;
  std::mt19937 rng(31337);
  auto lossy = [&](const Bytes& b) { return rng() % 4 == 0 ? Bytes{} : b; };  // 25 % of frames lost

  std::vector<std::pair<std::string, uint16_t>> log;
  int step = 0;  // 0 version, 1 activate, 2 frequency, 3 authority, 4 take-off, 5 done
  bool busy = false;
  auto next_request = [&]() -> Bytes {
    switch (step) {
      case 0: return encoded(GetVersionRequest{}).to_vector();
      case 1: return encoded(ActivateRequest{kAppId, 2, kM100FirmwareVersion, "kestrel"}).to_vector();
      case 2: return encoded(SetBroadcastFrequencyRequest::all(BroadcastRate::k50Hz)).to_vector();
      case 3: return encoded(ControlAuthorityRequest{true}).to_vector();
      default: return encoded(TaskRequest{1, static_cast<uint8_t>(Task::kTakeOff)}).to_vector();
    }
  };
  int broadcasts = 0;
  for (int64_t t = 0; t < 20'000 * kMs && step < 5; t += kMs) {
    if (!busy) {
      busy = true;
      ASSERT_TRUE(sender.request(next_request(), RequestPolicy{50 * kMs, 10}, [&](const SendOutcome& out) {
        busy = false;
        ASSERT_TRUE(out.acked()) << "step " << step << " timed out";
        uint16_t code = 0;
        if (step == 0) {
          auto v = decode<VersionReply>(out.ack_data);
          ASSERT_TRUE(v);
          code = v->ack_code;
        } else {
          code = decode<CodeReply>(out.ack_data)->code;
        }
        log.emplace_back(command_name(out.command), code);
        // Authority: "in progress" means send a new request.
        if (step == 3 && code == static_cast<uint16_t>(AuthorityCode::kObtainInProgress)) return;
        ++step;
      }));
    }
    for (const Bytes& f : sender.tick(t)) emu.feed(lossy(f), t);
    const auto back = emu.tick(t);
    // Drop whole frames on the way back too.
    for (const Frame& f : rx.feed(back)) {
      const Bytes kept = lossy(f.bytes);
      if (kept.empty()) continue;
      const FrameView v = *decode_frame(kept);
      if (v.header.ack) {
        sender.on_ack(v, t);
      } else {
        ++broadcasts;
      }
    }
  }
  ASSERT_EQ(step, 5);
  ASSERT_EQ(log.size(), 6u);
  EXPECT_EQ(log[3].second, static_cast<uint16_t>(AuthorityCode::kObtainInProgress));
  EXPECT_EQ(log[4].second, static_cast<uint16_t>(AuthorityCode::kObtained));
  EXPECT_EQ(log[5].second, static_cast<uint16_t>(TaskCode::kStarted));
  EXPECT_TRUE(port.in_control);
  ASSERT_EQ(port.tasks.size(), 1u);  // processed once despite retransmissions
  EXPECT_GT(sender.stats().resends, 0u);
  EXPECT_GT(emu.counters().duplicate_requests, 0u);
  EXPECT_GT(broadcasts, 0);
}

TEST(N1Emulator, OptionsAreValidated) {
  FakePort port;
  N1EmulatorOptions o;
  o.encryption = true;
  o.app_key_hex = "12";
  EXPECT_THROW(N1Emulator(port, o), std::invalid_argument);
  o = N1EmulatorOptions{};
  o.version_name = std::string(40, 'x');
  EXPECT_FALSE(o.validate());
  o = N1EmulatorOptions{};
  o.power_up_rates[0] = BroadcastRate::kUnchanged;
  EXPECT_FALSE(o.validate());
  EXPECT_TRUE(N1EmulatorOptions{}.validate());
}

}  // namespace
}  // namespace kestrel::sim
