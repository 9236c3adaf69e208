// Typed N1 commands and replies with their encoders and decoders
// (../shared/docs/n1-protocol.md, "Commands"). No I/O.
//
// A command's DATA is CMD_SET, CMD_ID, payload; an ACK's DATA is the reply payload alone.
// encode(msg, out) writes the DATA of `msg`; decode<T>(data) parses it and says what is wrong
// (which field, which offset) when it cannot.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "common/n1/bytes.h"
#include "common/n1/result.h"

namespace kestrel::n1 {

struct CommandId {
  uint8_t set = 0;
  uint8_t id = 0;
  friend bool operator==(const CommandId&, const CommandId&) = default;
};

namespace cmd {
inline constexpr CommandId kGetVersion{0x00, 0x00};
inline constexpr CommandId kActivate{0x00, 0x01};
inline constexpr CommandId kSetBroadcastFrequency{0x00, 0x10};
inline constexpr CommandId kControlAuthority{0x01, 0x00};
inline constexpr CommandId kTask{0x01, 0x01};
inline constexpr CommandId kMovementControl{0x01, 0x03};
inline constexpr CommandId kBroadcast{0x02, 0x00};
inline constexpr CommandId kControlAuthorityLost{0x02, 0x01};
}  // namespace cmd

/// "get version (00/00)" etc.; "unknown command 05/07" for others.
std::string command_name(CommandId id);
/// Version, activation and broadcast-frequency frames are never encrypted.
bool never_encrypted(CommandId id);
/// CMD_SET/CMD_ID of a command's DATA (error when shorter than 2 bytes).
Result<CommandId> command_of(std::span<const uint8_t> data);

/// Common ACK codes of the OPEN protocol (OSDK 3.x), used by the emulator for rejections.
inline constexpr uint16_t kAckSuccess = 0x0000;
inline constexpr uint16_t kAckKeyError = 0xFF00;         // could not decrypt / bad key
inline constexpr uint16_t kAckNoAuthorization = 0xFF01;  // not activated
inline constexpr uint16_t kAckNoRights = 0xFF02;         // command not allowed now

/// M100 firmware 3.1.10.0, the version the M100's SDK activates with.
inline constexpr uint32_t kM100FirmwareVersion = 0x03010A00;
constexpr uint32_t make_version(uint8_t a, uint8_t b, uint8_t c, uint8_t d) {
  return (uint32_t(a) << 24) | (uint32_t(b) << 16) | (uint32_t(c) << 8) | uint32_t(d);
}
inline constexpr size_t kVersionNameLen = 32;
inline constexpr size_t kBundleIdLen = 32;

// --- 00/00 get version -----------------------------------------------------------------------
struct GetVersionRequest {
  static constexpr CommandId kId = cmd::kGetVersion;
  uint8_t reserved = 0;  // payload: u8 0
  friend bool operator==(const GetVersionRequest&, const GetVersionRequest&) = default;
};
/// ACK: u16 ack code, u32 version CRC, serial number NUL-terminated, 32-byte version name
/// (NUL-padded). Drivers should rely only on ack_code and version_name.
struct VersionReply {
  uint16_t ack_code = kAckSuccess;
  uint32_t version_crc = 0;
  std::string serial_number;  // no NUL inside
  std::string version_name;   // at most 32 bytes, e.g. "SDK-v1.0 BETA M100-03.01.10.00"
  friend bool operator==(const VersionReply&, const VersionReply&) = default;
};

// --- 00/01 activate --------------------------------------------------------------------------
struct ActivateRequest {
  static constexpr CommandId kId = cmd::kActivate;
  uint32_t app_id = 0;
  uint32_t api_level = 2;
  uint32_t firmware_version = kM100FirmwareVersion;
  std::string bundle_id;  // at most 32 bytes, NUL-padded on the wire
  friend bool operator==(const ActivateRequest&, const ActivateRequest&) = default;
};
enum class ActivationCode : uint16_t {
  kSuccess = 0,
  kInvalidParameters = 1,
  kEncryptionError = 2,
  kNewAppId = 3,  // needs the DJI app once
  kAppNotResponding = 4,
  kNoInternet = 5,
  kServerRefused = 6,
  kAccessLevelError = 7,
  kWrongSdkVersion = 8,
};
/// ACK payload of activate, set broadcast frequency, control authority and task: one u16 code.
/// (Decoding also accepts a single byte, since some replies may be u8.)
struct CodeReply {
  uint16_t code = 0;
  friend bool operator==(const CodeReply&, const CodeReply&) = default;
};

// --- 00/10 set broadcast frequency -----------------------------------------------------------
enum class BroadcastRate : uint8_t { kOff = 0, k1Hz = 1, k10Hz = 2, k50Hz = 3, k100Hz = 4, kUnchanged = 5 };
/// Rate in Hz (0 for off; -1 for kUnchanged or unknown values).
int rate_hz(BroadcastRate rate);
inline constexpr size_t kBroadcastFrequencySlots = 16;
using BroadcastRates = std::array<BroadcastRate, kBroadcastFrequencySlots>;
struct SetBroadcastFrequencyRequest {
  static constexpr CommandId kId = cmd::kSetBroadcastFrequency;
  BroadcastRates rates{};  // one per item; M100 uses 0..11
  /// Items 0..11 at `rate`, 12..15 off.
  static SetBroadcastFrequencyRequest all(BroadcastRate rate);
  friend bool operator==(const SetBroadcastFrequencyRequest&, const SetBroadcastFrequencyRequest&) = default;
};

// --- 01/00 control authority -----------------------------------------------------------------
struct ControlAuthorityRequest {
  static constexpr CommandId kId = cmd::kControlAuthority;
  bool obtain = true;  // u8 1 obtain, 0 release
  friend bool operator==(const ControlAuthorityRequest&, const ControlAuthorityRequest&) = default;
};
enum class AuthorityCode : uint16_t {
  kRefused = 0,  // remote not in mode F
  kReleased = 1,
  kObtained = 2,
  kObtainInProgress = 3,  // send again
  kReleaseInProgress = 4,  // send again
};

// --- 01/01 task ------------------------------------------------------------------------------
enum class Task : uint8_t { kGoHome = 1, kTakeOff = 4, kLand = 6 };
struct TaskRequest {
  static constexpr CommandId kId = cmd::kTask;
  uint8_t sequence = 0;
  uint8_t task = static_cast<uint8_t>(Task::kTakeOff);  // a Task value
  friend bool operator==(const TaskRequest&, const TaskRequest&) = default;
};
enum class TaskCode : uint16_t { kFailed = 1, kStarted = 2 };

// --- 01/03 movement control ------------------------------------------------------------------
enum class HorizontalMode : uint8_t { kAngle = 0, kVelocity = 1, kPosition = 2 };
enum class VerticalMode : uint8_t { kVelocity = 0, kPosition = 1, kThrust = 2 };
enum class YawMode : uint8_t { kAngle = 0, kRate = 1 };
enum class ControlFrame : uint8_t { kGround = 0, kBody = 1 };

/// The movement-control flag byte: bits 7-6 horizontal, 5-4 vertical, 3 yaw, 2-1 frame, 0 stable.
struct MovementFlag {
  HorizontalMode horizontal = HorizontalMode::kAngle;
  VerticalMode vertical = VerticalMode::kThrust;
  YawMode yaw = YawMode::kRate;
  ControlFrame frame = ControlFrame::kBody;
  bool stable = false;

