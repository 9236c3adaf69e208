// A scripted N1 autopilot for the driver's tests, built from the real codec (common/n1): it decodes
// the driver's frames, answers per a script (codes, silences), broadcasts at 50 Hz on a simulated
// clock and records what the driver sent. Not a model of the vehicle (that is kestrel-sim's job).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "common/n1/aes.h"
#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "common/n1/session.h"

namespace kestrel::daemon::testing {

struct ReceivedFrame {
  int64_t t_ns = 0;
  n1::FrameHeader header;
  n1::CommandId id;
  n1::Bytes data;  // plain DATA (CMD_SET, CMD_ID, payload)
};

class ScriptedN1 {
 public:
  // --- script ---
  std::deque<uint16_t> activation_codes;  // next activation answers; 0 when empty
  int drop_version_requests = 0;          // ignore this many version frames (sends)
  bool answer_version = true;
  uint16_t task_code = 2;                 // 2 started, 1 failed
  bool broadcasting = false;              // starts when the frequency is set
  bool auto_start_broadcast = true;
  int16_t rc_mode = n1::kRcModeF;
  uint8_t control_device = 0;             // 2 while the onboard computer is in control
  bool release_in_progress_first = true;
  int64_t broadcast_period_ns = 20'000'000;
  uint32_t ticks_400hz = 1000;
  n1::Broadcast broadcast_template = default_broadcast();

  // Decrypts encrypted requests and encrypts their replies when set.
  std::unique_ptr<n1::Aes256Ecb> cipher;

  // --- record ---
  std::vector<ReceivedFrame> frames;  // every command frame the driver sent (repeats included)

  static n1::Broadcast default_broadcast() {
    n1::Broadcast b;
    b.time = n1::TimeItem{0, 0, 0};
    b.attitude = n1::QuaternionItem{1, 0, 0, 0};
    b.acceleration = n1::Vector3fItem{0, 0, 0};
    b.velocity = n1::VelocityItem{0, 0, 0, 1};
    b.angular_rate_radps = n1::Vector3fItem{0, 0, 0};
    b.position = n1::PositionItem{0.8, 0.15, 100.0f, 0.0f, 4};
    b.magnetometer = n1::MagnetometerItem{1, 2, 3};
    b.remote_control = n1::RemoteControlItem{0, 0, 0, 0, n1::kRcModeF, 0};
    b.gimbal = n1::GimbalItem{0, 0, 0, 0};
    b.flight_status = 1;
    b.battery_pct = 90;
    b.control_info = n1::ControlInfoItem{1, 0};
    return b;
  }

  /// Bytes the driver wrote.
  void on_bytes(std::span<const uint8_t> bytes, int64_t now_ns) {
    decoder_.feed(bytes, [&](const n1::FrameView& f) { handle(f, now_ns); });
  }

  /// Bytes the autopilot writes at `now_ns` (answers, broadcasts, pushes).
  n1::Bytes take_output(int64_t now_ns) {
    if (broadcasting && now_ns >= next_broadcast_ns_) {
      if (next_broadcast_ns_ == 0) next_broadcast_ns_ = now_ns;
      next_broadcast_ns_ += broadcast_period_ns;
      send_broadcast();
      ticks_400hz += 8;
    }
    n1::Bytes out = std::move(out_);
    out_.clear();
    return out;
  }

  /// Skips one broadcast slot (the driver should count a gap).
  void skip_broadcast_slot() { ticks_400hz += 8; next_broadcast_ns_ += broadcast_period_ns; }

  /// Encodes a broadcast now from the template (time, RC, control info filled in).
  void send_broadcast() {
    n1::Broadcast b = broadcast_template;
    if (b.time) b.time->ticks_400hz = ticks_400hz;
    if (b.remote_control) b.remote_control->mode = rc_mode;
    if (b.control_info) b.control_info->device = control_device;
    n1::DataBuffer data;
    if (!n1::encode(b, n1::BroadcastLayout::kM100, data)) return;
    append_frame(0, false, seq_++, data.bytes());
  }

  /// Pushes 02/01 (control authority lost) on a reliable session as the autopilot.
  void push_authority_lost() {
    control_device = 0;
    const n1::DataBuffer data = n1::encoded(n1::ControlAuthorityLost{});
    append_frame(2, false, seq_++, data.bytes());
  }

  /// Raw bytes (garbage, corrupt frames) into the output.
  void inject(std::span<const uint8_t> bytes) { out_.insert(out_.end(), bytes.begin(), bytes.end()); }

