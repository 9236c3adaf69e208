#include "sim/n1_emulator/n1_emulator.h"

#include <algorithm>
#include <stdexcept>

#include "common/n1/crc.h"

namespace kestrel::sim {
namespace {

constexpr int64_t kSlotPeriodNs = 10'000'000;  // broadcast grid: 100 Hz, the fastest rate
constexpr uint8_t kControlSet = 0x01;

// Slots between two broadcasts of an item at `rate` (0 when off).
int64_t slot_divisor(n1::BroadcastRate rate) {
  const int hz = n1::rate_hz(rate);
  return hz > 0 ? 100 / hz : 0;
}

}  // namespace

n1::BroadcastRates N1EmulatorOptions::default_power_up_rates() {
  return n1::SetBroadcastFrequencyRequest::all(n1::BroadcastRate::k50Hz).rates;
}

n1::Status N1EmulatorOptions::validate() const {
  if (encryption) {
    auto key = n1::parse_app_key(app_key_hex);
    if (!key) return n1::make_error("N1 emulator options: encryption is on but app_key_hex is bad: " + key.message());
  } else if (!app_key_hex.empty()) {
    auto key = n1::parse_app_key(app_key_hex);
    if (!key) return n1::make_error("N1 emulator options: app_key_hex: " + key.message());
  }
  const std::string name = version_name.empty() ? n1::m100_version_name(firmware_version) : version_name;
  if (name.size() > n1::kVersionNameLen) {
    return n1::make_error("N1 emulator options: version_name \"" + name + "\" is longer than 32 bytes");
  }
  if (serial_number.find('\0') != std::string::npos || serial_number.size() > 64) {
    return n1::make_error("N1 emulator options: serial_number must be at most 64 bytes without NUL");
  }
  for (size_t i = 0; i < power_up_rates.size(); ++i) {
    if (static_cast<uint8_t>(power_up_rates[i]) > static_cast<uint8_t>(n1::BroadcastRate::k100Hz)) {
      return n1::make_error("N1 emulator options: power_up_rates[" + std::to_string(i) +
                            "] must be a rate 0..4 (off, 1, 10, 50, 100 Hz)");
    }
  }
  if (auto s = decoder.validate(); !s) return n1::make_error("N1 emulator options: " + s.message());
  return n1::Ok{};
}

N1Emulator::N1Emulator(AutopilotPort& port, N1EmulatorOptions options)
    : port_(port), options_(std::move(options)), layout_(options_.layout()), decoder_(options_.decoder) {
  if (auto s = options_.validate(); !s) throw std::invalid_argument(s.message());
  if (options_.version_name.empty()) options_.version_name = n1::m100_version_name(options_.firmware_version);
  if (options_.encryption) cipher_ = std::make_unique<n1::Aes256Ecb>(*n1::parse_app_key(options_.app_key_hex));
  rates_ = options_.power_up_rates;
  was_in_control_ = port_.onboard_in_control();
}

const N1EmulatorCounters& N1Emulator::counters() const {
  counters_.decoder = decoder_.stats();
  return counters_;
}

void N1Emulator::feed(std::span<const uint8_t> bytes, int64_t now_ns) {
  decoder_.feed(bytes, [&](const n1::FrameView& f) { handle_frame(f, now_ns); });
}

void N1Emulator::handle_frame(const n1::FrameView& frame, int64_t now_ns) {
  ++counters_.frames_in;
  const n1::FrameHeader& h = frame.header;
  if (h.ack) {
    ++counters_.acks_received;
    return;
  }
  const auto decision = receiver_.on_request(h);
  if (decision.action == n1::SessionReceiver::Action::kResendAck) {
    ++counters_.duplicate_requests;
    ++counters_.acks_sent;
    out_acks_.insert(out_acks_.end(), decision.stored_ack.begin(), decision.stored_ack.end());
    return;
  }
  if (decision.action == n1::SessionReceiver::Action::kIgnore) {
    ++counters_.ignored_requests;
    return;
  }
  const bool encrypted = h.enc == n1::Encryption::kAes256;
  std::array<uint8_t, n1::kMaxDataLen + n1::kAesBlockLen> scratch;
  std::span<const uint8_t> data = frame.data;
  if (encrypted) {
    auto plain = encryption_active() ? n1::plain_data(frame, cipher_.get(), scratch)
                                     : n1::Result<std::span<const uint8_t>>(n1::make_error("not active"));
    if (!plain) {
      ++counters_.decrypt_failures;
      reply_code(h, n1::kAckKeyError, false);
      return;
    }
    data = *plain;
  }
  handle_command(h, data, encrypted, now_ns);
}

void N1Emulator::reply(const n1::FrameHeader& request, std::span<const uint8_t> payload, bool encrypted) {
  if (request.session == 0) return;
  auto ack = n1::encode_ack(request, payload, encrypted && encryption_active() ? cipher_.get() : nullptr);
  if (!ack) return;  // payloads here are short: cannot fail
  receiver_.store_ack(request.session, request.seq, *ack);
  out_acks_.insert(out_acks_.end(), ack->begin(), ack->end());
  ++counters_.acks_sent;
}

void N1Emulator::reply_code(const n1::FrameHeader& request, uint16_t code, bool encrypted) {
  n1::DataBuffer b;
  n1::encode(n1::CodeReply{code}, b);
  reply(request, b.bytes(), encrypted);
}

void N1Emulator::push(std::span<const uint8_t> data) {
  std::array<uint8_t, n1::kMaxFrameLen> frame;
  auto n = n1::encode_frame(n1::FrameParams{0, false, push_seq_++}, data, frame,
                            encryption_active() ? cipher_.get() : nullptr);
  if (!n) return;
  out_pushes_.insert(out_pushes_.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(*n));
}

void N1Emulator::handle_command(const n1::FrameHeader& h, std::span<const uint8_t> data, bool encrypted,
                                int64_t now_ns) {
  auto id = n1::command_of(data);
  if (!id) {
    ++counters_.malformed_payloads;
    receiver_.finish_without_ack(h.session);
    return;
  }
  auto malformed = [&] {
    ++counters_.malformed_payloads;
    receiver_.finish_without_ack(h.session);
  };
  const bool plain_reply = n1::never_encrypted(*id);

  if (*id == n1::cmd::kGetVersion) {
    if (!n1::decode<n1::GetVersionRequest>(data)) return malformed();
    n1::VersionReply v;
    v.ack_code = n1::kAckSuccess;
    v.serial_number = options_.serial_number;
    v.version_name = options_.version_name;
    v.version_crc = n1::crc32(std::span(reinterpret_cast<const uint8_t*>(v.version_name.data()), v.version_name.size()));
    n1::DataBuffer b;
    n1::encode(v, b);
    return reply(h, b.bytes(), false);
  }
  if (*id == n1::cmd::kActivate) {
    auto a = n1::decode<n1::ActivateRequest>(data);
    if (!a) return reply_code(h, static_cast<uint16_t>(n1::ActivationCode::kInvalidParameters), false);
    n1::ActivationCode code = n1::ActivationCode::kSuccess;
    if (a->app_id != options_.app_id) {
      code = n1::ActivationCode::kServerRefused;
    } else if (a->firmware_version != options_.firmware_version) {
      code = n1::ActivationCode::kWrongSdkVersion;
    }
    if (code == n1::ActivationCode::kSuccess) activated_ = true;
    return reply_code(h, static_cast<uint16_t>(code), false);
  }
  if (*id == n1::cmd::kSetBroadcastFrequency) {
    auto f = n1::decode<n1::SetBroadcastFrequencyRequest>(data);
    if (!f) return malformed();
    for (size_t i = 0; i < rates_.size(); ++i) {
      if (f->rates[i] != n1::BroadcastRate::kUnchanged) rates_[i] = f->rates[i];
    }
    return reply_code(h, n1::kAckSuccess, false);
  }
  if (id->set == kControlSet && !activated_ &&
      (*id == n1::cmd::kControlAuthority || *id == n1::cmd::kTask || *id == n1::cmd::kMovementControl)) {
    ++counters_.not_activated;
    if (*id == n1::cmd::kMovementControl) {
      ++counters_.setpoints_ignored;
      return receiver_.finish_without_ack(h.session);
    }
    return reply_code(h, n1::kAckNoAuthorization, encrypted && !plain_reply);
  }
  if (*id == n1::cmd::kControlAuthority) {
    auto r = n1::decode<n1::ControlAuthorityRequest>(data);
    if (!r) return malformed();
    ++counters_.authority_requests;
    return reply_code(h, authority_request(r->obtain), encrypted);
  }
  if (*id == n1::cmd::kTask) {
    auto t = n1::decode<n1::TaskRequest>(data);
    if (!t) return malformed();
    bool started = false;
    const bool known = t->task == static_cast<uint8_t>(TaskKind::kGoHome) ||
                       t->task == static_cast<uint8_t>(TaskKind::kTakeOff) ||
                       t->task == static_cast<uint8_t>(TaskKind::kLand);
    if (known && port_.onboard_in_control()) started = port_.start_task(static_cast<TaskKind>(t->task), now_ns);
    ++(started ? counters_.tasks_started : counters_.tasks_failed);
    return reply_code(h, static_cast<uint16_t>(started ? n1::TaskCode::kStarted : n1::TaskCode::kFailed), encrypted);
  }
  if (*id == n1::cmd::kMovementControl) {
    receiver_.finish_without_ack(h.session);  // no ACK payload is defined for it
    auto m = n1::decode<n1::MovementControl>(data);
    if (!m) {
      ++counters_.malformed_payloads;
      return;
    }
    if (!n1::MovementFlag::from_byte(m->flag)) {
      ++counters_.setpoints_invalid;
      return;
    }
    if (!port_.onboard_in_control()) {
      ++counters_.setpoints_ignored;
      return;
    }
    port_.movement_control(m->flag, m->x, m->y, m->z, m->yaw, now_ns);
    ++counters_.setpoints_applied;
    return;
  }
  ++counters_.unknown_commands;
  receiver_.finish_without_ack(h.session);
}

uint16_t N1Emulator::authority_request(bool obtain) {
  using n1::AuthorityCode;
  if (obtain) {
    release_pending_ = false;
    if (!port_.mode_switch_f()) {
      obtain_pending_ = false;
      return static_cast<uint16_t>(AuthorityCode::kRefused);
    }
    if (port_.onboard_in_control()) {
      obtain_pending_ = false;
      return static_cast<uint16_t>(AuthorityCode::kObtained);
    }
    if (!obtain_pending_) {
      obtain_pending_ = true;
      return static_cast<uint16_t>(AuthorityCode::kObtainInProgress);
    }
    obtain_pending_ = false;
    port_.set_onboard_in_control(true);
    was_in_control_ = port_.onboard_in_control();
    return static_cast<uint16_t>(AuthorityCode::kObtained);
  }
  obtain_pending_ = false;
  if (!port_.onboard_in_control()) {
    release_pending_ = false;
    return static_cast<uint16_t>(AuthorityCode::kReleased);
  }
  if (!release_pending_) {
    release_pending_ = true;
    return static_cast<uint16_t>(AuthorityCode::kReleaseInProgress);
  }
  release_pending_ = false;
  port_.set_onboard_in_control(false);
  was_in_control_ = port_.onboard_in_control();
  return static_cast<uint16_t>(AuthorityCode::kReleased);
}

n1::Broadcast N1Emulator::to_broadcast(const AutopilotTelemetry& t) {
  n1::Broadcast b;
  // ns: nanoseconds within the current second of simulated time (hardware-sync time on the N1).
  b.time = n1::TimeItem{t.tick_400hz, static_cast<uint32_t>(((t.t_ns % 1'000'000'000) + 1'000'000'000) % 1'000'000'000), 0};
  b.attitude = n1::QuaternionItem{static_cast<float>(t.q_n_d.w()), static_cast<float>(t.q_n_d.x()),
                                  static_cast<float>(t.q_n_d.y()), static_cast<float>(t.q_n_d.z())};
  b.acceleration = n1::Vector3fItem{static_cast<float>(t.accel_d_mps2.x()), static_cast<float>(t.accel_d_mps2.y()),
                                    static_cast<float>(t.accel_d_mps2.z())};
  b.velocity = n1::VelocityItem{static_cast<float>(t.v_n_mps.x()), static_cast<float>(t.v_n_mps.y()),
                                static_cast<float>(t.v_n_mps.z()), t.velocity_health};
  b.angular_rate_radps = n1::Vector3fItem{static_cast<float>(t.w_d_radps.x()), static_cast<float>(t.w_d_radps.y()),
                                          static_cast<float>(t.w_d_radps.z())};
  b.position = n1::PositionItem{t.latitude_rad, t.longitude_rad, t.altitude_m, t.height_m, t.position_health};
  b.magnetometer = n1::MagnetometerItem{t.magnetometer[0], t.magnetometer[1], t.magnetometer[2]};
  b.remote_control = n1::RemoteControlItem{t.rc_roll, t.rc_pitch, t.rc_yaw, t.rc_throttle, t.rc_mode, t.rc_gear};
  b.gimbal = n1::GimbalItem{t.gimbal[0], t.gimbal[1], t.gimbal[2], t.gimbal_flags};
  b.flight_status = t.flight_status;
  b.battery_pct = t.battery_pct;
  b.control_info = n1::ControlInfoItem{t.control_mode, t.control_device};
  return b;
}

void N1Emulator::emit_broadcasts(int64_t now_ns) {
  if (!slot0_ns_) {
    slot0_ns_ = now_ns;
    next_slot_ = 0;
  }
  if (now_ns < *slot0_ns_) return;
  const int64_t k = (now_ns - *slot0_ns_) / kSlotPeriodNs;
  if (k < next_slot_) return;
  // Items with a due slot in [next_slot_, k]: one frame for all of them, no burst after a late tick.
  uint16_t due = 0;
  for (size_t i = 0; i < n1::kBroadcastItemCount; ++i) {
    const int64_t p = slot_divisor(rates_[i]);
    if (p > 0 && (k / p) * p >= next_slot_) due = static_cast<uint16_t>(due | (1u << i));
  }
  next_slot_ = k + 1;
  if (due == 0) return;
  n1::Broadcast b = to_broadcast(port_.telemetry());
  // Who is in control is the emulator's (and port's) state: report it consistently.
  if (b.control_info) {
    if (port_.onboard_in_control()) {
      b.control_info->device = n1::kControlDeviceOnboard;
    } else if (b.control_info->device == n1::kControlDeviceOnboard) {
      b.control_info->device = 0;
    }
  }
  b.keep_only(due);
  n1::DataBuffer data;
  if (!n1::encode(b, layout_, data)) return;
  push(data.bytes());
  ++counters_.broadcasts_sent;
}

std::vector<uint8_t> N1Emulator::tick(int64_t now_ns) {
  last_tick_ns_ = now_ns;
  // Mode-F rule: leaving F takes authority from the onboard computer.
  if (!port_.mode_switch_f()) {
    obtain_pending_ = false;
    if (port_.onboard_in_control()) port_.set_onboard_in_control(false);
  }
  const bool in_control = port_.onboard_in_control();
  if (was_in_control_ && !in_control) {
    n1::DataBuffer b;
    n1::encode(n1::ControlAuthorityLost{}, b);
    push(b.bytes());
    ++counters_.authority_lost_pushes;
    release_pending_ = false;
  }
  was_in_control_ = in_control;
  emit_broadcasts(now_ns);
  std::vector<uint8_t> out;
  out.reserve(out_acks_.size() + out_pushes_.size());
  out.insert(out.end(), out_acks_.begin(), out_acks_.end());
  out.insert(out.end(), out_pushes_.begin(), out_pushes_.end());
  out_acks_.clear();
  out_pushes_.clear();
  return out;
}

}  // namespace kestrel::sim