  uint8_t to_byte() const;
  /// Errors on the reserved values (horizontal or vertical 11, frame 1x).
  static Result<MovementFlag> from_byte(uint8_t flag);
  friend bool operator==(const MovementFlag&, const MovementFlag&) = default;
};
/// The paper's flag: roll/pitch angle, vertical thrust, yaw rate, body frame, not stable.
inline constexpr uint8_t kFlagAngleThrustYawRateBody = 0x2A;
/// Hold-like commands: horizontal velocity, vertical velocity, yaw rate, ground frame.
inline constexpr uint8_t kFlagVelocityYawRateGround = 0x48;

/// Documented limits of movement control (n1-protocol.md, "Limits and preconditions"). The codec
/// does not clamp; the driver does (and the simulated vehicle may model the autopilot's own limits).
inline constexpr float kMaxRollPitchDeg = 30.0f;
inline constexpr float kMaxYawRateDegps = 100.0f;
inline constexpr float kMaxVerticalVelocityMps = 4.0f;
inline constexpr float kMaxHorizontalVelocityMps = 10.0f;
inline constexpr float kMinThrustPct = 10.0f;
inline constexpr float kMaxThrustPct = 100.0f;

/// Setpoint in N1 frames: for flag 0x2A x = roll [deg], y = pitch [deg], z = thrust [%],
/// yaw = yaw rate [deg/s]; other flags per the mode (m/s, m, deg). Session 0, 35-byte frame.
struct MovementControl {
  static constexpr CommandId kId = cmd::kMovementControl;
  uint8_t flag = kFlagAngleThrustYawRateBody;
  float x = 0.0f, y = 0.0f, z = 0.0f, yaw = 0.0f;
  friend bool operator==(const MovementControl&, const MovementControl&) = default;
};

// --- 02/01 control authority lost (push) -----------------------------------------------------
/// Pushed by the autopilot when the onboard computer loses control (e.g. mode switch out of F).
/// Payload: one byte, 0x04 in DJI's documentation; decoding accepts any payload.
struct ControlAuthorityLost {
  static constexpr CommandId kId = cmd::kControlAuthorityLost;
  uint8_t reason = 0x04;
  friend bool operator==(const ControlAuthorityLost&, const ControlAuthorityLost&) = default;
};

// --- encoders (write DATA into `out`, which is cleared first) ---------------------------------
Status encode(const GetVersionRequest& m, DataBuffer& out);
Status encode(const VersionReply& m, DataBuffer& out);
Status encode(const ActivateRequest& m, DataBuffer& out);
Status encode(const CodeReply& m, DataBuffer& out);
Status encode(const SetBroadcastFrequencyRequest& m, DataBuffer& out);
Status encode(const ControlAuthorityRequest& m, DataBuffer& out);
Status encode(const TaskRequest& m, DataBuffer& out);
Status encode(const MovementControl& m, DataBuffer& out);
Status encode(const ControlAuthorityLost& m, DataBuffer& out);

/// DATA of `m` by value (aborts never: an encoding error leaves the buffer flagged as overflow and
/// empty; use encode() to see the message).
template <typename T>
DataBuffer encoded(const T& m) {
  DataBuffer b;
  if (!encode(m, b)) b.clear();
  return b;
}

// --- decoders: commands take the whole DATA (CMD_SET, CMD_ID checked), replies the ACK DATA ----
template <typename T>
Result<T> decode(std::span<const uint8_t> data);
template <> Result<GetVersionRequest> decode(std::span<const uint8_t> data);
template <> Result<VersionReply> decode(std::span<const uint8_t> data);
template <> Result<ActivateRequest> decode(std::span<const uint8_t> data);
template <> Result<CodeReply> decode(std::span<const uint8_t> data);
template <> Result<SetBroadcastFrequencyRequest> decode(std::span<const uint8_t> data);
template <> Result<ControlAuthorityRequest> decode(std::span<const uint8_t> data);
template <> Result<TaskRequest> decode(std::span<const uint8_t> data);
template <> Result<MovementControl> decode(std::span<const uint8_t> data);
template <> Result<ControlAuthorityLost> decode(std::span<const uint8_t> data);

}  // namespace kestrel::n1
