#include "common/n1/session.h"

#include <algorithm>
#include <string>

#include "common/n1/aes.h"

namespace kestrel::n1 {

Status RequestPolicy::validate() const {
  if (timeout_ns < 20'000'000) {
    return make_error("request policy: timeout " + std::to_string(timeout_ns) + " ns is below 20 ms");
  }
  if (max_sends < 1) return make_error("request policy: max_sends " + std::to_string(max_sends) + " is below 1");
  return Ok{};
}

Result<uint8_t> ReliableSender::request(std::span<const uint8_t> data, const RequestPolicy& policy,
                                        Completion done) {
  if (auto s = policy.validate(); !s) return s.error();
  auto id = command_of(data);
  if (!id) return id.error();
  uint8_t session = 0;
  for (uint8_t s = kFirstReliableSession; s <= kMaxSession; ++s) {
    if (!sessions_[s].busy) {
      session = s;
      break;
    }
  }
  if (session == 0) {
    ++stats_.no_free_session;
    return make_error("reliable request " + command_name(*id) + ": all sessions 2..31 are busy");
  }
  const Aes256Ecb* cipher = never_encrypted(*id) ? nullptr : cipher_;
  auto frame = encode_frame(FrameParams{session, false, seq_}, data, cipher);
  if (!frame) return frame.error();
  Pending& p = sessions_[session];
  p = Pending{};
  p.busy = true;
  p.command = *id;
  p.seq = seq_++;
  p.frame = std::move(*frame);
  p.policy = policy;
  p.done = std::move(done);
  ++stats_.requests;
  return session;
}

Result<size_t> ReliableSender::encode_unreliable(std::span<const uint8_t> data, std::span<uint8_t> out) {
  auto id = command_of(data);
  if (!id) return id.error();
  const Aes256Ecb* cipher = never_encrypted(*id) ? nullptr : cipher_;
  auto n = encode_frame(FrameParams{0, false, seq_}, data, out, cipher);
  if (!n) return n.error();
  ++seq_;
  ++stats_.unreliable;
  return n;
}

Result<Bytes> ReliableSender::encode_unreliable(std::span<const uint8_t> data) {
  Bytes out(kMaxFrameLen);
  auto n = encode_unreliable(data, out);
  if (!n) return n.error();
  out.resize(*n);
  return out;
}

std::vector<Bytes> ReliableSender::tick(int64_t now_ns) {
  std::vector<Bytes> out;
  std::vector<std::pair<Completion, SendOutcome>> finished;
  for (uint8_t s = kFirstReliableSession; s <= kMaxSession; ++s) {
    Pending& p = sessions_[s];
    if (!p.busy) continue;
    if (!p.written) {
      p.written = true;
      p.sends = 1;
      p.deadline_ns = now_ns + p.policy.timeout_ns;
      ++stats_.sends;
      out.push_back(p.frame);
      continue;
    }
    if (now_ns < p.deadline_ns) continue;
    if (p.sends < p.policy.max_sends) {
      ++p.sends;
      // Keep the schedule of the first send (no drift when tick() runs late).
      p.deadline_ns += p.policy.timeout_ns;
      if (p.deadline_ns <= now_ns) p.deadline_ns = now_ns + p.policy.timeout_ns;
      ++stats_.sends;
      ++stats_.resends;
      out.push_back(p.frame);
      continue;
    }
    SendOutcome o;
    o.status = SendOutcome::Status::kTimedOut;
    o.command = p.command;
    o.session = s;
    o.seq = p.seq;
    o.sends = p.sends;
    o.t_ns = now_ns;
    ++stats_.timed_out;
    finished.emplace_back(std::move(p.done), std::move(o));
    p = Pending{};
  }
  // Callbacks run after the table is consistent, so they may start new requests.
  for (auto& [done, outcome] : finished) {
    if (done) done(outcome);
  }
  return out;
}

bool ReliableSender::on_ack(const FrameView& ack, int64_t now_ns) {
  const uint8_t s = ack.header.session;
  if (!ack.header.ack || s < kFirstReliableSession || s > kMaxSession || !sessions_[s].busy ||
      !sessions_[s].written || sessions_[s].seq != ack.header.seq) {
    ++stats_.unmatched_acks;
    return false;
  }
  Pending& p = sessions_[s];
  SendOutcome o;
  o.status = SendOutcome::Status::kAcked;
  o.command = p.command;
  o.session = s;
  o.seq = p.seq;
  o.sends = p.sends;
  o.t_ns = now_ns;
  if (ack.header.enc == Encryption::kNone) {
    o.ack_data.assign(ack.data.begin(), ack.data.end());
  } else {
    std::array<uint8_t, kMaxDataLen + kAesBlockLen> scratch;
    auto plain = plain_data(ack, cipher_, scratch);
    if (!plain) {
      // An ACK we cannot read does not complete the request; the resend goes on.
      ++stats_.unmatched_acks;
      return false;
    }
    o.ack_data.assign(plain->begin(), plain->end());
  }
  Completion done = std::move(p.done);
  p = Pending{};
  ++stats_.acked;
  if (done) done(o);
  return true;
}

std::optional<int64_t> ReliableSender::next_deadline_ns() const {
  std::optional<int64_t> t;
  for (uint8_t s = kFirstReliableSession; s <= kMaxSession; ++s) {
    const Pending& p = sessions_[s];
    if (!p.busy) continue;
    const int64_t d = p.written ? p.deadline_ns : INT64_MIN;
    if (!t || d < *t) t = d;
  }
  return t;
}

size_t ReliableSender::pending() const {
  return static_cast<size_t>(std::count_if(sessions_.begin(), sessions_.end(), [](const Pending& p) { return p.busy; }));
}

bool ReliableSender::session_busy(uint8_t session) const {
  return session <= kMaxSession && sessions_[session].busy;
}

SessionReceiver::Decision SessionReceiver::on_request(const FrameHeader& header) {
  const uint8_t s = header.session & 0x1F;
  if (s < kFirstReliableSession) {
    ++stats_.delivered;
    return {Action::kDeliver, {}};
  }
  Slot& slot = slots_[s];
  switch (slot.state) {
    case Slot::State::kIdle:
      break;
    case Slot::State::kBusy:
      ++stats_.ignored_busy;
      return {Action::kIgnore, {}};
    case Slot::State::kAcked:
      if (header.seq == slot.seq) {
        ++stats_.repeats_answered;
        return {Action::kResendAck, slot.ack};
      }
      break;
    case Slot::State::kDone:
      if (header.seq == slot.seq) {
        ++stats_.ignored_busy;
        return {Action::kIgnore, {}};
      }
      break;
  }
  slot.state = Slot::State::kBusy;
  slot.seq = header.seq;
  slot.ack.clear();
  ++stats_.delivered;
  return {Action::kDeliver, {}};
}

void SessionReceiver::store_ack(uint8_t session, uint16_t seq, std::span<const uint8_t> ack_frame) {
  if (session < kFirstReliableSession || session > kMaxSession) return;
  Slot& slot = slots_[session];
  slot.state = Slot::State::kAcked;
  slot.seq = seq;
  slot.ack.assign(ack_frame.begin(), ack_frame.end());
}

void SessionReceiver::finish_without_ack(uint8_t session) {
  if (session < kFirstReliableSession || session > kMaxSession) return;
  slots_[session].state = Slot::State::kDone;
  slots_[session].ack.clear();
}

Result<Bytes> encode_ack(const FrameHeader& request, std::span<const uint8_t> reply,
                         const Aes256Ecb* cipher) {
  return encode_frame(FrameParams{request.session, true, request.seq}, reply, cipher);
}

}  // namespace kestrel::n1
