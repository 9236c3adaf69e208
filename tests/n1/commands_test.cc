// Encode/decode round trips and error reports for every typed command.
#include <gtest/gtest.h>

#include "common/n1/commands.h"
#include "common/n1/frame.h"

namespace kestrel::n1 {
namespace {

template <typename T>
T round_trip(const T& m) {
  DataBuffer b;
  auto s = encode(m, b);
  EXPECT_TRUE(s) << s.message();
  // Through a frame as well, so that DATA survives framing.
  auto frame = encode_frame(FrameParams{2, false, 9}, b.bytes());
  EXPECT_TRUE(frame);
  auto view = decode_frame(*frame);
  EXPECT_TRUE(view);
  auto d = decode<T>(view->data);
  EXPECT_TRUE(d) << d.message();
  return *d;
}

TEST(N1Commands, GetVersion) {
  DataBuffer b;
  ASSERT_TRUE(encode(GetVersionRequest{}, b));
  EXPECT_EQ(b.to_vector(), (Bytes{0x00, 0x00, 0x00}));
  EXPECT_EQ(round_trip(GetVersionRequest{}), GetVersionRequest{});
}

TEST(N1Commands, VersionReply) {
  VersionReply v{0, 0xDEADBEEF, "SN12345", "SDK-v1.0 BETA M100-03.01.10.00"};
  DataBuffer b;
  ASSERT_TRUE(encode(v, b));
  EXPECT_EQ(b.size(), 2u + 4u + 8u + 32u);
  EXPECT_EQ(round_trip(v), v);
  VersionReply empty_serial{3, 1, "", std::string(32, 'x')};
  EXPECT_EQ(round_trip(empty_serial), empty_serial);
  EXPECT_FALSE(encode(VersionReply{0, 0, "", std::string(33, 'x')}, b));
  // A name cut short is reported with its offset.
  ASSERT_TRUE(encode(v, b));
  auto bytes = b.to_vector();
  bytes.pop_back();
  auto d = decode<VersionReply>(bytes);
  ASSERT_FALSE(d);
  EXPECT_NE(d.message().find("offset 14"), std::string::npos) << d.message();
  EXPECT_FALSE(decode<VersionReply>(Bytes{0, 0, 1, 2, 3, 4, 'a', 'b'}));  // serial without NUL
}

TEST(N1Commands, Activate) {
  ActivateRequest a{1234567, 2, kM100FirmwareVersion, "com.example.kestrel"};
  DataBuffer b;
  ASSERT_TRUE(encode(a, b));
  EXPECT_EQ(b.size(), 2u + 44u);
  // Firmware version at DATA offset 10, 0x03010A00 little-endian: 00 0a 01 03.
  EXPECT_EQ(b.bytes()[10], 0x00);
  EXPECT_EQ(b.bytes()[11], 0x0A);
  EXPECT_EQ(b.bytes()[12], 0x01);
  EXPECT_EQ(b.bytes()[13], 0x03);
  EXPECT_EQ(round_trip(a), a);
  EXPECT_FALSE(encode(ActivateRequest{1, 2, 3, std::string(33, 'b')}, b));
  EXPECT_FALSE(decode<ActivateRequest>(Bytes{0x00, 0x01, 1, 2, 3}));
}

TEST(N1Commands, CodeReplies) {
  for (uint16_t code : {0, 1, 2, 3, 4, 8, 0xFF01}) EXPECT_EQ(round_trip(CodeReply{code}).code, code);
  EXPECT_EQ(decode<CodeReply>(Bytes{2})->code, 2);
  EXPECT_FALSE(decode<CodeReply>(Bytes{}));
  EXPECT_FALSE(decode<CodeReply>(Bytes{1, 2, 3}));
}

TEST(N1Commands, BroadcastFrequency) {
  auto f = SetBroadcastFrequencyRequest::all(BroadcastRate::k50Hz);
  f.rates[10] = BroadcastRate::k1Hz;
  f.rates[3] = BroadcastRate::kUnchanged;
  DataBuffer b;
  ASSERT_TRUE(encode(f, b));
  EXPECT_EQ(b.size(), 2u + 16u);
  EXPECT_EQ(round_trip(f), f);
  Bytes bad = b.to_vector();
  bad[2 + 7] = 9;
  auto d = decode<SetBroadcastFrequencyRequest>(bad);
  ASSERT_FALSE(d);
  EXPECT_NE(d.message().find("item 7"), std::string::npos) << d.message();
  EXPECT_EQ(rate_hz(BroadcastRate::k100Hz), 100);
  EXPECT_EQ(rate_hz(BroadcastRate::kOff), 0);
}

TEST(N1Commands, ControlAuthorityAndTask) {
  EXPECT_EQ(round_trip(ControlAuthorityRequest{true}).obtain, true);
  EXPECT_EQ(round_trip(ControlAuthorityRequest{false}).obtain, false);
  EXPECT_FALSE(decode<ControlAuthorityRequest>(Bytes{0x01, 0x00, 7}));
  for (Task t : {Task::kGoHome, Task::kTakeOff, Task::kLand}) {
    TaskRequest r{17, static_cast<uint8_t>(t)};
    EXPECT_EQ(round_trip(r), r);
  }
  DataBuffer b;
  ASSERT_TRUE(encode(TaskRequest{5, 6}, b));
  EXPECT_EQ(b.to_vector(), (Bytes{0x01, 0x01, 5, 6}));
}

TEST(N1Commands, MovementControlAndWrongCommand) {
  MovementControl m{0x4A, 1.5f, -2.25f, 0.5f, -90.0f};
  EXPECT_EQ(round_trip(m), m);
  DataBuffer b;
  ASSERT_TRUE(encode(m, b));
  auto wrong = decode<TaskRequest>(b.bytes());
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.message().find("movement control (01/03)"), std::string::npos) << wrong.message();
  EXPECT_FALSE(decode<MovementControl>(std::span(b.data(), 18)));
}

TEST(N1Commands, AuthorityLostPush) {
  EXPECT_EQ(round_trip(ControlAuthorityLost{}).reason, 0x04);
  EXPECT_EQ(decode<ControlAuthorityLost>(Bytes{0x02, 0x01})->reason, 0);
}

TEST(N1MovementFlag, PaperFlagAndAllValidBytes) {
  const auto f = MovementFlag::from_byte(0x2A);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->horizontal, HorizontalMode::kAngle);
  EXPECT_EQ(f->vertical, VerticalMode::kThrust);
  EXPECT_EQ(f->yaw, YawMode::kRate);
  EXPECT_EQ(f->frame, ControlFrame::kBody);
  EXPECT_FALSE(f->stable);
  EXPECT_EQ(MovementFlag{}.to_byte(), 0x2A);
  int valid = 0;
  for (int v = 0; v < 256; ++v) {
    auto p = MovementFlag::from_byte(static_cast<uint8_t>(v));
    if (!p) continue;
    ++valid;
    EXPECT_EQ(p->to_byte(), v);
  }
  EXPECT_EQ(valid, 3 * 3 * 2 * 2 * 2);
  MovementFlag vel{HorizontalMode::kVelocity, VerticalMode::kVelocity, YawMode::kRate, ControlFrame::kGround, true};
  EXPECT_EQ(vel.to_byte(), 0x49);
  auto bad = MovementFlag::from_byte(0xC0);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("horizontal"), std::string::npos);
}

TEST(N1Commands, NamesAndEncryptionRule) {
  EXPECT_EQ(command_name(cmd::kTask), "task (01/01)");
  EXPECT_EQ(command_name(CommandId{5, 7}), "unknown command 05/07");
  EXPECT_TRUE(never_encrypted(cmd::kGetVersion));
  EXPECT_TRUE(never_encrypted(cmd::kActivate));
  EXPECT_TRUE(never_encrypted(cmd::kSetBroadcastFrequency));
  EXPECT_FALSE(never_encrypted(cmd::kControlAuthority));
  EXPECT_FALSE(never_encrypted(cmd::kMovementControl));
}

}  // namespace
}  // namespace kestrel::n1
