#include "daemon/n1_driver/n1_driver.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/math/frames.h"
#include "common/math/so3.h"
#include "common/n1/aes.h"
#include "common/n1/broadcast.h"
#include "common/n1/commands.h"
#include "common/n1/frame.h"
#include "common/n1/session.h"

namespace kestrel::daemon {

const char* link_state_name(LinkState s) {
  switch (s) {
    case LinkState::kDisconnected: return "disconnected";
    case LinkState::kVersion: return "version";
    case LinkState::kActivating: return "activating";
    case LinkState::kConfiguring: return "configuring";
    case LinkState::kStreaming: return "streaming";
  }
  return "unknown";
}

const char* authority_state_name(AuthorityState s) {
  switch (s) {
    case AuthorityState::kNoAuthority: return "no_authority";
    case AuthorityState::kRequesting: return "requesting";
    case AuthorityState::kInControl: return "in_control";
    case AuthorityState::kRefused: return "refused";
    case AuthorityState::kLost: return "lost";
    case AuthorityState::kReleasing: return "releasing";
  }
  return "unknown";
}

const char* task_name(N1Task t) {
  switch (t) {
    case N1Task::kGoHome: return "go_home";
    case N1Task::kTakeOff: return "take_off";
    case N1Task::kLand: return "land";
  }
  return "unknown";
}

const char* task_outcome_name(TaskOutcome o) {
  switch (o) {
    case TaskOutcome::kStarted: return "started";
    case TaskOutcome::kFailed: return "failed";
    case TaskOutcome::kTimeout: return "timeout";
    case TaskOutcome::kNotInControl: return "not_in_control";
    case TaskOutcome::kBusy: return "busy";
  }
  return "unknown";
}

namespace {

// Activation ACK codes (OSDK 3.x), as text for the status.
std::string activation_code_text(uint16_t code) {
  switch (static_cast<n1::ActivationCode>(code)) {
    case n1::ActivationCode::kSuccess: return "0 (activated)";
    case n1::ActivationCode::kInvalidParameters: return "1 (invalid parameters)";
    case n1::ActivationCode::kEncryptionError: return "2 (encryption error: check the app key)";
    case n1::ActivationCode::kNewAppId:
      return "3 (new app id: connect the DJI app once with internet so the autopilot learns it)";
    case n1::ActivationCode::kAppNotResponding: return "4 (the DJI app is not responding)";
    case n1::ActivationCode::kNoInternet: return "5 (the DJI app has no internet)";
    case n1::ActivationCode::kServerRefused: return "6 (DJI's server refused the app id)";
    case n1::ActivationCode::kAccessLevelError: return "7 (access level error)";
    case n1::ActivationCode::kWrongSdkVersion: return "8 (wrong SDK version)";
  }
  return std::to_string(code) + " (unknown code)";
}

std::string code_hex(uint16_t code) {
  char buf[8];
  std::snprintf(buf, sizeof(buf), "0x%04X", code);
  return buf;
}

}  // namespace

// Everything that touches the codec lives here.
struct N1Driver::Impl {
  enum class SetpointKind { kNone, kAttitude, kVelocity };

  n1::StreamDecoder decoder;
  n1::ReliableSender sender;
  n1::SessionReceiver receiver;
  std::unique_ptr<n1::Aes256Ecb> cipher;
  bool cipher_active = false;
  std::optional<n1::BroadcastLayout> layout;

  // Requests of a previous connection attempt complete with an old epoch and are ignored.
  uint64_t epoch = 0;
  int64_t now_ns = 0;                 // time of the last tick
  bool started = false;

  // Link handshake.
  bool handshake_in_flight = false;
  int64_t next_handshake_ns = 0;      // earliest time to send the current step's request
  bool frequency_acked = false;
  int64_t reacquire_at_ns = 0;
  int64_t last_broadcast_ns = -1;
  int64_t last_frame_ns = -1;
  int64_t streaming_reference_ns = 0;  // link-loss timer start when no broadcast came yet
  std::optional<uint32_t> last_ticks;

  // Authority.
  bool want_control = false;
  bool authority_in_flight = false;
  bool authority_release_pending = false;  // release wanted while an obtain was in flight
  int in_progress_replies = 0;
  int64_t next_authority_ns = 0;
  int64_t obtained_ns = 0;
  bool prev_mode_f = false;
  bool mode_f_returned = false;       // the mode switch went to F since the last authority check

  // Setpoints.
  SetpointKind setpoint_kind = SetpointKind::kNone;
  AttitudeThrustSetpoint attitude_sp;
  VelocitySetpoint velocity_sp;
  int64_t setpoint_stamp_ns = 0;
  int64_t next_setpoint_ns = -1;
  int64_t setpoint_period_ns = 20'000'000;
  int64_t last_setpoint_sent_ns = -1;  // the previous movement-control frame
  bool send_now = false;               // send_setpoint_now() pending

  // Tasks.
  bool task_in_flight = false;
  uint8_t task_sequence = 0;
  std::vector<std::pair<TaskCallback, TaskResult>> task_results;  // delivered after the step

  // Bytes owed to the autopilot (ACKs of its pushes), written by the next tick.
  std::vector<n1::Bytes> pending_acks;

  // Rate windows.
  std::deque<int64_t> broadcast_times_ns;
  std::deque<int64_t> setpoint_times_ns;

