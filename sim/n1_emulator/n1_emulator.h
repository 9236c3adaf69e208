// The simulated N1 autopilot's serial-protocol side, as a library with no I/O: bytes from the
// onboard computer go in through feed(), bytes to write back come out of tick(). Physics and
// authority state live behind AutopilotPort (sim/vehicle). Follows ../shared/docs/n1-protocol.md.
//
// Behaviour (inferences from DJI's documents are marked as such):
// - Version (00/00): replies ack 0, CRC32 of the version name, the serial number, the version name
//   ("SDK-v1.0 BETA M100-03.01.10.00" for firmware 3.1.10.0 unless options.version_name is set).
// - Activation (00/01): code 0 when app id matches and the firmware version matches
//   options.firmware_version; kServerRefused (6) for another app id, kWrongSdkVersion (8) for
//   another firmware version. Encryption, when enabled, is usable only after activation.
// - Broadcast frequency (00/10): per item rate (0 off, 1/10/50/100 Hz, 5 unchanged), ack 0.
//   Until the onboard computer sets them, the items run at options.power_up_rates: like a real N1
//   pushes at the rates configured in DJI Assistant 2 from power-up (before activation). Default
//   here: the 12 M100 items at 50 Hz, the paper's telemetry rate. Broadcast slots are on a 100 Hz
//   grid from the first tick(); a frame carries every item due in its slot; the grid never drifts
//   and a late tick() skips missed slots instead of bursting.
// - Control authority (01/00): before activation kAckNoAuthorization (0xFF01); obtain with the
//   remote not in mode F: 0 (refused). Obtain takes two requests: the first new request answers
//   3 (in progress), the next new request obtains (2). Release likewise: 4, then 1. Already in the
//   requested state: answered at once (2 or 1). A resend of the same SEQ gets the stored ACK and
//   does not count as the second request.
// - Losing authority (mode switch leaves F, or the vehicle drops it): push 02/01 (payload 0x04)
//   on session 0, once.
// - Tasks (01/01): only while the onboard computer is in control (else 1 failed); forwarded to
//   AutopilotPort::start_task: 2 started / 1 failed; unknown task codes fail.
// - Movement control (01/03, session 0): forwarded only while in control and with a valid flag;
//   otherwise ignored and counted.
// - Sessions: ACK on the request's session and SEQ (sessions 1-31), a repeat of the SEQ gets the
//   stored ACK, session 0 never acked. Replies are encrypted when the request was.
//   Before activation, control commands (01/xx) are answered with kAckNoAuthorization.
//   Unknown commands are counted and not acked (the session is freed for the next SEQ).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/n1/aes.h"
#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "common/n1/result.h"
#include "common/n1/session.h"
#include "sim/n1_emulator/autopilot_port.h"

namespace kestrel::sim {

struct N1EmulatorOptions {
  // The app id activation accepts and its AES key: by default those of the paper's vehicle
  // (../shared/data/calib/zr300_raven/dji_interface_params.yaml), as kestreld's defaults.
  uint32_t app_id = 1040678;
  std::string app_key_hex = "a41335b074411eb3408029cd0955324df2d3b84e5c0d80ed8344ae5c34e05cb2";
  bool encryption = false;        // accept (and answer) AES-256 frames after activation
  uint32_t firmware_version = n1::kM100FirmwareVersion;  // 3.1.10.0
  std::string serial_number = "KSIM-M100-0001";
  std::string version_name;       // empty: n1::m100_version_name(firmware_version)
  /// Broadcast rates from power-up until the onboard computer sets them (items 0..11 used).
  n1::BroadcastRates power_up_rates = default_power_up_rates();
  n1::DecoderOptions decoder;

