#include "common/n1/commands.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace kestrel::n1 {
namespace {

std::string hex2(uint8_t v) {
  char s[3];
  std::snprintf(s, sizeof s, "%02x", v);
  return s;
}

void put_id(CommandId id, DataBuffer& out) {
  out.clear();
  out.u8(id.set);
  out.u8(id.id);
}

Status finish(const DataBuffer& out, const char* what) {
  if (out.overflow()) return make_error(std::string(what) + ": DATA longer than 1007 bytes");
  return Ok{};
}

// Checks CMD_SET/CMD_ID and the exact payload length; returns a reader over the payload.
Result<ByteReader> open_command(std::span<const uint8_t> data, CommandId expected, size_t payload_len) {
  auto id = command_of(data);
  if (!id) return id.error();
  if (!(*id == expected)) {
    return make_error("decode " + command_name(expected) + ": DATA holds " + command_name(*id));
  }
  if (data.size() - 2 != payload_len) {
    return make_error("decode " + command_name(expected) + ": payload of " +
                      std::to_string(data.size() - 2) + " bytes, expected " + std::to_string(payload_len));
  }
  return ByteReader(data.subspan(2));
}

// A fixed-size NUL-padded string field.
void put_fixed_string(const std::string& s, size_t n, DataBuffer& out) {
  const size_t k = std::min(s.size(), n);
  out.raw(s.data(), k);
  out.zeros(n - k);
}
std::string get_fixed_string(std::span<const uint8_t> bytes) {
  size_t n = 0;
  while (n < bytes.size() && bytes[n] != 0) ++n;
  return std::string(reinterpret_cast<const char*>(bytes.data()), n);
}

}  // namespace

std::string command_name(CommandId id) {
  const std::string code = " (" + hex2(id.set) + "/" + hex2(id.id) + ")";
  if (id == cmd::kGetVersion) return "get version" + code;
  if (id == cmd::kActivate) return "activate" + code;
  if (id == cmd::kSetBroadcastFrequency) return "set broadcast frequency" + code;
  if (id == cmd::kControlAuthority) return "control authority" + code;
  if (id == cmd::kTask) return "task" + code;
  if (id == cmd::kMovementControl) return "movement control" + code;
  if (id == cmd::kBroadcast) return "broadcast" + code;
  if (id == cmd::kControlAuthorityLost) return "control authority lost" + code;
  return "unknown command " + hex2(id.set) + "/" + hex2(id.id);
}

bool never_encrypted(CommandId id) {
  return id == cmd::kGetVersion || id == cmd::kActivate || id == cmd::kSetBroadcastFrequency;
}

Result<CommandId> command_of(std::span<const uint8_t> data) {
  if (data.size() < 2) {
    return make_error("command DATA of " + std::to_string(data.size()) + " bytes, need CMD_SET and CMD_ID");
  }
  return CommandId{data[0], data[1]};
}

int rate_hz(BroadcastRate rate) {
  switch (rate) {
    case BroadcastRate::kOff: return 0;
    case BroadcastRate::k1Hz: return 1;
    case BroadcastRate::k10Hz: return 10;
    case BroadcastRate::k50Hz: return 50;
    case BroadcastRate::k100Hz: return 100;
    case BroadcastRate::kUnchanged: return -1;
  }
  return -1;
}

SetBroadcastFrequencyRequest SetBroadcastFrequencyRequest::all(BroadcastRate rate) {
  SetBroadcastFrequencyRequest r;
  r.rates.fill(BroadcastRate::kOff);
  for (size_t i = 0; i < 12; ++i) r.rates[i] = rate;
  return r;
}

uint8_t MovementFlag::to_byte() const {
  return static_cast<uint8_t>((static_cast<uint8_t>(horizontal) & 3) << 6 |
                              (static_cast<uint8_t>(vertical) & 3) << 4 |
                              (static_cast<uint8_t>(yaw) & 1) << 3 |
                              (static_cast<uint8_t>(frame) & 3) << 1 | (stable ? 1 : 0));
}

