// The N1 broadcast (CMD 02/00, from the autopilot): a u16 presence bit field, then only the items
// present, in bit order (../shared/docs/n1-protocol.md, "Broadcast items").
//
// M100 items (firmware >= 3.1.0.0), sizes in bytes:
//   0 time 9 (u32 ticks of 1/400 s, u32 ns, u8 sync flag)   1 attitude quaternion 16 (w, x, y, z)
//   2 acceleration 12        3 velocity 13 (NED + u8 health)   4 angular rate 12 (rad/s)
//   5 position 25 (f64 lat, f64 lon [rad], f32 altitude, f32 height [m], u8 health)
//   6 magnetometer 6 (3 x i16)   7 remote control 12 (6 x i16)   8 gimbal 13 (3 x f32 + u8)
//   9 flight status 1   10 battery 1 [%]   11 control info 2 (u8 mode, u8 device)
// All 12: DATA = 2 + 2 + 122 = 126 bytes, frame 142 bytes.
//
// Firmware before 3.1.0.0 (layout kM100Pre31): time is the u32 ticks only (4), the gimbal has no
// trailing byte (12) and control info is one byte (1). Which byte survives is not stated in the
// 3.x docs; the 2.3 protocol doc names that single byte "control device" (bits 0-2), so this codec
// reads it as ControlInfoItem::device (mode = 0).
// N3/A3 layouts (GPS and RTK items after position) are not supported: layout_from_version_name()
// rejects them.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "common/n1/bytes.h"
#include "common/n1/result.h"

namespace kestrel::n1 {

enum class BroadcastLayout : uint8_t {
  kM100 = 0,       // firmware >= 3.1.0.0 (the M100 of the paper: 3.1.10.0)
  kM100Pre31 = 1,  // firmware < 3.1.0.0
};
const char* layout_name(BroadcastLayout layout);

/// The layout the autopilot with firmware `fw` (e.g. 0x03010A00) uses.
BroadcastLayout layout_for_firmware(uint32_t fw);
/// Firmware version from a version name such as "SDK-v1.0 BETA M100-03.01.10.00" (the digits after
/// "M100-": aa.bb.cc.dd, decimal). Error when no M100 version is found in the name.
Result<uint32_t> firmware_from_version_name(std::string_view version_name);
/// Layout from a version name; errors for N3/A3 names and names that do not name an M100.
Result<BroadcastLayout> layout_from_version_name(std::string_view version_name);
/// The version name the emulator reports for `fw`: "SDK-v1.0 BETA M100-03.01.10.00" for 3.1.10.0.
std::string m100_version_name(uint32_t fw);

enum class BroadcastItem : uint8_t {
  kTime = 0,
  kAttitude = 1,
  kAcceleration = 2,
  kVelocity = 3,
  kAngularRate = 4,
  kPosition = 5,
  kMagnetometer = 6,
  kRemoteControl = 7,
  kGimbal = 8,
  kFlightStatus = 9,
  kBattery = 10,
  kControlInfo = 11,
};
inline constexpr size_t kBroadcastItemCount = 12;
/// Presence bits the M100 defines (0..11).
inline constexpr uint16_t kBroadcastAllItems = 0x0FFF;
const char* item_name(BroadcastItem item);
/// Size of one item on the wire [bytes].
size_t item_size(BroadcastItem item, BroadcastLayout layout);
/// Size of a broadcast DATA (CMD_SET, CMD_ID, presence, items) for a presence field [bytes].
size_t broadcast_data_len(uint16_t presence, BroadcastLayout layout);

struct TimeItem {
  uint32_t ticks_400hz = 0;  // ticks of 1/400 s
  uint32_t ns = 0;           // not in kM100Pre31
  uint8_t sync_flag = 0;     // not in kM100Pre31
  friend bool operator==(const TimeItem&, const TimeItem&) = default;
};
struct QuaternionItem {  // attitude, (w, x, y, z) on the wire, FRD body -> NED
  float w = 1.0f, x = 0.0f, y = 0.0f, z = 0.0f;
  friend bool operator==(const QuaternionItem&, const QuaternionItem&) = default;
};
struct Vector3fItem {
  float x = 0.0f, y = 0.0f, z = 0.0f;
  friend bool operator==(const Vector3fItem&, const Vector3fItem&) = default;
};
struct VelocityItem {  // NED [m/s]
  float x = 0.0f, y = 0.0f, z = 0.0f;
  uint8_t health = 0;
  friend bool operator==(const VelocityItem&, const VelocityItem&) = default;
};
struct PositionItem {
  double latitude_rad = 0.0, longitude_rad = 0.0;
  float altitude_m = 0.0f, height_m = 0.0f;
  uint8_t health = 0;  // GPS health 0-5
  friend bool operator==(const PositionItem&, const PositionItem&) = default;
};
struct MagnetometerItem {
  int16_t x = 0, y = 0, z = 0;
  friend bool operator==(const MagnetometerItem&, const MagnetometerItem&) = default;
};
/// Remote control sticks -10000..10000; mode switch F = 8000.
struct RemoteControlItem {
  int16_t roll = 0, pitch = 0, yaw = 0, throttle = 0, mode = 0, gear = 0;
  friend bool operator==(const RemoteControlItem&, const RemoteControlItem&) = default;
};
inline constexpr int16_t kRcModeF = 8000;
struct GimbalItem {
  float roll = 0.0f, pitch = 0.0f, yaw = 0.0f;
  uint8_t flags = 0;  // not in kM100Pre31
  friend bool operator==(const GimbalItem&, const GimbalItem&) = default;
};
struct ControlInfoItem {
  uint8_t mode = 0;    // not in kM100Pre31
  uint8_t device = 0;  // 0 remote, 1 mobile app, 2 onboard computer (bits 0-2)
  friend bool operator==(const ControlInfoItem&, const ControlInfoItem&) = default;
};
inline constexpr uint8_t kControlDeviceOnboard = 2;

/// One broadcast: every item optional; presence() follows the items set.
struct Broadcast {
  std::optional<TimeItem> time;
  std::optional<QuaternionItem> attitude;
  std::optional<Vector3fItem> acceleration;
  std::optional<VelocityItem> velocity;
  std::optional<Vector3fItem> angular_rate_radps;
  std::optional<PositionItem> position;
  std::optional<MagnetometerItem> magnetometer;
  std::optional<RemoteControlItem> remote_control;
  std::optional<GimbalItem> gimbal;
  std::optional<uint8_t> flight_status;  // 1 standby, 2 take-off, 3 in air, 4 landing, 5 landed
  std::optional<uint8_t> battery_pct;
  std::optional<ControlInfoItem> control_info;

  uint16_t presence() const;
  bool has(BroadcastItem item) const { return (presence() >> static_cast<int>(item)) & 1u; }
  /// Keeps only the items whose bit is set in `mask`.
  void keep_only(uint16_t mask);
  friend bool operator==(const Broadcast&, const Broadcast&) = default;
};

/// Writes the broadcast DATA (CMD_SET 02, CMD_ID 00, presence, items) in `layout`. Fields the
/// layout does not carry are not written.
Status encode(const Broadcast& b, BroadcastLayout layout, DataBuffer& out);
/// Parses a broadcast DATA (starting with CMD_SET, CMD_ID). Rejects a wrong command, presence bits
/// 12-15, and any length that differs from what the presence field implies, naming the item and
/// offset. Fields the layout does not carry are left at their defaults.
Result<Broadcast> decode_broadcast(std::span<const uint8_t> data, BroadcastLayout layout);

}  // namespace kestrel::n1
