#include "daemon/app/dds_bridge.h"

#include <cmath>
#include <limits>

#include "common/dds/names.h"
#include "common/dds/reader.h"
#include "common/dds/sample.h"
#include "common/dds/writer.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "common/time/clock.h"
#include "daemon/app/retransmissions.h"

namespace kestrel::daemon {
namespace {

namespace topics = msgs::topics;
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

void set_header(msgs::Header& h, int64_t stamp_ns, const char* frame_id) {
  h.stamp = dds::to_ros_time(stamp_ns);
  dds::set_string(h.frame_id, frame_id);
}

void set_vec(msgs::Vector3& out, const Eigen::Vector3d& v) {
  out.x = v.x();
  out.y = v.y();
  out.z = v.z();
}

uint8_t link_code(LinkState s) {
  switch (s) {
    case LinkState::kDisconnected: return kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_DOWN;
    case LinkState::kStreaming: return kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP;
    default: return kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_CONNECTING;
  }
}

uint8_t authority_code(AuthorityState s) {
  switch (s) {
    case AuthorityState::kNoAuthority:
    case AuthorityState::kReleasing:
      return kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_RELEASED;
    case AuthorityState::kRequesting:
      return kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_REQUESTING;
    case AuthorityState::kInControl:
      return kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED;
    case AuthorityState::kRefused:
      return kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_REFUSED;
    case AuthorityState::kLost:
      return kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_LOST;
  }
  return kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_UNKNOWN;
}

uint8_t mode_switch_code(const N1Telemetry& t) {
  if (!t.rc_valid) return kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_UNKNOWN;
  if (t.rc_mode > 4000) return kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_F;
  if (t.rc_mode < -4000) return kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_P;
  return kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_A;
}

}  // namespace

struct DdsBridge::Impl {
  Impl(dds::Participant& p, std::string v)
      : vehicle(std::move(v)),
        status(p, dds::topic_name(vehicle, topics::kStatus), msgs::QosProfile::kLatched),
        link(p, dds::topic_name(vehicle, topics::kLink), msgs::QosProfile::kLatched),
        autopilot(p, dds::topic_name(vehicle, topics::kAutopilotState),
                  msgs::QosProfile::kSensorData),
        imu(p, dds::topic_name(vehicle, topics::kAutopilotImu), msgs::QosProfile::kSensorData),
        battery(p, dds::topic_name(vehicle, topics::kBattery), msgs::QosProfile::kDefault),
        commands(p, dds::topic_name(vehicle, topics::kCommand), msgs::QosProfile::kDefault),
        acks(p, dds::topic_name(vehicle, topics::kCommandAck), msgs::QosProfile::kDefault),
        odometry(p, dds::topic_name(vehicle, topics::kOdometry), msgs::QosProfile::kSensorData),
        goals(p, dds::topic_name(vehicle, topics::kGoalPose), msgs::QosProfile::kDefault),
        reference(p, dds::topic_name(vehicle, topics::kControlReference),
                  msgs::QosProfile::kDefault),  // reliable: logs evaluate it
        wrench(p, dds::topic_name(vehicle, topics::kExternalWrench), msgs::QosProfile::kDefault),
        sim_truth(p, dds::topic_name(vehicle, topics::kSimGroundTruth), msgs::QosProfile::kDefault),
        sim_air_force(p, dds::topic_name(vehicle, topics::kSimAirForce), msgs::QosProfile::kDefault),
        mission_chunks(p, dds::topic_name(vehicle, topics::kMissionUpload), msgs::QosProfile::kDefault),
        mission_progress(p, dds::topic_name(vehicle, topics::kMissionProgress),
                         msgs::QosProfile::kLatched) {}
  std::string vehicle;
  dds::Writer<msgs::VehicleStatus> status;
  dds::Writer<msgs::LinkHealth> link;
  dds::Writer<msgs::AutopilotState> autopilot;
  dds::Writer<msgs::Imu> imu;
  dds::Writer<msgs::BatteryState> battery;
  dds::Reader<msgs::Command> commands;
  dds::Writer<msgs::CommandAck> acks;
  dds::Writer<msgs::Odometry> odometry;
  dds::Reader<msgs::PoseStamped> goals;
  dds::Writer<msgs::Odometry> reference;
  dds::Writer<msgs::WrenchStamped> wrench;
  dds::Writer<msgs::Odometry> sim_truth;
  dds::Writer<msgs::WrenchStamped> sim_air_force;
  dds::Reader<msgs::MissionChunk> mission_chunks;
  dds::Writer<msgs::MissionProgress> mission_progress;
  uint64_t goal_count = 0;
  CommandGate* gate = nullptr;
  std::vector<CommandReply> rejected;
  Retransmissions retransmissions;
  // A retransmission of a request already taken in: its latest reply once more (none yet: the
  // original is still being judged, its reply will come). True if `source, id, part` was seen.
  bool is_retransmission(const std::string& source, uint64_t id, uint32_t part) {
    const int64_t now = time::monotonic_ns();
    if (retransmissions.classify(source, id, part, now) == Retransmissions::Verdict::kNew) return false;
    if (auto r = retransmissions.last_reply(source, id)) rejected.push_back(*r);
    return true;
  }
};

DdsBridge::DdsBridge(dds::Participant& participant, std::string vehicle)
    : impl_(std::make_unique<Impl>(participant, std::move(vehicle))) {}

DdsBridge::~DdsBridge() = default;

void DdsBridge::publish_broadcast(const N1Telemetry& t, int64_t stamp_ns) {
  dds::Sample<msgs::AutopilotState> s;
  set_header(s->header, stamp_ns, "ned");
  s->presence = t.presence;
  s->broadcast_seq = t.broadcast_seq;
  s->time_ticks = t.ticks_400hz;
  s->time_ns = t.time_ns;
  s->time_sync_flag = t.time_sync_flag;
  s->q_ned_frd = {t.q_n_d.x(), t.q_n_d.y(), t.q_n_d.z(), t.q_n_d.w()};
  set_vec(s->acceleration, t.acc_raw);
  set_vec(s->v_ned_mps, t.v_n_mps);
  s->velocity_health = t.velocity_health;
  set_vec(s->w_frd_radps, t.w_d_radps);
  s->latitude_rad = t.latitude_rad;
  s->longitude_rad = t.longitude_rad;
  s->altitude_m = static_cast<float>(t.altitude_m);
  s->height_m = static_cast<float>(t.height_m);
  s->position_health = t.position_health;
  s->magnetometer[0] = t.mag_x;
  s->magnetometer[1] = t.mag_y;
  s->magnetometer[2] = t.mag_z;
  s->rc_roll = t.rc_roll;
  s->rc_pitch = t.rc_pitch;
  s->rc_yaw = t.rc_yaw;
  s->rc_throttle = t.rc_throttle;
  s->rc_mode = t.rc_mode;
  s->rc_gear = t.rc_gear;
  s->gimbal_rpy_deg = {t.gimbal_roll, t.gimbal_pitch, t.gimbal_yaw};
  s->flight_status = t.flight_status_valid ? t.flight_status : 0;
  s->battery_pct = t.battery_valid ? t.battery_pct : 255;
  s->control_mode = t.control_info_valid ? t.control_mode : 255;
  s->control_device = t.control_info_valid ? t.control_device : 255;
  impl_->autopilot.write(*s, stamp_ns);

  // sensor_msgs/Imu in the paper's body frame (FLU), orientation body -> world (north-west-up).
  dds::Sample<msgs::Imu> imu;
  set_header(imu->header, stamp_ns, "base_link");
  imu->orientation = {t.q_w_b.x(), t.q_w_b.y(), t.q_w_b.z(), t.q_w_b.w()};
  set_vec(imu->angular_velocity, t.w_b_radps);
  set_vec(imu->linear_acceleration, t.acc_zup);
  if (!t.attitude_valid) imu->orientation_covariance[0] = -1.0;
  if (!t.angular_rate_valid) imu->angular_velocity_covariance[0] = -1.0;
  if (!t.acceleration_valid) imu->linear_acceleration_covariance[0] = -1.0;
  impl_->imu.write(*imu, stamp_ns);
}

void DdsBridge::publish_status(const N1Driver& driver, const DaemonHealth& health,
                               int64_t stamp_ns) {
  const N1Telemetry& t = driver.telemetry();
  const N1Status& st = driver.status();
  const N1LinkHealth& h = driver.link_health();

  dds::Sample<msgs::VehicleStatus> s;
  set_header(s->header, stamp_ns, "");
  dds::set_string(s->vehicle, impl_->vehicle);
  s->link_state = link_code(st.link);
  if (st.link == LinkState::kDisconnected && h.link_losses > 0) {
    s->link_state = kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_LOST;
  }
  s->authority_state = authority_code(st.authority);
  dds::set_string(s->driver_state, std::string(link_state_name(st.link)) + "/" +
                                       authority_state_name(st.authority));
  s->flight_status = t.flight_status_valid ? t.flight_status : 0;
  s->battery_pct = t.battery_valid ? static_cast<float>(t.battery_pct) : kNaNf;
  s->control_device = t.control_info_valid ? t.control_device : 255;
  s->control_mode = t.control_info_valid ? t.control_mode : 255;
  s->mode_switch = mode_switch_code(t);
  s->broadcast_rate_hz = static_cast<float>(h.broadcast_rate_hz);
  s->setpoint_rate_hz = static_cast<float>(h.setpoint_rate_hz);
  dds::set_string(s->estimator_state, health.estimator_state);
  dds::set_string(s->controller_state, health.controller_state);
  dds::set_string(s->firmware_version, st.version_name);
  dds::set_string(s->last_error, st.last_error);
  s->uptime_ns = health.uptime_ns;
  dds::set_string(s->odometry_source, health.odometry_source);
  s->odometry_age_ns = health.odometry_age_ns;
  s->position_w_m = {health.position_w_m.x(), health.position_w_m.y(), health.position_w_m.z()};
  set_vec(s->external_force_w_n, health.external_force_w_N);
  s->latency_p50_ms = static_cast<float>(health.latency_p50_ms);
  s->latency_p99_ms = static_cast<float>(health.latency_p99_ms);
  s->latency_samples = health.latency_samples;
  s->image_latency_p50_ms = static_cast<float>(health.image_latency_p50_ms);
  s->image_latency_p99_ms = static_cast<float>(health.image_latency_p99_ms);
  s->image_latency_samples = health.image_latency_samples;
  s->image_arrival_latency_p50_ms = static_cast<float>(health.image_arrival_latency_p50_ms);
  s->image_arrival_latency_p99_ms = static_cast<float>(health.image_arrival_latency_p99_ms);
  s->nmpc_solve_p99_ms = static_cast<float>(health.nmpc_solve_p99_ms);
  dds::set_string(s->failsafe_state, health.failsafe_state);
  dds::set_string(s->failsafe_reason, health.failsafe_reason);
  dds::set_string(s->prearm, health.prearm);
  dds::set_string(s->prearm_categories, health.prearm_categories);
  impl_->status.write(*s, stamp_ns);

  dds::Sample<msgs::LinkHealth> l;
  set_header(l->header, stamp_ns, "");
  dds::set_string(l->vehicle, impl_->vehicle);
  dds::set_string(l->port, health.port);
  l->broadcast_rate_hz = static_cast<float>(h.broadcast_rate_hz);
  l->setpoint_rate_hz = static_cast<float>(h.setpoint_rate_hz);
  l->frames_ok = h.frames_ok;
  l->frames_sent = h.frames_sent;
  l->crc16_errors = h.crc16_errors;
  l->crc32_errors = h.crc32_errors;
  l->bytes_discarded = h.discarded_bytes;
  l->sequence_gaps = h.broadcast_gaps;
  l->retransmissions = h.retransmissions;
  l->ack_timeouts = h.timeouts;
  l->last_frame_age_ns = h.last_frame_age_ns;
  impl_->link.write(*l, stamp_ns);

  if (t.battery_valid) {
    dds::Sample<msgs::BatteryState> b;
    set_header(b->header, stamp_ns, "");
    b->voltage = kNaNf;
    b->temperature = kNaNf;
    b->current = kNaNf;
    b->charge = kNaNf;
    b->capacity = kNaNf;
    b->design_capacity = 4.5f;  // Ah, TB47D 6S 4500 mAh
    b->percentage = static_cast<float>(t.battery_pct) / 100.0f;
    b->power_supply_status = 2;      // discharging
    b->power_supply_health = 0;      // unknown
    b->power_supply_technology = 3;  // LiPo
    b->present = true;
    impl_->battery.write(*b, stamp_ns);
  }
}

std::vector<CommandRequest> DdsBridge::take_commands() {
  std::vector<CommandRequest> out;
  impl_->commands.take_each([&](const msgs::Command& c, const dds_sample_info_t&) {
    if (dds::str(c.vehicle) != impl_->vehicle) return;
    CommandRequest r;
    r.request_id = c.request_id;
    r.source = std::string(dds::str(c.source));
    r.kind = c.kind <= static_cast<uint8_t>(CommandKind::kAttitude) ||
                     (c.kind >= static_cast<uint8_t>(CommandKind::kMissionStart) &&
                      c.kind <= static_cast<uint8_t>(CommandKind::kGcsHeartbeat)) ||
                     c.kind == static_cast<uint8_t>(CommandKind::kCalibration)
                 ? static_cast<CommandKind>(c.kind)
                 : CommandKind::kNone;
    r.target_height_m = c.target_height_m;
    r.position_w_m = {c.position_w_m.x, c.position_w_m.y, c.position_w_m.z};
    r.yaw_w_rad = c.yaw_w_rad;
    for (double p : dds::view(c.params)) r.params.push_back(p);
    if (impl_->is_retransmission(r.source, r.request_id, 0)) return;
    if (impl_->gate) {
      if (auto why = impl_->gate->check(c)) {
        impl_->rejected.push_back({r.request_id, r.source, r.kind, CommandState::kRejected, *why, 0});
        return;
      }
    }
    impl_->retransmissions.remember(r.source, r.request_id, 0, time::monotonic_ns());
    out.push_back(std::move(r));
  });
  return out;
}

namespace {
void fill_odometry(msgs::Odometry& out, const OdometryMessage& o);
}  // namespace

void DdsBridge::publish_odometry(const OdometryMessage& o) {
  dds::Sample<msgs::Odometry> m;
  fill_odometry(*m, o);
  impl_->odometry.write(*m, o.stamp_ns);
}

void DdsBridge::publish_reference(const OdometryMessage& o) {
  dds::Sample<msgs::Odometry> m;
  fill_odometry(*m, o);
  impl_->reference.write(*m, o.stamp_ns);
}

void DdsBridge::publish_sim_ground_truth(const OdometryMessage& o) {
  dds::Sample<msgs::Odometry> m;
  fill_odometry(*m, o);
  impl_->sim_truth.write(*m, o.stamp_ns);
}

namespace {
void fill_odometry(msgs::Odometry& out, const OdometryMessage& o) {
  msgs::Odometry* m = &out;
  set_header(m->header, o.stamp_ns, o.frame_id.c_str());
  dds::set_string(m->child_frame_id, o.child_frame_id);
  m->pose.pose.position = {o.p_w_b_m.x(), o.p_w_b_m.y(), o.p_w_b_m.z()};
  m->pose.pose.orientation = {o.q_w_b.x(), o.q_w_b.y(), o.q_w_b.z(), o.q_w_b.w()};
  set_vec(m->twist.twist.linear, o.q_w_b.conjugate() * o.v_w_b_mps);  // twist in the child frame
  set_vec(m->twist.twist.angular, o.w_b_radps);
  for (int i = 0; i < 3; ++i) {
    m->pose.covariance[i * 7] = o.position_std_m * o.position_std_m;
    m->pose.covariance[(i + 3) * 7] = o.attitude_std_rad * o.attitude_std_rad;
    m->twist.covariance[i * 7] = o.velocity_std_mps * o.velocity_std_mps;
    m->twist.covariance[(i + 3) * 7] = o.angular_rate_std_radps * o.angular_rate_std_radps;
  }
}
}  // namespace

void DdsBridge::publish_external_force(int64_t stamp_ns, const Eigen::Vector3d& force_w_N) {
  dds::Sample<msgs::WrenchStamped> w;
  set_header(w->header, stamp_ns, "world");
  set_vec(w->wrench.force, force_w_N);
  w->wrench.torque = {NAN, NAN, NAN};
  impl_->wrench.write(*w, stamp_ns);
}

void DdsBridge::publish_sim_air_force(int64_t stamp_ns, const Eigen::Vector3d& force_w_N) {
  dds::Sample<msgs::WrenchStamped> w;
  set_header(w->header, stamp_ns, "world");
  set_vec(w->wrench.force, force_w_N);
  w->wrench.torque = {NAN, NAN, NAN};
  impl_->sim_air_force.write(*w, stamp_ns);
}

std::vector<CommandRequest> DdsBridge::take_goal_poses() {
  std::vector<CommandRequest> out;
  impl_->goals.take_each([&](const msgs::PoseStamped& g, const dds_sample_info_t&) {
    CommandRequest r;
    r.request_id = ++impl_->goal_count;
    r.source = "goal_pose";
    r.kind = CommandKind::kGoto;
    r.target_height_m = NAN;
    r.position_w_m = {g.pose.position.x, g.pose.position.y, g.pose.position.z};
    const auto& q = g.pose.orientation;
    const double n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
    // ZYX yaw of the orientation; an all-zero quaternion (unset) keeps the yaw.
    r.yaw_w_rad = n2 > 1e-12 ? std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
                             : NAN;
    out.push_back(std::move(r));
  });
  return out;
}

void DdsBridge::publish_reply(const CommandReply& reply) {
  dds::Sample<msgs::CommandAck> a;
  set_header(a->header, reply.stamp_ns, "");
  a->request_id = reply.request_id;
  dds::set_string(a->source, reply.source);
  a->kind = static_cast<uint8_t>(reply.kind);
  a->state = static_cast<uint8_t>(reply.state);
  dds::set_string(a->reason, reply.reason);
  impl_->acks.write(*a, reply.stamp_ns);
  impl_->retransmissions.on_reply(reply);
}

std::vector<mission::MissionChunk> DdsBridge::take_mission_chunks() {
  std::vector<mission::MissionChunk> out;
  impl_->mission_chunks.take_each([&](const msgs::MissionChunk& c, const dds_sample_info_t&) {
    if (dds::str(c.vehicle) != impl_->vehicle) return;
    const std::string source(dds::str(c.source));
    if (impl_->is_retransmission(source, c.upload_id, c.chunk_index)) return;
    if (impl_->gate) {
      if (auto why = impl_->gate->check(c)) {
        impl_->rejected.push_back({c.upload_id, source, CommandKind::kMissionUpload, CommandState::kRejected, *why, 0});
        return;
      }
    }
    impl_->retransmissions.remember(source, c.upload_id, c.chunk_index, time::monotonic_ns());
    mission::MissionChunk m;
    m.source = std::string(dds::str(c.source));
    m.upload_id = c.upload_id;
    m.version = c.version;
    m.name = std::string(dds::str(c.name));
    m.chunk_index = c.chunk_index;
    m.chunk_count = c.chunk_count;
    m.total_size = c.total_size;
    m.total_crc32 = c.total_crc32;
    m.chunk_crc32 = c.chunk_crc32;
    const auto data = dds::view(c.data);
    m.data.assign(data.begin(), data.end());
    out.push_back(std::move(m));
  });
  return out;
}

void DdsBridge::set_command_gate(CommandGate* gate) { impl_->gate = gate; }

void DdsBridge::set_retransmit_retention(int64_t retention_ns) {
  impl_->retransmissions = Retransmissions(retention_ns);
}

std::vector<CommandReply> DdsBridge::take_rejected(int64_t now_ns) {
  std::vector<CommandReply> out;
  out.swap(impl_->rejected);
  for (CommandReply& r : out) r.stamp_ns = now_ns;
  return out;
}

void DdsBridge::publish_mission_progress(const mission::MissionProgress& p, int64_t stamp_ns) {
  dds::Sample<msgs::MissionProgress> m;
  set_header(m->header, stamp_ns, "");
  dds::set_string(m->vehicle, impl_->vehicle);
  m->version = p.version;
  dds::set_string(m->name, p.name);
  m->state = static_cast<uint8_t>(p.state);
  m->waypoint_index = p.waypoint_index;
  m->waypoint_count = p.waypoint_count;
  m->fraction = static_cast<float>(p.fraction);
  m->distance_to_go_m = static_cast<float>(p.distance_to_go_m);
  m->elapsed_s = static_cast<float>(p.elapsed_s);
  m->duration_s = static_cast<float>(p.duration_s);
  dds::set_string(m->reason, p.reason);
  impl_->mission_progress.write(*m, stamp_ns);
}

}  // namespace kestrel::daemon
