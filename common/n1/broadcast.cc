#include "common/n1/broadcast.h"

#include <cstdio>
#include <string>

#include "common/n1/commands.h"

namespace kestrel::n1 {

const char* layout_name(BroadcastLayout layout) {
  return layout == BroadcastLayout::kM100 ? "M100 (firmware >= 3.1)" : "M100 (firmware < 3.1)";
}

BroadcastLayout layout_for_firmware(uint32_t fw) {
  return fw < make_version(3, 1, 0, 0) ? BroadcastLayout::kM100Pre31 : BroadcastLayout::kM100;
}

Result<uint32_t> firmware_from_version_name(std::string_view name) {
  const size_t at = name.find("M100-");
  if (at == std::string_view::npos) {
    return make_error("version name \"" + std::string(name) + "\" does not name an M100 (no \"M100-\")");
  }
  std::string_view v = name.substr(at + 5);
  uint32_t fw = 0;
  for (int part = 0; part < 4; ++part) {
    unsigned value = 0;
    size_t digits = 0;
    while (digits < v.size() && v[digits] >= '0' && v[digits] <= '9' && digits < 3) {
      value = value * 10 + static_cast<unsigned>(v[digits] - '0');
      ++digits;
    }
    if (digits == 0 || value > 255) {
      return make_error("version name \"" + std::string(name) + "\": part " + std::to_string(part + 1) +
                        " of the version after \"M100-\" is not a number 0..255");
    }
    fw = (fw << 8) | value;
    v.remove_prefix(digits);
    if (part < 3) {
      if (v.empty() || v[0] != '.') {
        return make_error("version name \"" + std::string(name) + "\": expected aa.bb.cc.dd after \"M100-\"");
      }
      v.remove_prefix(1);
    }
  }
  return fw;
}

Result<BroadcastLayout> layout_from_version_name(std::string_view name) {
  if (name.find("N3") != std::string_view::npos || name.find("A3") != std::string_view::npos) {
    return make_error("version name \"" + std::string(name) +
                      "\" names an N3/A3: its broadcast layout (GPS, RTK items) is not supported");
  }
  auto fw = firmware_from_version_name(name);
  if (!fw) return fw.error();
  return layout_for_firmware(*fw);
}

std::string m100_version_name(uint32_t fw) {
  char s[48];
  std::snprintf(s, sizeof s, "SDK-v1.0 BETA M100-%02u.%02u.%02u.%02u", (fw >> 24) & 0xFF,
                (fw >> 16) & 0xFF, (fw >> 8) & 0xFF, fw & 0xFF);
  return s;
}

const char* item_name(BroadcastItem item) {
  static constexpr const char* kNames[kBroadcastItemCount] = {
      "time",     "attitude",     "acceleration",   "velocity", "angular rate", "position",
      "magnetometer", "remote control", "gimbal", "flight status", "battery", "control info"};
  const auto i = static_cast<size_t>(item);
  return i < kBroadcastItemCount ? kNames[i] : "unknown item";
}

size_t item_size(BroadcastItem item, BroadcastLayout layout) {
  const bool pre31 = layout == BroadcastLayout::kM100Pre31;
  switch (item) {
    case BroadcastItem::kTime: return pre31 ? 4 : 9;
    case BroadcastItem::kAttitude: return 16;
    case BroadcastItem::kAcceleration: return 12;
    case BroadcastItem::kVelocity: return 13;
    case BroadcastItem::kAngularRate: return 12;
    case BroadcastItem::kPosition: return 25;
    case BroadcastItem::kMagnetometer: return 6;
    case BroadcastItem::kRemoteControl: return 12;
    case BroadcastItem::kGimbal: return pre31 ? 12 : 13;
    case BroadcastItem::kFlightStatus: return 1;
    case BroadcastItem::kBattery: return 1;
    case BroadcastItem::kControlInfo: return pre31 ? 1 : 2;
  }
  return 0;
}

size_t broadcast_data_len(uint16_t presence, BroadcastLayout layout) {
  size_t n = 2 + 2;
  for (size_t i = 0; i < kBroadcastItemCount; ++i) {
    if ((presence >> i) & 1u) n += item_size(static_cast<BroadcastItem>(i), layout);
  }
  return n;
}

uint16_t Broadcast::presence() const {
  uint16_t p = 0;
  auto bit = [&](bool present, BroadcastItem item) {
    if (present) p = static_cast<uint16_t>(p | (1u << static_cast<int>(item)));
  };
  bit(time.has_value(), BroadcastItem::kTime);
  bit(attitude.has_value(), BroadcastItem::kAttitude);
  bit(acceleration.has_value(), BroadcastItem::kAcceleration);
  bit(velocity.has_value(), BroadcastItem::kVelocity);
  bit(angular_rate_radps.has_value(), BroadcastItem::kAngularRate);
  bit(position.has_value(), BroadcastItem::kPosition);
  bit(magnetometer.has_value(), BroadcastItem::kMagnetometer);
  bit(remote_control.has_value(), BroadcastItem::kRemoteControl);
  bit(gimbal.has_value(), BroadcastItem::kGimbal);
  bit(flight_status.has_value(), BroadcastItem::kFlightStatus);
  bit(battery_pct.has_value(), BroadcastItem::kBattery);
  bit(control_info.has_value(), BroadcastItem::kControlInfo);
  return p;
}

void Broadcast::keep_only(uint16_t mask) {
  auto keep = [&](auto& opt, BroadcastItem item) {
    if (!((mask >> static_cast<int>(item)) & 1u)) opt.reset();
  };
  keep(time, BroadcastItem::kTime);
  keep(attitude, BroadcastItem::kAttitude);
  keep(acceleration, BroadcastItem::kAcceleration);
  keep(velocity, BroadcastItem::kVelocity);
  keep(angular_rate_radps, BroadcastItem::kAngularRate);
  keep(position, BroadcastItem::kPosition);
  keep(magnetometer, BroadcastItem::kMagnetometer);
  keep(remote_control, BroadcastItem::kRemoteControl);
  keep(gimbal, BroadcastItem::kGimbal);
  keep(flight_status, BroadcastItem::kFlightStatus);
  keep(battery_pct, BroadcastItem::kBattery);
  keep(control_info, BroadcastItem::kControlInfo);
}

Status encode(const Broadcast& b, BroadcastLayout layout, DataBuffer& out) {
  const bool pre31 = layout == BroadcastLayout::kM100Pre31;
  out.clear();
  out.u8(cmd::kBroadcast.set);
  out.u8(cmd::kBroadcast.id);
  out.u16(b.presence());
  if (b.time) {
    out.u32(b.time->ticks_400hz);
    if (!pre31) {
      out.u32(b.time->ns);
      out.u8(b.time->sync_flag);
    }
  }
  if (b.attitude) {
    out.f32(b.attitude->w);
    out.f32(b.attitude->x);
    out.f32(b.attitude->y);
    out.f32(b.attitude->z);
  }
  if (b.acceleration) {
    out.f32(b.acceleration->x);
    out.f32(b.acceleration->y);
    out.f32(b.acceleration->z);
  }
  if (b.velocity) {
    out.f32(b.velocity->x);
    out.f32(b.velocity->y);
    out.f32(b.velocity->z);
    out.u8(b.velocity->health);
  }
  if (b.angular_rate_radps) {
    out.f32(b.angular_rate_radps->x);
    out.f32(b.angular_rate_radps->y);
    out.f32(b.angular_rate_radps->z);
  }
  if (b.position) {
    out.f64(b.position->latitude_rad);
    out.f64(b.position->longitude_rad);
    out.f32(b.position->altitude_m);
    out.f32(b.position->height_m);
    out.u8(b.position->health);
  }
  if (b.magnetometer) {
    out.i16(b.magnetometer->x);
    out.i16(b.magnetometer->y);
    out.i16(b.magnetometer->z);
  }
  if (b.remote_control) {
    const auto& rc = *b.remote_control;
    for (int16_t v : {rc.roll, rc.pitch, rc.yaw, rc.throttle, rc.mode, rc.gear}) out.i16(v);
  }
  if (b.gimbal) {
    out.f32(b.gimbal->roll);
    out.f32(b.gimbal->pitch);
    out.f32(b.gimbal->yaw);
    if (!pre31) out.u8(b.gimbal->flags);
  }
  if (b.flight_status) out.u8(*b.flight_status);
  if (b.battery_pct) out.u8(*b.battery_pct);
  if (b.control_info) {
    if (!pre31) out.u8(b.control_info->mode);
    out.u8(b.control_info->device);
  }
  if (out.overflow()) return make_error("broadcast: DATA longer than 1007 bytes");
  return Ok{};
}

Result<Broadcast> decode_broadcast(std::span<const uint8_t> data, BroadcastLayout layout) {
  const bool pre31 = layout == BroadcastLayout::kM100Pre31;
  if (data.size() < 4) {
    return make_error("broadcast: DATA of " + std::to_string(data.size()) +
                      " bytes, need CMD_SET, CMD_ID and the u16 presence field");
  }
  if (data[0] != cmd::kBroadcast.set || data[1] != cmd::kBroadcast.id) {
    return make_error("broadcast: DATA holds " + command_name(CommandId{data[0], data[1]}));
  }
  const uint16_t presence = static_cast<uint16_t>(data[2] | (data[3] << 8));
  if (presence & ~kBroadcastAllItems) {
    return make_error("broadcast: presence field 0x" + [&] {
      char s[8];
      std::snprintf(s, sizeof s, "%04x", presence);
      return std::string(s);
    }() + " has bits 12-15 set, which the M100 does not define");
  }
  const size_t expected = broadcast_data_len(presence, layout);
  if (data.size() != expected) {
    return make_error("broadcast: DATA of " + std::to_string(data.size()) + " bytes, but the presence field " +
                      "and the " + layout_name(layout) + " layout imply " + std::to_string(expected));
  }
  // Sizes are checked as a whole above; the reads below cannot run short.
  ByteReader r(data.subspan(4));
  Broadcast b;
  auto present = [&](BroadcastItem item) { return (presence >> static_cast<int>(item)) & 1u; };
  if (present(BroadcastItem::kTime)) {
    TimeItem t;
    r.u32(t.ticks_400hz);
    if (!pre31) {
      r.u32(t.ns);
      r.u8(t.sync_flag);
    }
    b.time = t;
  }
  if (present(BroadcastItem::kAttitude)) {
    QuaternionItem q;
    r.f32(q.w);
    r.f32(q.x);
    r.f32(q.y);
    r.f32(q.z);
    b.attitude = q;
  }
  auto vec3 = [&](Vector3fItem& v) {
    r.f32(v.x);
    r.f32(v.y);
    r.f32(v.z);
  };
  if (present(BroadcastItem::kAcceleration)) vec3(b.acceleration.emplace());
  if (present(BroadcastItem::kVelocity)) {
    VelocityItem v;
    r.f32(v.x);
    r.f32(v.y);
    r.f32(v.z);
    r.u8(v.health);
    b.velocity = v;
  }
  if (present(BroadcastItem::kAngularRate)) vec3(b.angular_rate_radps.emplace());
  if (present(BroadcastItem::kPosition)) {
    PositionItem p;
    r.f64(p.latitude_rad);
    r.f64(p.longitude_rad);
    r.f32(p.altitude_m);
    r.f32(p.height_m);
    r.u8(p.health);
    b.position = p;
  }
  if (present(BroadcastItem::kMagnetometer)) {
    MagnetometerItem m;
    r.i16(m.x);
    r.i16(m.y);
    r.i16(m.z);
    b.magnetometer = m;
  }
  if (present(BroadcastItem::kRemoteControl)) {
    RemoteControlItem rc;
    r.i16(rc.roll);
    r.i16(rc.pitch);
    r.i16(rc.yaw);
    r.i16(rc.throttle);
    r.i16(rc.mode);
    r.i16(rc.gear);
    b.remote_control = rc;
  }
  if (present(BroadcastItem::kGimbal)) {
    GimbalItem g;
    r.f32(g.roll);
    r.f32(g.pitch);
    r.f32(g.yaw);
    if (!pre31) r.u8(g.flags);
    b.gimbal = g;
  }
  if (present(BroadcastItem::kFlightStatus)) r.u8(b.flight_status.emplace());
  if (present(BroadcastItem::kBattery)) r.u8(b.battery_pct.emplace());
  if (present(BroadcastItem::kControlInfo)) {
    ControlInfoItem c;
    if (!pre31) r.u8(c.mode);
    r.u8(c.device);
    b.control_info = c;
  }
  return b;
}

}  // namespace kestrel::n1