Result<MovementFlag> MovementFlag::from_byte(uint8_t flag) {
  const uint8_t h = flag >> 6, v = (flag >> 4) & 3, f = (flag >> 1) & 3;
  if (h == 3) return make_error("movement flag 0x" + hex2(flag) + ": horizontal mode bits 7-6 = 11 is reserved");
  if (v == 3) return make_error("movement flag 0x" + hex2(flag) + ": vertical mode bits 5-4 = 11 is reserved");
  if (f > 1) return make_error("movement flag 0x" + hex2(flag) + ": frame bits 2-1 = 1x is reserved");
  MovementFlag m;
  m.horizontal = static_cast<HorizontalMode>(h);
  m.vertical = static_cast<VerticalMode>(v);
  m.yaw = static_cast<YawMode>((flag >> 3) & 1);
  m.frame = static_cast<ControlFrame>(f);
  m.stable = flag & 1;
  return m;
}

// --- encoders --------------------------------------------------------------------------------

Status encode(const GetVersionRequest& m, DataBuffer& out) {
  put_id(m.kId, out);
  out.u8(m.reserved);
  return finish(out, "get version");
}

Status encode(const VersionReply& m, DataBuffer& out) {
  if (m.version_name.size() > kVersionNameLen) {
    return make_error("version reply: version name of " + std::to_string(m.version_name.size()) +
                      " bytes, max 32");
  }
  if (m.serial_number.find('\0') != std::string::npos) {
    return make_error("version reply: serial number contains a NUL");
  }
  out.clear();
  out.u16(m.ack_code);
  out.u32(m.version_crc);
  out.raw(m.serial_number.data(), m.serial_number.size());
  out.u8(0);
  put_fixed_string(m.version_name, kVersionNameLen, out);
  return finish(out, "version reply");
}

Status encode(const ActivateRequest& m, DataBuffer& out) {
  if (m.bundle_id.size() > kBundleIdLen) {
    return make_error("activate: bundle id of " + std::to_string(m.bundle_id.size()) + " bytes, max 32");
  }
  put_id(m.kId, out);
  out.u32(m.app_id);
  out.u32(m.api_level);
  out.u32(m.firmware_version);
  put_fixed_string(m.bundle_id, kBundleIdLen, out);
  return finish(out, "activate");
}

Status encode(const CodeReply& m, DataBuffer& out) {
  out.clear();
  out.u16(m.code);
  return finish(out, "reply");
}

Status encode(const SetBroadcastFrequencyRequest& m, DataBuffer& out) {
  put_id(m.kId, out);
  for (BroadcastRate r : m.rates) {
    if (static_cast<uint8_t>(r) > 5) {
      return make_error("set broadcast frequency: rate value " + std::to_string(static_cast<int>(r)) +
                        " is not 0..5");
    }
    out.u8(static_cast<uint8_t>(r));
  }
  return finish(out, "set broadcast frequency");
}

Status encode(const ControlAuthorityRequest& m, DataBuffer& out) {
  put_id(m.kId, out);
  out.u8(m.obtain ? 1 : 0);
  return finish(out, "control authority");
}

Status encode(const TaskRequest& m, DataBuffer& out) {
  put_id(m.kId, out);
  out.u8(m.sequence);
  out.u8(m.task);
  return finish(out, "task");
}

Status encode(const MovementControl& m, DataBuffer& out) {
  put_id(m.kId, out);
  out.u8(m.flag);
  out.f32(m.x);
  out.f32(m.y);
  out.f32(m.z);
  out.f32(m.yaw);
  return finish(out, "movement control");
}

Status encode(const ControlAuthorityLost& m, DataBuffer& out) {
  put_id(m.kId, out);
  out.u8(m.reason);
  return finish(out, "control authority lost");
}

// --- decoders --------------------------------------------------------------------------------

template <>
Result<GetVersionRequest> decode(std::span<const uint8_t> data) {
  auto r = open_command(data, cmd::kGetVersion, 1);
  if (!r) return r.error();
  GetVersionRequest m;
  r->u8(m.reserved);
  return m;
}