  size_t count(n1::CommandId id) const {
    size_t n = 0;
    for (const auto& f : frames) n += f.id == id;
    return n;
  }
  std::vector<n1::MovementControl> movement_commands() const {
    std::vector<n1::MovementControl> out;
    for (const auto& f : frames) {
      if (f.id == n1::cmd::kMovementControl) out.push_back(*n1::decode<n1::MovementControl>(f.data));
    }
    return out;
  }
  std::vector<int64_t> movement_times() const {
    std::vector<int64_t> out;
    for (const auto& f : frames) {
      if (f.id == n1::cmd::kMovementControl) out.push_back(f.t_ns);
    }
    return out;
  }
  const n1::DecoderStats& decoder_stats() const { return decoder_.stats(); }

 private:
  void append_frame(uint8_t session, bool ack, uint16_t seq, std::span<const uint8_t> data) {
    auto frame = n1::encode_frame(n1::FrameParams{session, ack, seq}, data);
    if (frame) out_.insert(out_.end(), frame->begin(), frame->end());
  }

  void reply(const n1::FrameHeader& request, std::span<const uint8_t> reply_data) {
    const n1::Aes256Ecb* c = request.enc == n1::Encryption::kAes256 ? cipher.get() : nullptr;
    auto ack = n1::encode_ack(request, reply_data, c);
    if (!ack) return;
    receiver_.store_ack(request.session, request.seq, *ack);
    out_.insert(out_.end(), ack->begin(), ack->end());
  }
  void reply_code(const n1::FrameHeader& request, uint16_t code) {
    const n1::DataBuffer d = n1::encoded(n1::CodeReply{code});
    reply(request, d.bytes());
  }

  void handle(const n1::FrameView& f, int64_t now_ns) {
    if (f.header.ack) return;  // the driver's ACKs of our pushes
    std::array<uint8_t, n1::kMaxFrameLen> scratch{};
    auto plain = n1::plain_data(f, cipher.get(), scratch);
    if (!plain) return;
    auto id = n1::command_of(*plain);
    if (!id) return;
    frames.push_back(ReceivedFrame{now_ns, f.header, *id, n1::Bytes(plain->begin(), plain->end())});
    const std::span<const uint8_t> data = frames.back().data;
    if (*id == n1::cmd::kGetVersion && (drop_version_requests > 0 || !answer_version)) {
      if (drop_version_requests > 0) --drop_version_requests;
      return;  // lost on the line: the receiver never saw it
    }
    const auto decision = receiver_.on_request(f.header);
    if (decision.action == n1::SessionReceiver::Action::kResendAck) {
      out_.insert(out_.end(), decision.stored_ack.begin(), decision.stored_ack.end());
      return;
    }
    if (decision.action == n1::SessionReceiver::Action::kIgnore) return;

    if (*id == n1::cmd::kGetVersion) {
      n1::VersionReply v;
      v.version_crc = 0x12345678;
      v.serial_number = "PM100SIM0001";
      v.version_name = n1::m100_version_name(n1::kM100FirmwareVersion);
      const n1::DataBuffer d = n1::encoded(v);
      reply(f.header, d.bytes());
    } else if (*id == n1::cmd::kActivate) {
      uint16_t code = 0;
      if (!activation_codes.empty()) {
        code = activation_codes.front();
        activation_codes.pop_front();
      }
      reply_code(f.header, code);
    } else if (*id == n1::cmd::kSetBroadcastFrequency) {
      reply_code(f.header, 0);
      if (auto_start_broadcast) broadcasting = true;
    } else if (*id == n1::cmd::kControlAuthority) {
      const bool obtain = n1::decode<n1::ControlAuthorityRequest>(data)->obtain;
      if (obtain) {
        if (rc_mode != n1::kRcModeF) {
          reply_code(f.header, 0);  // refused
          obtain_requests_ = 0;
        } else if (control_device == 2) {
          reply_code(f.header, 2);
        } else if (++obtain_requests_ < 2) {
          reply_code(f.header, 3);  // the first request: in progress
        } else {
          obtain_requests_ = 0;
          control_device = 2;
          reply_code(f.header, 2);
        }
      } else {
        if (release_in_progress_first && ++release_requests_ < 2) {
          reply_code(f.header, 4);
        } else {
          release_requests_ = 0;
          control_device = 0;
          reply_code(f.header, 1);
        }
      }
    } else if (*id == n1::cmd::kTask) {
      reply_code(f.header, task_code);
    } else if (f.header.session >= 1) {
      receiver_.finish_without_ack(f.header.session);
    }
  }

  n1::StreamDecoder decoder_;
  n1::SessionReceiver receiver_;
  n1::Bytes out_;
  uint16_t seq_ = 0;
  int64_t next_broadcast_ns_ = 0;
  int obtain_requests_ = 0;
  int release_requests_ = 0;
};

}  // namespace kestrel::daemon::testing