  static n1::BroadcastRates default_power_up_rates();
  /// Checks key format (when encryption is on), version name length, serial number, decoder.
  n1::Status validate() const;
  /// The broadcast layout the configured firmware uses.
  n1::BroadcastLayout layout() const { return n1::layout_for_firmware(firmware_version); }
};

struct N1EmulatorCounters {
  n1::DecoderStats decoder;          // bytes in, frames, CRC16/CRC32 errors, discarded bytes ...
  uint64_t frames_in = 0;            // valid frames received
  uint64_t acks_received = 0;        // frames with the ACK bit (the N1 expects none): ignored
  uint64_t unknown_commands = 0;
  uint64_t malformed_payloads = 0;   // known command, payload that does not decode
  uint64_t decrypt_failures = 0;     // encrypted frame that cannot be decrypted (no key / not activated)
  uint64_t duplicate_requests = 0;   // repeats answered with the stored ACK
  uint64_t ignored_requests = 0;     // busy session or repeat without ACK
  uint64_t not_activated = 0;        // control commands before activation
  uint64_t acks_sent = 0;
  uint64_t broadcasts_sent = 0;
  uint64_t setpoints_applied = 0;
  uint64_t setpoints_ignored = 0;    // movement control while not in control
  uint64_t setpoints_invalid = 0;    // reserved flag values
  uint64_t authority_requests = 0;
  uint64_t authority_lost_pushes = 0;
  uint64_t tasks_started = 0;
  uint64_t tasks_failed = 0;
};

class N1Emulator {
 public:
  /// Throws std::invalid_argument when options.validate() fails.
  N1Emulator(AutopilotPort& port, N1EmulatorOptions options);

  /// Bytes from the serial line (any chunking). Requests are handled now, at `now_ns`; the replies
  /// are queued for the next tick().
  void feed(std::span<const uint8_t> bytes, int64_t now_ns);
  /// Same, at the time of the last tick().
  void feed(std::span<const uint8_t> bytes) { feed(bytes, last_tick_ns_); }
  /// Advances to `now_ns`: checks the mode-F rule (push 02/01 on loss), emits due broadcasts.
  /// Returns every byte to write since the last call: queued ACKs first, then pushes.
  std::vector<uint8_t> tick(int64_t now_ns);

  bool activated() const { return activated_; }
  bool encryption_active() const { return activated_ && cipher_ != nullptr; }
  const n1::BroadcastRates& broadcast_rates() const { return rates_; }
  n1::BroadcastLayout layout() const { return layout_; }
  const N1EmulatorCounters& counters() const;
  const N1EmulatorOptions& options() const { return options_; }
  /// The broadcast content for `t` (all 12 items) as the emulator encodes it; for tests and tools.
  static n1::Broadcast to_broadcast(const AutopilotTelemetry& t);

 private:
  void handle_frame(const n1::FrameView& frame, int64_t now_ns);
  void handle_command(const n1::FrameHeader& header, std::span<const uint8_t> data, bool encrypted,
                      int64_t now_ns);
  // Replies on the request's session/SEQ and stores the ACK for repeats; no-op for session 0.
  void reply(const n1::FrameHeader& request, std::span<const uint8_t> payload, bool encrypted);
  void reply_code(const n1::FrameHeader& request, uint16_t code, bool encrypted);
  void push(std::span<const uint8_t> data);
  uint16_t authority_request(bool obtain);
  void emit_broadcasts(int64_t now_ns);

  AutopilotPort& port_;
  N1EmulatorOptions options_;
  n1::BroadcastLayout layout_;
  std::unique_ptr<n1::Aes256Ecb> cipher_;
  n1::StreamDecoder decoder_;
  n1::SessionReceiver receiver_;
  mutable N1EmulatorCounters counters_;
  std::vector<uint8_t> out_acks_;
  std::vector<uint8_t> out_pushes_;
  uint16_t push_seq_ = 0;
  bool activated_ = false;
  n1::BroadcastRates rates_{};
  // Two-request rule: a first obtain/release was answered "in progress".
  bool obtain_pending_ = false;
  bool release_pending_ = false;
  bool was_in_control_ = false;
  // Broadcast slot grid (100 Hz).
  std::optional<int64_t> slot0_ns_;
  int64_t next_slot_ = 0;
  int64_t last_tick_ns_ = 0;
};

}  // namespace kestrel::sim
