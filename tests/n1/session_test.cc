// ReliableSender / SessionReceiver: retransmission timing, duplicates, SEQ sharing, encryption.
#include <gtest/gtest.h>

#include "common/n1/aes.h"
#include "common/n1/commands.h"
#include "common/n1/session.h"
#include "common/time/clock.h"

namespace kestrel::n1 {
namespace {

using time::kNsPerMs;

Bytes data_of(const auto& m) { return encoded(m).to_vector(); }

FrameView view(const Bytes& b) {
  auto v = decode_frame(b);
  EXPECT_TRUE(v) << v.message();
  return *v;
}

TEST(N1ReliableSender, ObtainControlResendsIdenticallyThenTimesOut) {
  time::ManualClock clock(1'000 * kNsPerMs);
  ReliableSender sender;
  std::vector<SendOutcome> outcomes;
  auto session = sender.request(data_of(ControlAuthorityRequest{true}), kControlAuthorityPolicy,
                                [&](const SendOutcome& o) { outcomes.push_back(o); });
  ASSERT_TRUE(session) << session.message();
  EXPECT_EQ(*session, 2);
  auto first = sender.tick(clock.now_ns());
  ASSERT_EQ(first.size(), 1u);
  const FrameView f = view(first[0]);
  EXPECT_EQ(f.header.session, 2);
  EXPECT_EQ(f.header.seq, 0);
  clock.advance_ns(499 * kNsPerMs);
  EXPECT_TRUE(sender.tick(clock.now_ns()).empty());
  clock.advance_ns(1 * kNsPerMs);
  auto resend = sender.tick(clock.now_ns());
  ASSERT_EQ(resend.size(), 1u);
  EXPECT_EQ(resend[0], first[0]);  // identical frame: same session and SEQ
  clock.advance_ns(499 * kNsPerMs);
  EXPECT_TRUE(sender.tick(clock.now_ns()).empty());
  EXPECT_TRUE(outcomes.empty());
  clock.advance_ns(1 * kNsPerMs);
  EXPECT_TRUE(sender.tick(clock.now_ns()).empty());  // out of sends: no third frame
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].status, SendOutcome::Status::kTimedOut);
  EXPECT_EQ(outcomes[0].sends, 2);
  EXPECT_EQ(outcomes[0].command, cmd::kControlAuthority);
  EXPECT_EQ(outcomes[0].t_ns, 2'000 * kNsPerMs);
  EXPECT_FALSE(sender.session_busy(2));
  EXPECT_EQ(sender.stats().resends, 1u);
  EXPECT_EQ(sender.stats().timed_out, 1u);
}

TEST(N1ReliableSender, AckCompletesWithPayloadAndLateAckIsUnmatched) {
  ReliableSender sender;
  std::optional<SendOutcome> outcome;
  ASSERT_TRUE(sender.request(data_of(TaskRequest{1, 4}), RequestPolicy{}, [&](const SendOutcome& o) { outcome = o; }));
  auto frames = sender.tick(0);
  ASSERT_EQ(frames.size(), 1u);
  const FrameView req = view(frames[0]);
  const Bytes ack = *encode_ack(req.header, data_of(CodeReply{2}));
  // Wrong SEQ first: not ours.
  FrameHeader other = req.header;
  other.seq = static_cast<uint16_t>(other.seq + 1);
  const Bytes wrong = *encode_ack(other, data_of(CodeReply{2}));
  EXPECT_FALSE(sender.on_ack(view(wrong), 5 * kNsPerMs));
  EXPECT_TRUE(sender.on_ack(view(ack), 10 * kNsPerMs));
  ASSERT_TRUE(outcome);
  EXPECT_TRUE(outcome->acked());
  EXPECT_EQ(outcome->t_ns, 10 * kNsPerMs);
  EXPECT_EQ(decode<CodeReply>(outcome->ack_data)->code, 2);
  EXPECT_FALSE(sender.on_ack(view(ack), 20 * kNsPerMs));  // duplicate ACK
  EXPECT_EQ(sender.stats().unmatched_acks, 2u);
  EXPECT_TRUE(sender.tick(1'000 * kNsPerMs).empty());
}

TEST(N1ReliableSender, LowestFreeSessionAndSharedSeq) {
  ReliableSender sender;
  const Bytes v = data_of(GetVersionRequest{});
  EXPECT_EQ(*sender.request(v, RequestPolicy{}, nullptr), 2);
  EXPECT_EQ(*sender.request(v, RequestPolicy{}, nullptr), 3);
  auto unreliable = sender.encode_unreliable(data_of(MovementControl{}));
  ASSERT_TRUE(unreliable);
  EXPECT_EQ(view(*unreliable).header.seq, 2);
  EXPECT_EQ(view(*unreliable).header.session, 0);
  EXPECT_EQ(*sender.request(v, RequestPolicy{}, nullptr), 4);
  auto frames = sender.tick(0);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(view(frames[0]).header.seq, 0);
  EXPECT_EQ(view(frames[1]).header.seq, 1);
  EXPECT_EQ(view(frames[2]).header.seq, 3);
  // Free session 3 by its ACK; the next request takes it again.
  EXPECT_TRUE(sender.on_ack(view(*encode_ack(view(frames[1]).header, data_of(CodeReply{0}))), 1));
  EXPECT_EQ(*sender.request(v, RequestPolicy{}, nullptr), 3);
  // Fill all sessions: 2..31 are 30 sessions.
  while (sender.pending() < 30) ASSERT_TRUE(sender.request(v, RequestPolicy{}, nullptr));
  auto full = sender.request(v, RequestPolicy{}, nullptr);
  ASSERT_FALSE(full);
  EXPECT_NE(full.message().find("busy"), std::string::npos);
  EXPECT_FALSE(sender.request(v, RequestPolicy{5 * kNsPerMs, 1}, nullptr));  // timeout < 20 ms
  EXPECT_FALSE(sender.request(Bytes{1}, RequestPolicy{}, nullptr));          // no CMD_ID
}

TEST(N1ReliableSender, CallbackMayStartTheNextRequest) {
  ReliableSender sender;
  int completions = 0;
  Completion second = [&](const SendOutcome&) { ++completions; };
  ASSERT_TRUE(sender.request(data_of(ControlAuthorityRequest{true}), RequestPolicy{20 * kNsPerMs, 1},
                             [&](const SendOutcome& o) {
                               ++completions;
                               EXPECT_TRUE(sender.request(data_of(ControlAuthorityRequest{true}), RequestPolicy{}, second));
                               EXPECT_EQ(o.session, 2);
                             }));
  EXPECT_EQ(sender.tick(0).size(), 1u);
  EXPECT_TRUE(sender.tick(20 * kNsPerMs).empty());  // times out, callback queues a new request
  EXPECT_EQ(completions, 1);
  auto next = sender.tick(21 * kNsPerMs);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(view(next[0]).header.session, 2);
  EXPECT_EQ(view(next[0]).header.seq, 1);
}

TEST(N1SessionReceiver, DeliverOnceAnswerRepeatsIgnoreWhileBusy) {
  SessionReceiver rx;
  FrameHeader h;
  h.session = 5;
  h.seq = 100;
  EXPECT_EQ(rx.on_request(h).action, SessionReceiver::Action::kDeliver);
  EXPECT_EQ(rx.on_request(h).action, SessionReceiver::Action::kIgnore);  // not yet acked
  FrameHeader h2 = h;
  h2.seq = 101;
  EXPECT_EQ(rx.on_request(h2).action, SessionReceiver::Action::kIgnore);  // busy until acked
  const Bytes ack = *encode_ack(h, data_of(CodeReply{3}));
  rx.store_ack(5, 100, ack);
  auto d = rx.on_request(h);
  EXPECT_EQ(d.action, SessionReceiver::Action::kResendAck);
  EXPECT_EQ(Bytes(d.stored_ack.begin(), d.stored_ack.end()), ack);
  EXPECT_EQ(rx.on_request(h2).action, SessionReceiver::Action::kDeliver);  // new SEQ
  rx.finish_without_ack(5);
  EXPECT_EQ(rx.on_request(h2).action, SessionReceiver::Action::kIgnore);
  FrameHeader h3 = h2;
  h3.seq = 102;
  EXPECT_EQ(rx.on_request(h3).action, SessionReceiver::Action::kDeliver);
  // Session 0: always delivered, never de-duplicated.
  FrameHeader s0;
  EXPECT_EQ(rx.on_request(s0).action, SessionReceiver::Action::kDeliver);
  EXPECT_EQ(rx.on_request(s0).action, SessionReceiver::Action::kDeliver);
  EXPECT_EQ(rx.stats().repeats_answered, 1u);
}

// Sender and receiver over a lossy in-memory link: the first request frame and the first ACK are
// lost; the request is processed exactly once and the retransmission gets the stored ACK.
TEST(N1Sessions, LossyLinkProcessesOnce) {
  time::ManualClock clock(0);
  ReliableSender sender;
  SessionReceiver rx;
  int processed = 0;
  std::optional<SendOutcome> outcome;
  ASSERT_TRUE(sender.request(data_of(TaskRequest{9, 6}), RequestPolicy{100 * kNsPerMs, 4},
                             [&](const SendOutcome& o) { outcome = o; }));
  int sent = 0, acks_sent = 0;
  for (int step = 0; step < 100 && !outcome; ++step) {
    for (const Bytes& f : sender.tick(clock.now_ns())) {
      if (sent++ == 0) continue;  // first request frame lost
      const FrameView v = view(f);
      auto d = rx.on_request(v.header);
      Bytes ack;
      if (d.action == SessionReceiver::Action::kDeliver) {
        ++processed;
        ack = *encode_ack(v.header, data_of(CodeReply{2}));
        rx.store_ack(v.header.session, v.header.seq, ack);
      } else if (d.action == SessionReceiver::Action::kResendAck) {
        ack.assign(d.stored_ack.begin(), d.stored_ack.end());
      }
      if (ack.empty() || acks_sent++ == 0) continue;  // first ACK lost
      sender.on_ack(view(ack), clock.now_ns());
    }
    clock.advance_ns(10 * kNsPerMs);
  }
  ASSERT_TRUE(outcome);
  EXPECT_TRUE(outcome->acked());
  EXPECT_EQ(outcome->sends, 3);
  EXPECT_EQ(processed, 1);
  EXPECT_EQ(rx.stats().repeats_answered, 1u);
}

TEST(N1Sessions, EncryptionSkipsActivationFrames) {
  AppKey key{};
  key[0] = 0x42;
  Aes256Ecb aes(key);
  ReliableSender sender;
  sender.set_cipher(&aes);
  std::optional<SendOutcome> outcome;
  ASSERT_TRUE(sender.request(data_of(ActivateRequest{1, 2, kM100FirmwareVersion, ""}), RequestPolicy{}, nullptr));
  ASSERT_TRUE(sender.request(data_of(ControlAuthorityRequest{true}), RequestPolicy{},
                             [&](const SendOutcome& o) { outcome = o; }));
  auto frames = sender.tick(0);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(view(frames[0]).header.enc, Encryption::kNone);
  const FrameView ctrl = view(frames[1]);
  EXPECT_EQ(ctrl.header.enc, Encryption::kAes256);
  std::array<uint8_t, 1100> scratch;
  EXPECT_EQ(Bytes(plain_data(ctrl, &aes, scratch)->begin(), plain_data(ctrl, &aes, scratch)->end()),
            data_of(ControlAuthorityRequest{true}));
  auto movement = sender.encode_unreliable(data_of(MovementControl{}));
  EXPECT_EQ(view(*movement).header.enc, Encryption::kAes256);
  EXPECT_EQ(movement->size(), 12u + 32u + 4u);
  // Encrypted ACK is decrypted for the caller.
  EXPECT_TRUE(sender.on_ack(view(*encode_ack(ctrl.header, data_of(CodeReply{3}), &aes)), 1));
  ASSERT_TRUE(outcome);
  EXPECT_EQ(decode<CodeReply>(outcome->ack_data)->code, 3);
}

}  // namespace
}  // namespace kestrel::n1