  std::string detail;      // the last event, for the status text
  std::string last_error;  // the last event that was an error
  void error(std::string text) {
    detail = text;
    last_error = std::move(text);
  }

  const n1::Aes256Ecb* active_cipher() const { return cipher_active ? cipher.get() : nullptr; }
};

N1Driver::N1Driver(N1DriverOptions options, const time::Clock& clock)
    : impl_(std::make_unique<Impl>()), options_(std::move(options)), clock_(clock) {
  options_.validate();
  impl_->setpoint_period_ns = static_cast<int64_t>(std::llround(1e9 / options_.setpoint_rate_hz));
  if (options_.encryption) {
    auto key = n1::parse_app_key(options_.app_key_hex);
    if (!key) throw std::invalid_argument("n1 driver options: app_key_hex: " + key.message());
    impl_->cipher = std::make_unique<n1::Aes256Ecb>(*key);
  }
  impl_->want_control = options_.obtain_control_on_start;
  status_.want_control = impl_->want_control;
  status_.text = "disconnected: not started";
}

N1Driver::~N1Driver() = default;

// ---------------------------------------------------------------------------------------------
// State changes.

namespace {

void set_link(N1Status& status, LinkState s, int64_t now_ns) {
  if (status.link != s) {
    status.link = s;
    status.link_state_since_ns = now_ns;
  }
}

void set_authority(N1Status& status, AuthorityState s, int64_t now_ns) {
  if (status.authority != s) {
    status.authority = s;
    status.authority_state_since_ns = now_ns;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Receiving.

void N1Driver::on_bytes(std::span<const uint8_t> bytes) {
  Impl& m = *impl_;
  const int64_t now = clock_.now_ns();
  health_.rx_bytes += bytes.size();
  std::array<uint8_t, n1::kMaxFrameLen> scratch{};
  m.decoder.feed(bytes, [&](const n1::FrameView& frame) {
    m.last_frame_ns = now;
    if (frame.header.ack) {
      if (!m.sender.on_ack(frame, now)) ++health_.unexpected_frames;
      return;
    }
    const auto decision = m.receiver.on_request(frame.header);
    if (decision.action == n1::SessionReceiver::Action::kResendAck) {
      m.pending_acks.emplace_back(decision.stored_ack.begin(), decision.stored_ack.end());
      return;
    }
    if (decision.action == n1::SessionReceiver::Action::kIgnore) return;

    const bool wants_ack = frame.header.session >= 1;
    auto plain = n1::plain_data(frame, m.cipher.get(), scratch);
    if (!plain) {
      ++health_.undecodable_frames;
      if (wants_ack) m.receiver.finish_without_ack(frame.header.session);
      return;
    }
    auto id = n1::command_of(*plain);
    if (!id) {
      ++health_.undecodable_frames;
      if (wants_ack) m.receiver.finish_without_ack(frame.header.session);
      return;
    }
    if (*id == n1::cmd::kBroadcast) {
      handle_broadcast(*plain, frame.header.seq, now);
    } else if (*id == n1::cmd::kControlAuthorityLost) {
      handle_authority_lost(now);
    } else {
      ++health_.unexpected_frames;
      if (wants_ack) m.receiver.finish_without_ack(frame.header.session);
      return;
    }
    if (wants_ack) {
      const n1::DataBuffer reply = n1::encoded(n1::CodeReply{n1::kAckSuccess});
      auto ack = n1::encode_ack(frame.header, reply.bytes(), m.active_cipher());
      if (ack) {
        m.receiver.store_ack(frame.header.session, frame.header.seq, *ack);
        m.pending_acks.push_back(std::move(*ack));
      } else {
        m.receiver.finish_without_ack(frame.header.session);
      }
    }
  });
  update_health_counters();
  deliver_task_results();
}

void N1Driver::handle_broadcast(std::span<const uint8_t> data, uint16_t seq, int64_t now) {
  Impl& m = *impl_;
  ++health_.broadcasts;
  m.last_broadcast_ns = now;
  m.broadcast_times_ns.push_back(now);
  if (!m.layout) return;  // no version reply yet: the layout is unknown, do not guess
  auto decoded = n1::decode_broadcast(data, *m.layout);
  if (!decoded) {
    ++health_.undecodable_frames;
    m.error("broadcast: " + decoded.message());
    return;
  }
  const n1::Broadcast& b = *decoded;
  N1Telemetry& t = telemetry_;
  t.stamp_ns = now;
  t.presence = b.presence();
  t.broadcast_seq = seq;
  ++t.sequence;
  if (b.time) {
    const uint32_t ticks = b.time->ticks_400hz;
    if (m.last_ticks) {
      // Missed 20 ms slots: the tick advance in broadcast periods, minus the one expected.
      const uint32_t delta = ticks - *m.last_ticks;  // wraps like the autopilot's counter
      const double ticks_per_slot = 400.0 / options_.expected_broadcast_rate_hz;
      const double slots = std::round(static_cast<double>(delta) / ticks_per_slot);
      // More than a minute between broadcasts is a restart of the autopilot, not a gap.
      if (slots > 1.0 && delta < 400u * 60u) health_.broadcast_gaps += static_cast<uint64_t>(slots) - 1;
    }
    m.last_ticks = ticks;
    t.time_valid = true;
    t.ticks_400hz = ticks;
    t.time_ns = b.time->ns;
    t.time_sync_flag = b.time->sync_flag;
  }
  if (b.attitude) {
    const auto& q = *b.attitude;
    t.q_n_d = math::quat_from_wxyz({q.w, q.x, q.y, q.z}).normalized();
    t.q_w_b = math::q_w_b_from_q_n_d(t.q_n_d);
    const math::EulerZyx e = math::euler_from_quat(t.q_w_b);
    t.euler_w_b_rad = Eigen::Vector3d(e.roll_rad, e.pitch_rad, e.yaw_rad);
    t.attitude_valid = true;
  }
  if (b.acceleration) {
    t.acc_raw = Eigen::Vector3d(b.acceleration->x, b.acceleration->y, b.acceleration->z);
    t.acc_zup = math::world_from_ned(t.acc_raw);  // Rx(pi): the same matrix for n->w and d->b
    t.acceleration_valid = true;
  }
  if (b.velocity) {
    t.v_n_mps = Eigen::Vector3d(b.velocity->x, b.velocity->y, b.velocity->z);
    t.v_w_mps = math::world_from_ned(t.v_n_mps);
    t.velocity_health = b.velocity->health;
    t.velocity_valid = true;
  }
  if (b.angular_rate_radps) {
    const auto& w = *b.angular_rate_radps;
    t.w_d_radps = Eigen::Vector3d(w.x, w.y, w.z);
    t.w_b_radps = math::body_from_frd(t.w_d_radps);
    t.angular_rate_valid = true;
  }
  if (b.position) {
    t.latitude_rad = b.position->latitude_rad;
    t.longitude_rad = b.position->longitude_rad;
    t.altitude_m = b.position->altitude_m;
    t.height_m = b.position->height_m;
    t.position_health = b.position->health;
    t.position_valid = true;
  }
  if (b.magnetometer) {
    t.mag_x = b.magnetometer->x;
    t.mag_y = b.magnetometer->y;
    t.mag_z = b.magnetometer->z;
    t.magnetometer_valid = true;
  }
  if (b.remote_control) {
    const auto& rc = *b.remote_control;
    t.rc_roll = rc.roll;
    t.rc_pitch = rc.pitch;
    t.rc_yaw = rc.yaw;
    t.rc_throttle = rc.throttle;
    t.rc_mode = rc.mode;
    t.rc_gear = rc.gear;
    t.rc_mode_f = rc.mode == n1::kRcModeF;
    t.rc_valid = true;
    if (t.rc_mode_f && !m.prev_mode_f) m.mode_f_returned = true;
    m.prev_mode_f = t.rc_mode_f;
  }
  if (b.gimbal) {
    t.gimbal_roll = b.gimbal->roll;
    t.gimbal_pitch = b.gimbal->pitch;
    t.gimbal_yaw = b.gimbal->yaw;
    t.gimbal_valid = true;
  }
  if (b.flight_status) {
    t.flight_status = *b.flight_status;
    t.flight_status_valid = true;
  }
  if (b.battery_pct) {
    t.battery_pct = *b.battery_pct;
    t.battery_valid = true;
  }
  if (b.control_info) {
    t.control_mode = b.control_info->mode;
    t.control_device = b.control_info->device;
    t.control_info_valid = true;
  }
  if (status_.link == LinkState::kConfiguring && m.frequency_acked) enter_streaming(now);
}

void N1Driver::handle_authority_lost(int64_t now) {
  Impl& m = *impl_;
  if (status_.authority == AuthorityState::kInControl || status_.authority == AuthorityState::kRequesting) {
    ++health_.authority_losses;
  }
  set_authority(status_, AuthorityState::kLost, now);
  m.next_authority_ns = now + options_.authority_retry_period_ns;
  m.mode_f_returned = false;
  m.error("control authority lost (02/01 from the autopilot)");
  refresh_status_text();
}

// ---------------------------------------------------------------------------------------------
// Link state machine.

void N1Driver::enter_link(LinkState s, int64_t now) {
  Impl& m = *impl_;
  set_link(status_, s, now);
  m.handshake_in_flight = false;
  m.next_handshake_ns = now;
  if (s == LinkState::kConfiguring) {
    m.frequency_acked = false;
    m.streaming_reference_ns = now;
  }
  refresh_status_text();
}

void N1Driver::enter_streaming(int64_t now) {
  Impl& m = *impl_;
  set_link(status_, LinkState::kStreaming, now);
  m.streaming_reference_ns = now;
  m.detail = "telemetry streaming (" + std::string(n1::layout_name(*m.layout)) + " layout)";
  refresh_status_text();
}

void N1Driver::lose_link(int64_t now, const std::string& why) {
  Impl& m = *impl_;
  ++m.epoch;  // outstanding handshake and authority requests no longer count
  ++health_.link_losses;
  if (status_.authority == AuthorityState::kInControl) ++health_.authority_losses;
  set_authority(status_, AuthorityState::kNoAuthority, now);
  m.authority_in_flight = false;
  m.in_progress_replies = 0;
  m.next_authority_ns = now;
  m.cipher_active = false;
  m.sender.set_cipher(nullptr);
  m.layout.reset();
  m.last_ticks.reset();
  m.next_setpoint_ns = -1;
  m.reacquire_at_ns = now + options_.reacquire_delay_ns;
  m.error("link lost: " + why);
  enter_link(LinkState::kDisconnected, now);
}

void N1Driver::step_link(int64_t now) {
  Impl& m = *impl_;
  const uint64_t epoch = m.epoch;
  switch (status_.link) {
    case LinkState::kDisconnected:
      if (now >= m.reacquire_at_ns) {
        m.detail = "asking for the autopilot's version";
        enter_link(LinkState::kVersion, now);
      }
      return;

    case LinkState::kVersion: {
      if (m.handshake_in_flight || now < m.next_handshake_ns) return;
      const n1::DataBuffer data = n1::encoded(n1::GetVersionRequest{});
      auto r = m.sender.request(data.bytes(), {options_.version_timeout_ns, options_.version_sends},
                                [this, epoch](const n1::SendOutcome& o) { on_version_reply(o, epoch); });
      if (r) m.handshake_in_flight = true;
      else m.error("get version: " + r.message());
      return;
    }

    case LinkState::kActivating: {
      if (m.handshake_in_flight || now < m.next_handshake_ns) return;
      n1::ActivateRequest req;
      req.app_id = options_.app_id;
      req.api_level = options_.api_level;
      req.firmware_version = options_.activation_firmware_version;
      req.bundle_id = options_.bundle_id;
      const n1::DataBuffer data = n1::encoded(req);
      auto r = m.sender.request(data.bytes(), {options_.activation_timeout_ns, options_.activation_sends},
                                [this, epoch](const n1::SendOutcome& o) { on_activation_reply(o, epoch); });
      if (r) m.handshake_in_flight = true;
      else m.error("activate: " + r.message());
      return;
    }

    case LinkState::kConfiguring: {
      if (m.frequency_acked) {
        // Acked but no broadcast yet.
        if (now - m.streaming_reference_ns > options_.link_loss_timeout_ns) {
          lose_link(now, "no broadcast after the frequency was set");
        }
        return;
      }
      if (m.handshake_in_flight || now < m.next_handshake_ns) return;
      n1::SetBroadcastFrequencyRequest req;
      for (size_t i = 0; i < req.rates.size(); ++i) {
        req.rates[i] = static_cast<n1::BroadcastRate>(options_.broadcast_frequency_codes[i]);
      }
      const n1::DataBuffer data = n1::encoded(req);
      auto r = m.sender.request(data.bytes(), {options_.frequency_timeout_ns, options_.frequency_sends},
                                [this, epoch](const n1::SendOutcome& o) { on_frequency_reply(o, epoch); });
      if (r) m.handshake_in_flight = true;
      else m.error("set broadcast frequency: " + r.message());
      return;
    }

    case LinkState::kStreaming: {
      const int64_t last = std::max(m.last_broadcast_ns, m.streaming_reference_ns);
      if (now - last > options_.link_loss_timeout_ns) {
        lose_link(now, "no broadcast for " + std::to_string((now - last) / time::kNsPerMs) + " ms");
      }
      return;
    }
  }
}

void N1Driver::on_version_reply(const n1::SendOutcome& o, uint64_t epoch) {
  Impl& m = *impl_;
  if (epoch != m.epoch || status_.link != LinkState::kVersion) return;
  m.handshake_in_flight = false;
  if (!o.acked()) {
    m.next_handshake_ns = o.t_ns + options_.handshake_retry_period_ns;
    m.error("get version: no answer after " + std::to_string(o.sends) + " sends");
    refresh_status_text();
    return;
  }
  auto reply = n1::decode<n1::VersionReply>(o.ack_data);
  std::optional<n1::BroadcastLayout> layout;
  if (!reply) {
    m.error("get version: bad reply: " + reply.message());
  } else if (reply->ack_code != n1::kAckSuccess) {
    m.error("get version: ack code " + code_hex(reply->ack_code));
  } else {
    auto l = n1::layout_from_version_name(reply->version_name);
    if (!l) {
      m.error("unsupported autopilot '" + reply->version_name + "': " + l.message());
    } else {
      layout = *l;
    }
  }
  if (!layout) {
    ++health_.undecodable_frames;
    m.next_handshake_ns = o.t_ns + options_.handshake_retry_period_ns;
    refresh_status_text();
    return;
  }
  m.layout = layout;
  status_.version_name = reply->version_name;
  auto fw = n1::firmware_from_version_name(reply->version_name);
  status_.firmware_version = fw ? *fw : 0;
  status_.layout = n1::layout_name(*layout);
  m.detail = "autopilot '" + reply->version_name + "', activating app id " + std::to_string(options_.app_id);
  enter_link(LinkState::kActivating, o.t_ns);
}

void N1Driver::on_activation_reply(const n1::SendOutcome& o, uint64_t epoch) {
  Impl& m = *impl_;
  if (epoch != m.epoch || status_.link != LinkState::kActivating) return;
  m.handshake_in_flight = false;
  if (!o.acked()) {
    m.next_handshake_ns = o.t_ns + options_.handshake_retry_period_ns;
    m.error("activate: no answer after " + std::to_string(o.sends) + " sends");
    refresh_status_text();
    return;
  }
  auto reply = n1::decode<n1::CodeReply>(o.ack_data);
  if (!reply) {
    ++health_.undecodable_frames;
    m.next_handshake_ns = o.t_ns + options_.handshake_retry_period_ns;
    m.error("activate: bad reply: " + reply.message());
    refresh_status_text();
    return;
  }
  status_.activation_code = reply->code;
  if (reply->code != static_cast<uint16_t>(n1::ActivationCode::kSuccess)) {
    m.next_handshake_ns = o.t_ns + options_.activation_retry_period_ns;
    m.error("activation refused: code " + activation_code_text(reply->code) + "; retrying every " +
               std::to_string(options_.activation_retry_period_ns / time::kNsPerMs) + " ms");
    refresh_status_text();
    return;
  }
  if (m.cipher) {
    m.cipher_active = true;
    m.sender.set_cipher(m.cipher.get());
  }
  m.detail = "activated; setting the broadcast frequency";
  enter_link(LinkState::kConfiguring, o.t_ns);
}

void N1Driver::on_frequency_reply(const n1::SendOutcome& o, uint64_t epoch) {
  Impl& m = *impl_;
  if (epoch != m.epoch || status_.link != LinkState::kConfiguring) return;
  m.handshake_in_flight = false;
  if (!o.acked()) {
    m.next_handshake_ns = o.t_ns + options_.handshake_retry_period_ns;
    m.error("set broadcast frequency: no answer after " + std::to_string(o.sends) + " sends");
    refresh_status_text();
    return;
  }
  auto reply = n1::decode<n1::CodeReply>(o.ack_data);
  if (!reply || reply->code != n1::kAckSuccess) {
    m.next_handshake_ns = o.t_ns + options_.handshake_retry_period_ns;
    m.error(reply ? "set broadcast frequency: ack code " + code_hex(reply->code)
                     : "set broadcast frequency: bad reply: " + reply.message());
    refresh_status_text();
    return;
  }
  m.frequency_acked = true;
  m.streaming_reference_ns = o.t_ns;
  m.detail = "broadcast frequency set; waiting for telemetry";
  // A broadcast that came after activation counts: streaming starts with the next one anyway.
  refresh_status_text();
}

// ---------------------------------------------------------------------------------------------
// Authority.

void N1Driver::send_authority_request(bool obtain, int64_t now) {
  Impl& m = *impl_;
  const uint64_t epoch = m.epoch;
  const n1::DataBuffer data = n1::encoded(n1::ControlAuthorityRequest{obtain});
  auto r = m.sender.request(data.bytes(), {options_.authority_timeout_ns, options_.authority_sends},
                            [this, epoch, obtain](const n1::SendOutcome& o) { on_authority_reply(o, epoch, obtain); });
  if (r) {
    m.authority_in_flight = true;
  } else {
    m.error(std::string(obtain ? "obtain" : "release") + " control: " + r.message());
    m.next_authority_ns = now + options_.authority_retry_period_ns;
  }
}

void N1Driver::step_authority(int64_t now) {
  Impl& m = *impl_;
  if (status_.link != LinkState::kStreaming) return;
  const N1Telemetry& t = telemetry_;
  const bool device_is_onboard = t.control_info_valid && t.control_device == n1::kControlDeviceOnboard;
  const bool mode_f_returned = std::exchange(m.mode_f_returned, false);
  switch (status_.authority) {
    case AuthorityState::kNoAuthority:
      if (m.want_control && now >= m.next_authority_ns) {
        m.in_progress_replies = 0;
        set_authority(status_, AuthorityState::kRequesting, now);
        m.detail = "requesting control authority";
        refresh_status_text();
      }
      break;
    case AuthorityState::kRefused:
      // Periodically, and at once when the switch returns to F and someone else is in control.
      if (m.want_control && !m.authority_in_flight &&
          (now >= m.next_authority_ns || (mode_f_returned && !device_is_onboard))) {
        m.in_progress_replies = 0;
        m.next_authority_ns = now;
        set_authority(status_, AuthorityState::kRequesting, now);
        m.detail = "requesting control authority again";
        refresh_status_text();
      }
      break;
    case AuthorityState::kLost:
      if (m.want_control && options_.reacquire_on_mode_f && !m.authority_in_flight && t.rc_mode_f &&
          !device_is_onboard && (mode_f_returned || now >= m.next_authority_ns)) {
        m.in_progress_replies = 0;
        m.next_authority_ns = now;
        set_authority(status_, AuthorityState::kRequesting, now);
        m.detail = "mode F: requesting control authority again";
        refresh_status_text();
      }
      break;
    case AuthorityState::kInControl:
      if (t.control_info_valid && !device_is_onboard && now - m.obtained_ns > options_.control_device_grace_ns) {
        ++health_.authority_losses;
        set_authority(status_, AuthorityState::kLost, now);
        m.next_authority_ns = now + options_.authority_retry_period_ns;
        m.error("control authority lost: the broadcast's control device is " + std::to_string(t.control_device));
        refresh_status_text();
      }
      break;
    case AuthorityState::kRequesting:
    case AuthorityState::kReleasing:
      break;
  }
  if (m.authority_in_flight) return;
  if (status_.authority == AuthorityState::kRequesting && now >= m.next_authority_ns) {
    send_authority_request(true, now);
  } else if (status_.authority == AuthorityState::kReleasing) {
    send_authority_request(false, now);
  }
}

void N1Driver::on_authority_reply(const n1::SendOutcome& o, uint64_t epoch, bool obtain) {
  Impl& m = *impl_;
  if (epoch != m.epoch) return;
  m.authority_in_flight = false;
  const int64_t now = o.t_ns;
  const char* what = obtain ? "obtain control" : "release control";
  if (!o.acked()) {
    m.error(std::string(what) + ": no answer after " + std::to_string(o.sends) + " sends");
    set_authority(status_, obtain ? AuthorityState::kNoAuthority : AuthorityState::kNoAuthority, now);
    m.next_authority_ns = now + options_.authority_retry_period_ns;
    refresh_status_text();
    return;
  }
  auto reply = n1::decode<n1::CodeReply>(o.ack_data);
  if (!reply) {
    ++health_.undecodable_frames;
    m.error(std::string(what) + ": bad reply: " + reply.message());
    set_authority(status_, AuthorityState::kNoAuthority, now);
    m.next_authority_ns = now + options_.authority_retry_period_ns;
    refresh_status_text();
    return;
  }
  status_.authority_code = reply->code;
  if (reply->code == n1::kAckNoAuthorization) {
    // The autopilot forgot the activation (it restarted while its broadcast went on): start over.
    lose_link(now, "the autopilot answered 'not activated' (0xFF01) to " + std::string(what));
    return;
  }
  const auto code = static_cast<n1::AuthorityCode>(reply->code);
  if (!obtain) {
    if (code == n1::AuthorityCode::kReleaseInProgress && ++m.in_progress_replies <= options_.authority_in_progress_limit) {
      m.detail = "release control: in progress, asking again";  // stays kReleasing: resent by the next step
    } else {
      set_authority(status_, AuthorityState::kNoAuthority, now);
      m.detail = code == n1::AuthorityCode::kReleased ? "control released"
                                                      : "release control: code " + std::to_string(reply->code);
    }
    refresh_status_text();
    return;
  }
  switch (code) {
    case n1::AuthorityCode::kObtained:
      m.in_progress_replies = 0;
      m.obtained_ns = now;
      if (!m.want_control) {  // released while the obtain was in flight
        m.in_progress_replies = 0;
        set_authority(status_, AuthorityState::kReleasing, now);
        m.detail = "control obtained after release was asked: releasing";
      } else {
        set_authority(status_, AuthorityState::kInControl, now);
        m.detail = "in control";
      }
      break;
    case n1::AuthorityCode::kObtainInProgress:
    case n1::AuthorityCode::kReleaseInProgress:
      if (++m.in_progress_replies <= options_.authority_in_progress_limit) {
        m.next_authority_ns = now;  // the second request of the two-request rule, at once
        m.detail = "obtain control: in progress, asking again";
      } else {
        set_authority(status_, AuthorityState::kNoAuthority, now);
        m.next_authority_ns = now + options_.authority_retry_period_ns;
        m.error("obtain control: still in progress after " + std::to_string(m.in_progress_replies - 1) +
                   " requests; retrying later");
      }
      break;
    case n1::AuthorityCode::kRefused:
      set_authority(status_, AuthorityState::kRefused, now);
      m.next_authority_ns = now + options_.authority_retry_period_ns;
      m.error("obtain control refused: the remote's mode switch is not in F (or API control is disabled)");
      break;
    default:
      set_authority(status_, AuthorityState::kNoAuthority, now);
      m.next_authority_ns = now + options_.authority_retry_period_ns;
      m.error("obtain control: unexpected code " + code_hex(reply->code));
      break;
  }
  if (!m.want_control && status_.authority == AuthorityState::kRequesting) {
    set_authority(status_, AuthorityState::kNoAuthority, now);
  }
  refresh_status_text();
}

void N1Driver::request_control() {
  Impl& m = *impl_;
  m.want_control = true;
  status_.want_control = true;
  if (status_.authority == AuthorityState::kRefused || status_.authority == AuthorityState::kLost ||
      status_.authority == AuthorityState::kNoAuthority) {
    m.next_authority_ns = 0;  // ask at the next step, explicit requests do not wait
    if (status_.authority != AuthorityState::kNoAuthority) {
      set_authority(status_, AuthorityState::kRequesting, clock_.now_ns());
      m.in_progress_replies = 0;
    }
  }
  refresh_status_text();
}

void N1Driver::release_control() {
  Impl& m = *impl_;
  m.want_control = false;
  status_.want_control = false;
  m.next_setpoint_ns = -1;
  const int64_t now = clock_.now_ns();
  switch (status_.authority) {
    case AuthorityState::kInControl:
      m.in_progress_replies = 0;
      set_authority(status_, AuthorityState::kReleasing, now);
      m.detail = "releasing control";
      break;
    case AuthorityState::kRequesting:
      // An obtain may be in flight: its reply decides (obtained -> release).
      if (!m.authority_in_flight) set_authority(status_, AuthorityState::kNoAuthority, now);
      break;
    default:
      if (status_.authority != AuthorityState::kReleasing) set_authority(status_, AuthorityState::kNoAuthority, now);
      break;
  }
  refresh_status_text();
}

// ---------------------------------------------------------------------------------------------
// Setpoints.

bool N1Driver::set_attitude_setpoint(const AttitudeThrustSetpoint& sp) {
  Impl& m = *impl_;
  if (!std::isfinite(sp.roll_rad) || !std::isfinite(sp.pitch_rad) || !std::isfinite(sp.thrust_N) ||
      !std::isfinite(sp.yaw_rate_radps)) {
    ++health_.setpoints_rejected;
    return false;
  }
  m.setpoint_kind = Impl::SetpointKind::kAttitude;
  m.attitude_sp = sp;
  m.setpoint_stamp_ns = clock_.now_ns();
  return true;
}

bool N1Driver::set_attitude_setpoint_mass_normalised(double roll_rad, double pitch_rad, double thrust_mps2,
                                                     double yaw_rate_radps) {
  return set_attitude_setpoint(
      AttitudeThrustSetpoint{roll_rad, pitch_rad, thrust_N_from_mass_normalised(thrust_mps2, options_), yaw_rate_radps});
}

bool N1Driver::set_velocity_setpoint(const VelocitySetpoint& sp) {
  Impl& m = *impl_;
  if (!std::isfinite(sp.vx_w_mps) || !std::isfinite(sp.vy_w_mps) || !std::isfinite(sp.vz_w_mps) ||
      !std::isfinite(sp.yaw_rate_radps)) {
    ++health_.setpoints_rejected;
    return false;
  }
  m.setpoint_kind = Impl::SetpointKind::kVelocity;
  m.velocity_sp = sp;
  m.setpoint_stamp_ns = clock_.now_ns();
  return true;
}

void N1Driver::clear_setpoint() {
  impl_->setpoint_kind = Impl::SetpointKind::kNone;
  impl_->next_setpoint_ns = -1;
  impl_->send_now = false;
}

void N1Driver::send_setpoint_now() {
  Impl& m = *impl_;
  if (m.next_setpoint_ns < 0 || m.setpoint_kind == Impl::SetpointKind::kNone) return;  // not streaming
  m.send_now = true;
  const int64_t now = clock_.now_ns();
  const int64_t earliest = m.last_setpoint_sent_ns < 0
                               ? now
                               : std::max(now, m.last_setpoint_sent_ns + options_.setpoint_min_interval_ns);
  m.next_setpoint_ns = std::min(m.next_setpoint_ns, earliest);
}

void N1Driver::step_setpoints(int64_t now, std::vector<uint8_t>& out) {
  Impl& m = *impl_;
  const bool in_control = status_.link == LinkState::kStreaming && status_.authority == AuthorityState::kInControl;
  if (!in_control || m.setpoint_kind == Impl::SetpointKind::kNone) {
    m.next_setpoint_ns = -1;
    m.send_now = false;
    status_.setpoint_fresh = false;
    return;
  }
  if (m.next_setpoint_ns < 0 || now - m.next_setpoint_ns >= m.setpoint_period_ns) {
    m.next_setpoint_ns = now;  // (re)start the stream, or skip slots a late tick missed
  }
  if (now < m.next_setpoint_ns) return;
  // An early send (send_setpoint_now) re-phases the stream: the next slot is a period after it.
  m.next_setpoint_ns = m.send_now ? now + m.setpoint_period_ns : m.next_setpoint_ns + m.setpoint_period_ns;
  m.send_now = false;
  const bool fresh = now - m.setpoint_stamp_ns <= options_.setpoint_stale_ns;
  status_.setpoint_fresh = fresh;
  if (!fresh) {
    ++health_.setpoints_stale;
    return;
  }
  ClampFlags clamped;
  const MovementCommand cmd = m.setpoint_kind == Impl::SetpointKind::kAttitude
                                  ? attitude_command(m.attitude_sp, options_, &clamped)
                                  : velocity_command(m.velocity_sp, options_, &clamped);
  n1::MovementControl mc;
  mc.flag = cmd.flag;
  mc.x = cmd.x;
  mc.y = cmd.y;
  mc.z = cmd.z;
  mc.yaw = cmd.yaw;
  const n1::DataBuffer data = n1::encoded(mc);
  // Movement control goes on session 0 (no ACK); encrypted when the link is.
  auto frame = m.sender.encode_unreliable(data.bytes());
  if (!frame) {
    m.error("movement control: " + frame.message());
    return;
  }
  out.insert(out.end(), frame->begin(), frame->end());
  ++health_.frames_sent;
  ++health_.setpoints_sent;
  if (clamped.any()) ++health_.setpoints_clamped;
  m.setpoint_times_ns.push_back(now);
  m.last_setpoint_sent_ns = now;
  last_command_ = cmd;
}

// ---------------------------------------------------------------------------------------------
// Tasks.

bool N1Driver::request_task(N1Task task, TaskCallback callback) {
  Impl& m = *impl_;
  const int64_t now = clock_.now_ns();
  TaskResult result{task, TaskOutcome::kNotInControl, 0, now};
  if (!in_control()) {
    if (callback) callback(result);
    return false;
  }
  if (m.task_in_flight) {
    result.outcome = TaskOutcome::kBusy;
    if (callback) callback(result);
    return false;
  }
  n1::TaskRequest req;
  req.sequence = m.task_sequence++;
  req.task = static_cast<uint8_t>(task);
  const n1::DataBuffer data = n1::encoded(req);
  auto r = m.sender.request(data.bytes(), {options_.task_timeout_ns, options_.task_sends},
                            [this, task, callback](const n1::SendOutcome& o) {
                              Impl& mm = *impl_;
                              mm.task_in_flight = false;
                              TaskResult res{task, TaskOutcome::kTimeout, 0, o.t_ns};
                              if (o.acked()) {
                                auto reply = n1::decode<n1::CodeReply>(o.ack_data);
                                res.code = reply ? reply->code : 0;
                                res.outcome = reply && reply->code == static_cast<uint16_t>(n1::TaskCode::kStarted)
                                                  ? TaskOutcome::kStarted
                                                  : TaskOutcome::kFailed;
                              }
                              mm.detail = std::string("task ") + task_name(task) + ": " +
                                          task_outcome_name(res.outcome) +
                                          (o.acked() ? " (code " + std::to_string(res.code) + ")" : "");
                              mm.task_results.emplace_back(callback, res);
                            });
  if (!r) {
    result.outcome = TaskOutcome::kBusy;
    if (callback) callback(result);
    return false;
  }
  m.task_in_flight = true;
  return true;
}

void N1Driver::deliver_task_results() {
  // Outside the codec's callbacks, so that a result callback may call into the driver.
  auto results = std::move(impl_->task_results);
  impl_->task_results.clear();
  for (auto& [callback, result] : results) {
    if (callback) callback(result);
  }
}

// ---------------------------------------------------------------------------------------------
// Tick.

std::vector<uint8_t> N1Driver::tick(int64_t now_ns) {
  Impl& m = *impl_;
  m.now_ns = now_ns;
  if (!m.started) {
    m.started = true;
    m.reacquire_at_ns = now_ns;
    status_.link_state_since_ns = now_ns;
    status_.authority_state_since_ns = now_ns;
  }
  std::vector<uint8_t> out;
  step_link(now_ns);
  step_authority(now_ns);
  for (const n1::Bytes& frame : m.sender.tick(now_ns)) {
    out.insert(out.end(), frame.begin(), frame.end());
    ++health_.frames_sent;
  }
  for (const n1::Bytes& ack : m.pending_acks) {
    out.insert(out.end(), ack.begin(), ack.end());
    ++health_.frames_sent;
  }
  m.pending_acks.clear();
  step_setpoints(now_ns, out);
  health_.tx_bytes += out.size();

  // Rate windows: events in (now - window, now]. A steady stream's rate is its mean inter-arrival
  // rate, (n - 1) / (last - first): counting n events per window would read 51 Hz for a 50 Hz
  // stream whenever the window's edges fall just after an event. Once the stream pauses for more
  // than two mean periods, the count per window takes over, so a stopped stream decays to 0.
  const int64_t window = options_.health_window_ns;
  auto trim = [&](std::deque<int64_t>& q) {
    while (!q.empty() && q.front() <= now_ns - window) q.pop_front();
    const double per_window = static_cast<double>(q.size()) / time::to_s(window);
    if (q.size() < 3 || q.back() <= q.front()) return per_window;
    const double span_s = time::to_s(q.back() - q.front());
    const double mean_period_s = span_s / static_cast<double>(q.size() - 1);
    if (time::to_s(now_ns - q.back()) > 2.0 * mean_period_s) return per_window;
    return static_cast<double>(q.size() - 1) / span_s;
  };
  health_.broadcast_rate_hz = trim(m.broadcast_times_ns);
  health_.setpoint_rate_hz = trim(m.setpoint_times_ns);
  health_.last_broadcast_age_ns = m.last_broadcast_ns < 0 ? -1 : now_ns - m.last_broadcast_ns;
  health_.last_frame_age_ns = m.last_frame_ns < 0 ? -1 : now_ns - m.last_frame_ns;
  update_health_counters();
  deliver_task_results();
  return out;
}

int64_t N1Driver::next_deadline_ns() const {
  const Impl& m = *impl_;
  int64_t next = m.now_ns + 20 * time::kNsPerMs;
  if (auto d = m.sender.next_deadline_ns()) next = std::min(next, *d);
  if (m.next_setpoint_ns >= 0) next = std::min(next, m.next_setpoint_ns);
  if (status_.link == LinkState::kDisconnected) next = std::min(next, m.reacquire_at_ns);
  if (!m.handshake_in_flight && status_.link != LinkState::kStreaming && status_.link != LinkState::kDisconnected) {
    next = std::min(next, m.next_handshake_ns);
  }
  return std::max(next, m.now_ns);
}

void N1Driver::update_health_counters() {
  const Impl& m = *impl_;
  const n1::DecoderStats& d = m.decoder.stats();
  health_.frames_ok = d.frames;
  health_.crc16_errors = d.crc16_errors;
  health_.crc32_errors = d.crc32_errors;
  health_.invalid_headers = d.invalid_headers + d.oversize_frames;
  health_.discarded_bytes = d.discarded_bytes;
  health_.retransmissions = m.sender.stats().resends;
  health_.timeouts = m.sender.stats().timed_out;
}

void N1Driver::refresh_status_text() {
  const Impl& m = *impl_;
  std::string text = link_state_name(status_.link);
  if (status_.link == LinkState::kStreaming) {
    text += ", ";
    text += authority_state_name(status_.authority);
  }
  if (!m.detail.empty()) text += ": " + m.detail;
  status_.text = std::move(text);
  status_.last_error = m.last_error;
}

}  // namespace kestrel::daemon