template <>
Result<VersionReply> decode(std::span<const uint8_t> data) {
  ByteReader r(data);
  VersionReply m;
  if (!r.u16(m.ack_code) || !r.u32(m.version_crc)) {
    return make_error("version reply: " + std::to_string(data.size()) +
                      " bytes, need at least 6 for ack code and version CRC");
  }
  const auto rest = r.rest();
  const auto nul = std::find(rest.begin(), rest.end(), uint8_t{0});
  if (nul == rest.end()) {
    return make_error("version reply: serial number starting at offset 6 has no terminating NUL");
  }
  const size_t serial_len = static_cast<size_t>(nul - rest.begin());
  m.serial_number.assign(reinterpret_cast<const char*>(rest.data()), serial_len);
  const auto name = rest.subspan(serial_len + 1);
  if (name.size() != kVersionNameLen) {
    return make_error("version reply: version name at offset " + std::to_string(6 + serial_len + 1) +
                      " is " + std::to_string(name.size()) + " bytes, expected 32");
  }
  m.version_name = get_fixed_string(name);
  return m;
}

template <>
Result<ActivateRequest> decode(std::span<const uint8_t> data) {
  auto r = open_command(data, cmd::kActivate, 12 + kBundleIdLen);
  if (!r) return r.error();
  ActivateRequest m;
  r->u32(m.app_id);
  r->u32(m.api_level);
  r->u32(m.firmware_version);
  m.bundle_id = get_fixed_string(r->rest());
  return m;
}

template <>
Result<CodeReply> decode(std::span<const uint8_t> data) {
  if (data.size() == 1) return CodeReply{data[0]};
  if (data.size() != 2) {
    return make_error("reply: " + std::to_string(data.size()) + " bytes, expected a u16 code (2 bytes)");
  }
  return CodeReply{static_cast<uint16_t>(data[0] | (data[1] << 8))};
}

template <>
Result<SetBroadcastFrequencyRequest> decode(std::span<const uint8_t> data) {
  auto r = open_command(data, cmd::kSetBroadcastFrequency, kBroadcastFrequencySlots);
  if (!r) return r.error();
  SetBroadcastFrequencyRequest m;
  for (size_t i = 0; i < kBroadcastFrequencySlots; ++i) {
    uint8_t v = 0;
    r->u8(v);
    if (v > 5) {
      return make_error("set broadcast frequency: item " + std::to_string(i) + " (offset " +
                        std::to_string(2 + i) + ") has rate value " + std::to_string(v) + ", not 0..5");
    }
    m.rates[i] = static_cast<BroadcastRate>(v);
  }
  return m;
}

template <>
Result<ControlAuthorityRequest> decode(std::span<const uint8_t> data) {
  auto r = open_command(data, cmd::kControlAuthority, 1);
  if (!r) return r.error();
  uint8_t v = 0;
  r->u8(v);
  if (v > 1) return make_error("control authority: value " + std::to_string(v) + " at offset 2 is not 0 or 1");
  return ControlAuthorityRequest{v == 1};
}

template <>
Result<TaskRequest> decode(std::span<const uint8_t> data) {
  auto r = open_command(data, cmd::kTask, 2);
  if (!r) return r.error();
  TaskRequest m;
  r->u8(m.sequence);
  r->u8(m.task);
  return m;
}

template <>
Result<MovementControl> decode(std::span<const uint8_t> data) {
  auto r = open_command(data, cmd::kMovementControl, 17);
  if (!r) return r.error();
  MovementControl m;
  r->u8(m.flag);
  r->f32(m.x);
  r->f32(m.y);
  r->f32(m.z);
  r->f32(m.yaw);
  return m;
}

template <>
Result<ControlAuthorityLost> decode(std::span<const uint8_t> data) {
  auto id = command_of(data);
  if (!id) return id.error();
  if (!(*id == cmd::kControlAuthorityLost)) {
    return make_error("decode control authority lost (02/01): DATA holds " + command_name(*id));
  }
  ControlAuthorityLost m;
  m.reason = data.size() > 2 ? data[2] : 0;
  return m;
}

}  // namespace kestrel::n1
