// Session logic of the OPEN protocol, no I/O (../shared/docs/n1-protocol.md, "Sessions").
//
// ReliableSender: requests on the lowest free session 2..31, resent identically (same session and
// SEQ) every timeout until acked or out of sends. One SEQ counter for all sessions of the sender,
// unreliable frames (session 0) included.
// SessionReceiver: per session, deliver a new SEQ once; answer a repeat of the SEQ with the stored
// ACK; ignore new frames on a session that has a delivered, not yet acked frame.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "common/n1/bytes.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "common/n1/result.h"

namespace kestrel::n1 {

class Aes256Ecb;

/// How one reliable request is retried.
struct RequestPolicy {
  int64_t timeout_ns = 100'000'000;  // wait before resending / giving up [ns], >= 20 ms
  int max_sends = 3;                 // sends in total, first one included, >= 1
  Status validate() const;
};
/// Obtain/release control: 500 ms timeout, 2 sends (DJI SDK).
inline constexpr RequestPolicy kControlAuthorityPolicy{500'000'000, 2};
/// Activation and version query: 1 s, 3 sends.
inline constexpr RequestPolicy kActivationPolicy{1'000'000'000, 3};

/// How a reliable request ended.
struct SendOutcome {
  enum class Status { kAcked, kTimedOut };
  Status status = Status::kTimedOut;
  CommandId command;
  uint8_t session = 0;
  uint16_t seq = 0;
  int sends = 0;        // times the frame was written
  int64_t t_ns = 0;     // time of the ACK (on_ack's now_ns) or of the timeout
  Bytes ack_data;       // plaintext ACK DATA when acked
  bool acked() const { return status == Status::kAcked; }
};
using Completion = std::function<void(const SendOutcome&)>;

struct SenderStats {
  uint64_t requests = 0;        // reliable requests accepted
  uint64_t sends = 0;           // reliable frames written (first sends + resends)
  uint64_t resends = 0;
  uint64_t acked = 0;
  uint64_t timed_out = 0;
  uint64_t unmatched_acks = 0;  // ACKs for no pending (session, SEQ): late or duplicate
  uint64_t no_free_session = 0;
  uint64_t unreliable = 0;      // session-0 frames encoded
};

class ReliableSender {
 public:
  ReliableSender() = default;
  /// Encrypt requests with `cipher` from now on (nullptr: plain). Frames of commands that are
  /// never encrypted (version, activation, broadcast frequency) stay plain. Not owned.
  void set_cipher(const Aes256Ecb* cipher) { cipher_ = cipher; }

  /// Queues a reliable request (DATA = CMD_SET, CMD_ID, payload) on the lowest free session 2..31
  /// and returns that session. The frame is written by the next tick(); `done` runs exactly once,
  /// from on_ack() or tick(). Errors: bad policy, bad DATA, no free session.
  Result<uint8_t> request(std::span<const uint8_t> data, const RequestPolicy& policy,
                          Completion done);
  /// A fire-and-forget frame on session 0 (e.g. movement control), taking the next SEQ.
  Result<size_t> encode_unreliable(std::span<const uint8_t> data, std::span<uint8_t> out);
  Result<Bytes> encode_unreliable(std::span<const uint8_t> data);

  /// Frames to write now: first sends of new requests and resends that are due at `now_ns`.
  /// Requests out of sends whose last timeout expired complete as kTimedOut (callbacks run here).
  std::vector<Bytes> tick(int64_t now_ns);
  /// Offers a received ACK frame; completes the pending request with the same session and SEQ and
  /// returns true, or returns false (counted as unmatched). Decrypts with the cipher when ENC = 1.
  bool on_ack(const FrameView& ack, int64_t now_ns);

  /// Earliest time tick() has something to do (nullopt when idle).
  std::optional<int64_t> next_deadline_ns() const;
  size_t pending() const;
  bool session_busy(uint8_t session) const;
  uint16_t next_seq() const { return seq_; }
  const SenderStats& stats() const { return stats_; }

 private:
  struct Pending {
    bool busy = false;
    bool written = false;  // first send done
    CommandId command;
    uint16_t seq = 0;
    Bytes frame;
    RequestPolicy policy;
    int sends = 0;
    int64_t deadline_ns = 0;  // next resend or timeout
    Completion done;
  };
  const Aes256Ecb* cipher_ = nullptr;
  uint16_t seq_ = 0;
  std::array<Pending, kMaxSession + 1> sessions_{};
  SenderStats stats_;
};

struct ReceiverStats {
  uint64_t delivered = 0;
  uint64_t repeats_answered = 0;  // repeat of an acked SEQ answered with the stored ACK
  uint64_t ignored_busy = 0;      // frame on a session whose delivered frame is not acked yet
};

/// What to do with an incoming command frame.
class SessionReceiver {
 public:
  enum class Action {
    kDeliver,    // new: process it (and ack it on sessions >= 1)
    kResendAck,  // repeat of the last acked SEQ: write stored_ack again, do not process
    kIgnore,     // session busy (delivered, not yet acked) or repeat without a stored ACK
  };
  struct Decision {
    Action action = Action::kDeliver;
    std::span<const uint8_t> stored_ack;  // for kResendAck; valid until the next store_ack()
  };

  /// Decides for a command frame (header.ack = false). Session 0 and 1 frames are always delivered
  /// (session 0 never gets an ACK; session 1 tolerates loss and is not de-duplicated).
  Decision on_request(const FrameHeader& header);
  /// Records the ACK frame written for (session, seq): frees the session for a new SEQ, and a
  /// repeat of `seq` gets these bytes again.
  void store_ack(uint8_t session, uint16_t seq, std::span<const uint8_t> ack_frame);
  /// Frees a session whose delivered frame will not be acked (e.g. unknown command), so that a new
  /// SEQ is delivered; a repeat of the old SEQ is ignored.
  void finish_without_ack(uint8_t session);
  const ReceiverStats& stats() const { return stats_; }

 private:
  struct Slot {
    enum class State { kIdle, kBusy, kAcked, kDone } state = State::kIdle;
    uint16_t seq = 0;
    Bytes ack;
  };
  std::array<Slot, kMaxSession + 1> slots_{};
  ReceiverStats stats_;
};

/// Encodes the ACK frame for `request` (same session and SEQ, ACK bit) with `reply` as DATA,
/// encrypted when `cipher` is given.
Result<Bytes> encode_ack(const FrameHeader& request, std::span<const uint8_t> reply,
                         const Aes256Ecb* cipher = nullptr);

}  // namespace kestrel::n1
