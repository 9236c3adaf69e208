#include "gcs/watch/watch.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/dds/names.h"
#include "common/dds/reader.h"
#include "common/math/frames.h"
#include "common/msgs/topics.h"
#include "gcs/client/names.h"

namespace kestrel::gcs {
namespace {

constexpr std::int64_t kPollSliceNs = 20'000'000;
constexpr double kNsToS = 1e-9;
constexpr double kRadToDeg = 180.0 / M_PI;
constexpr double kEarthRadiusM = 6378137.0;  // as the simulator's local tangent sphere
constexpr double kMaxLatencyS = 10.0;        // beyond: clocks not comparable (lockstep)
constexpr std::uint32_t kPosAtt = kestrel_msgs_msg_dds__AutopilotState_Constants_HAS_POSITION |
                                  kestrel_msgs_msg_dds__AutopilotState_Constants_HAS_ATTITUDE;

std::int64_t wall_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
std::int64_t steady_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
nlohmann::json vec(double x, double y, double z) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return nullptr;
  return {x, y, z};
}

struct Derived {
  std::string source;  // "odometry" | "autopilot" | ""
  math::Vec3 p{NAN, NAN, NAN}, v{NAN, NAN, NAN};
  math::Vec3 rpy_deg{NAN, NAN, NAN};
  math::Vec3 sigma_p{NAN, NAN, NAN};
  math::Vec3 setpoint{NAN, NAN, NAN};
  std::string setpoint_source;
  double setpoint_error_m = NAN;
  double battery_pct = NAN, battery_v = NAN;
  double latency_s = NAN;  // autopilot/state: stamp -> reception here
  double loop_latency_p50_ms = NAN, loop_latency_p99_ms = NAN, nmpc_p99_ms = NAN;  // daemon's
  std::string odometry_source;  // the daemon's (e.g. "sim_ground_truth")
  math::Vec3 force_N{NAN, NAN, NAN};
  std::vector<std::pair<std::string, std::string>> vi;  // key, value
  bool vi_present = false;
};

Derived derive(const VehicleTelemetry& t, std::int64_t /*now_wall*/) {
  Derived d;
  if (t.odometry.sample) {
    const msgs::Odometry& o = **t.odometry.sample;
    d.source = "odometry";
    d.p = math::Vec3(o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z);
    const math::Quat q(o.pose.pose.orientation.w, o.pose.pose.orientation.x,
                       o.pose.pose.orientation.y, o.pose.pose.orientation.z);
    if (q.norm() > 0.5) {
      const math::Quat qn = q.normalized();
      const math::EulerZyx e = math::euler_from_quat(qn);
      d.rpy_deg = math::Vec3(e.roll_rad, e.pitch_rad, e.yaw_rad) * kRadToDeg;
      // twist is in the child (body) frame (nav_msgs): rotate into w.
      d.v = qn * math::Vec3(o.twist.twist.linear.x, o.twist.twist.linear.y, o.twist.twist.linear.z);
    }
    for (int k = 0; k < 3; ++k) {
      const double c = o.pose.covariance[k * 7];
      d.sigma_p[k] = c >= 0 ? std::sqrt(c) : NAN;
    }
  } else if (t.autopilot.sample && ((*t.autopilot.sample)->presence & kPosAtt) == kPosAtt &&
             t.have_origin) {
    const msgs::AutopilotState& a = **t.autopilot.sample;
    d.source = "autopilot";
    const double north = (a.latitude_rad - t.lat0_rad) * kEarthRadiusM;
    const double east = (a.longitude_rad - t.lon0_rad) * kEarthRadiusM * std::cos(t.lat0_rad);
    d.p = math::Vec3(north, -east, a.height_m);
    const math::Quat q_n_d(a.q_ned_frd.w, a.q_ned_frd.x, a.q_ned_frd.y, a.q_ned_frd.z);
    if (q_n_d.norm() > 0.5) {
      const math::EulerZyx e = math::euler_from_quat(math::q_w_b_from_q_n_d(q_n_d.normalized()));
      d.rpy_deg = math::Vec3(e.roll_rad, e.pitch_rad, e.yaw_rad) * kRadToDeg;
    }
    if (a.presence & kestrel_msgs_msg_dds__AutopilotState_Constants_HAS_VELOCITY) {
      d.v = math::world_from_ned(math::Vec3(a.v_ned_mps.x, a.v_ned_mps.y, a.v_ned_mps.z));
    }
  }
  if (t.reference.sample) {
    const auto& p = (*t.reference.sample)->pose.pose.position;
    d.setpoint = math::Vec3(p.x, p.y, p.z);
    d.setpoint_source = "reference";
  } else if (t.goal.sample) {
    const auto& p = (*t.goal.sample)->pose.position;
    d.setpoint = math::Vec3(p.x, p.y, p.z);
    d.setpoint_source = "goal_pose";
  }
  if (d.setpoint.allFinite() && d.p.allFinite()) d.setpoint_error_m = (d.setpoint - d.p).norm();
  if (t.battery.sample) {
    d.battery_pct = (*t.battery.sample)->percentage * 100.0;
    d.battery_v = (*t.battery.sample)->voltage;
  } else if (t.status.sample) {
    d.battery_pct = (*t.status.sample)->battery_pct;
  }
  if (t.autopilot.sample) {
    const double l = static_cast<double>(t.autopilot.receive_wall_ns -
                                         dds::from_ros_time((*t.autopilot.sample)->header.stamp)) *
                     kNsToS;
    if (std::abs(l) < kMaxLatencyS) d.latency_s = l;
  }
  if (t.wrench.sample) {
    const auto& f = (*t.wrench.sample)->wrench.force;
    d.force_N = math::Vec3(f.x, f.y, f.z);
  } else if (t.status.sample) {
    const auto& f = (*t.status.sample)->external_force_w_n;
    d.force_N = math::Vec3(f.x, f.y, f.z);  // the observer's, NaN when the controller is off
  }
  if (t.status.sample) {
    const msgs::VehicleStatus& s = **t.status.sample;
    d.loop_latency_p50_ms = s.latency_p50_ms;
    d.loop_latency_p99_ms = s.latency_p99_ms;
    d.nmpc_p99_ms = s.nmpc_solve_p99_ms;
    const std::string src(dds::str(s.odometry_source));
    if (src != "none") d.odometry_source = src;
  }
  if (t.diagnostics.sample) {
    for (const auto& st : dds::view((*t.diagnostics.sample)->status)) {
      const std::string name(dds::str(st.name)), hw(dds::str(st.hardware_id));
      std::string lower = name + " " + hw;
      std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
      if (lower.find("zr300") == std::string::npos && lower.find("vi_sensor") == std::string::npos)
        continue;
      d.vi_present = true;
      d.vi.emplace_back("message", std::string(dds::str(st.message)));
      for (const auto& kv : dds::view(st.values))
        d.vi.emplace_back(std::string(dds::str(kv.key)), std::string(dds::str(kv.value)));
    }
  }
  return d;
}

std::string f(double v, const char* fmt) {
  if (!std::isfinite(v)) return "n/a";
  char b[48];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}
std::string f3(const math::Vec3& v, const char* fmt) {
  if (!v.allFinite()) return "n/a";
  return f(v.x(), fmt) + " " + f(v.y(), fmt) + " " + f(v.z(), fmt);
}
std::string rate(const RateMeter& r, std::int64_t now) {
  if (r.total() == 0) return "n/a";
  return f(r.rate_hz(now), "%.1f") + " Hz";
}

}  // namespace

void RateMeter::add(std::int64_t t_ns) {
  times_.push_back(t_ns);
  ++total_;
  while (!times_.empty() && times_.front() < t_ns - kRateWindowNs) times_.pop_front();
}

double RateMeter::rate_hz(std::int64_t now_ns) const {
  std::size_t n = 0;
  std::int64_t first = 0;
  for (std::int64_t t : times_) {
    if (t < now_ns - kRateWindowNs) continue;
    if (n++ == 0) first = t;
  }
  if (n < 2) return 0.0;
  // Over the window (or since the first arrival when the topic started within it).
  const std::int64_t span = std::min<std::int64_t>(kRateWindowNs, now_ns - first);
  return span > 0 ? static_cast<double>(n - 1) / (static_cast<double>(span) * kNsToS) : 0.0;
}

struct FleetWatcher::Subscription {
  Subscription(const dds::Participant& p, const std::string& v)
      : status(p, dds::topic_name(v, msgs::topics::kStatus), msgs::QosProfile::kLatched),
        link(p, dds::topic_name(v, msgs::topics::kLink), msgs::QosProfile::kLatched),
        autopilot(p, dds::topic_name(v, msgs::topics::kAutopilotState),
                  msgs::QosProfile::kSensorData),
        odometry(p, dds::topic_name(v, msgs::topics::kOdometry), msgs::QosProfile::kSensorData),
        battery(p, dds::topic_name(v, msgs::topics::kBattery), msgs::QosProfile::kDefault),
        goal(p, dds::topic_name(v, msgs::topics::kGoalPose), msgs::QosProfile::kDefault),
        reference(p, dds::topic_name(v, kReferenceTopicSuffix), msgs::QosProfile::kSensorData),
        wrench(p, dds::topic_name(v, msgs::topics::kExternalWrench), msgs::QosProfile::kDefault),
        diagnostics(p, dds::topic_name(v, msgs::topics::kDiagnostics), msgs::QosProfile::kDefault) {
  }
  dds::Reader<msgs::VehicleStatus> status;
  dds::Reader<msgs::LinkHealth> link;
  dds::Reader<msgs::AutopilotState> autopilot;
  dds::Reader<msgs::Odometry> odometry;
  dds::Reader<msgs::BatteryState> battery;
  dds::Reader<msgs::PoseStamped> goal;
  dds::Reader<msgs::Odometry> reference;
  dds::Reader<msgs::WrenchStamped> wrench;
  dds::Reader<msgs::DiagnosticArray> diagnostics;
};

FleetWatcher::FleetWatcher(const dds::Participant& participant, std::string only_vehicle)
    : participant_(participant), discovery_(participant, std::move(only_vehicle)) {
  if (!discovery_.watching_domain()) {
    for (const std::string& v : discovery_.poll(0)) subscribe(v);
  }
}

FleetWatcher::~FleetWatcher() = default;

void FleetWatcher::subscribe(const std::string& vehicle) {
  if (subs_.count(vehicle)) return;
  subs_[vehicle] = std::make_unique<Subscription>(participant_, vehicle);
  views_[vehicle].vehicle = vehicle;
}

std::size_t FleetWatcher::poll(std::int64_t timeout_ns) {
  const std::int64_t slice = std::clamp<std::int64_t>(timeout_ns, 0, kPollSliceNs);
  if (discovery_.watching_domain()) {
    for (const std::string& v : discovery_.poll(slice)) subscribe(v);
  } else {
    subs_.begin()->second->autopilot.wait_for_data(slice);
  }
  std::size_t taken = 0;
  const std::int64_t now_s = steady_ns();
  const std::int64_t now_w = wall_ns();
  auto drain = [&](auto& reader, auto& latest) {
    while (auto s = reader.take()) {
      latest.sample = std::move(*s);
      latest.rate.add(now_s);
      latest.receive_wall_ns = now_w;
      ++taken;
    }
  };
  for (auto& [vehicle, sub] : subs_) {
    VehicleTelemetry& v = views_[vehicle];
    drain(sub->status, v.status);
    drain(sub->link, v.link);
    drain(sub->autopilot, v.autopilot);
    drain(sub->odometry, v.odometry);
    drain(sub->battery, v.battery);
    drain(sub->goal, v.goal);
    drain(sub->reference, v.reference);
    drain(sub->wrench, v.wrench);
    drain(sub->diagnostics, v.diagnostics);
    if (!v.have_origin && v.autopilot.sample &&
        ((*v.autopilot.sample)->presence & kPosAtt) == kPosAtt &&
        std::isfinite((*v.autopilot.sample)->latitude_rad)) {
      v.have_origin = true;
      v.lat0_rad = (*v.autopilot.sample)->latitude_rad;
      v.lon0_rad = (*v.autopilot.sample)->longitude_rad;
    }
  }
  return taken;
}

nlohmann::json to_json(const VehicleTelemetry& t, std::int64_t now_steady_ns,
                       std::int64_t now_wall_ns) {
  const Derived d = derive(t, now_wall_ns);
  nlohmann::json state = nullptr;
  if (t.status.sample) {
    const msgs::VehicleStatus& s = **t.status.sample;
    state = {{"link", link_state_name(s.link_state)},
             {"authority", authority_state_name(s.authority_state)},
             {"flight_status", flight_status_name(s.flight_status)},
             {"driver", dds::str(s.driver_state)},
             {"control_device", control_device_name(s.control_device)},
             {"mode_switch", mode_switch_name(s.mode_switch)},
             {"estimator", dds::str(s.estimator_state).empty()
                               ? nlohmann::json()
                               : nlohmann::json(dds::str(s.estimator_state))},
             {"uptime_s", static_cast<double>(s.uptime_ns) * kNsToS}};
  }
  auto age = [&](const auto& latest) -> nlohmann::json {
    if (auto l = latest.rate.last_ns()) return static_cast<double>(now_steady_ns - *l) * kNsToS;
    return nullptr;
  };
  auto rate_or_null = [&](const RateMeter& r) -> nlohmann::json {
    if (r.total() == 0) return nullptr;
    return r.rate_hz(now_steady_ns);
  };
  nlohmann::json link = nullptr;
  if (t.link.sample) {
    const msgs::LinkHealth& l = **t.link.sample;
    link = {{"broadcast_rate_hz", num(l.broadcast_rate_hz)},
            {"setpoint_rate_hz", num(l.setpoint_rate_hz)},
            {"frames_ok", l.frames_ok},
            {"crc_errors", l.crc16_errors + l.crc32_errors},
            {"sequence_gaps", l.sequence_gaps},
            {"retransmissions", l.retransmissions},
            {"ack_timeouts", l.ack_timeouts},
            {"last_frame_age_s",
             l.last_frame_age_ns < 0
                 ? nlohmann::json()
                 : nlohmann::json(static_cast<double>(l.last_frame_age_ns) * kNsToS)}};
  }
  nlohmann::json vi = nullptr;
  if (d.vi_present) {
    vi = nlohmann::json::object();
    for (const auto& [k, v] : d.vi) vi[k] = v;
  }
  const msgs::VehicleStatus* s = t.status.sample ? t.status.sample->get() : nullptr;
  return {
      {"vehicle", t.vehicle},
      {"state", state},
      {"position_source", d.source.empty() ? nlohmann::json() : nlohmann::json(d.source)},
      {"position_m", vec(d.p.x(), d.p.y(), d.p.z())},
      {"velocity_mps", vec(d.v.x(), d.v.y(), d.v.z())},
      {"attitude_deg", vec(d.rpy_deg.x(), d.rpy_deg.y(), d.rpy_deg.z())},
      {"position_sigma_m", vec(d.sigma_p.x(), d.sigma_p.y(), d.sigma_p.z())},
      {"setpoint_m", vec(d.setpoint.x(), d.setpoint.y(), d.setpoint.z())},
      {"setpoint_source",
       d.setpoint_source.empty() ? nlohmann::json() : nlohmann::json(d.setpoint_source)},
      {"setpoint_error_m", num(d.setpoint_error_m)},
      {"battery_pct", num(d.battery_pct)},
      {"battery_v", num(d.battery_v)},
      {"controller", s && !dds::str(s->controller_state).empty()
                         ? nlohmann::json(dds::str(s->controller_state))
                         : nlohmann::json()},
      {"failsafe", s ? nlohmann::json{{"state", dds::str(s->failsafe_state)},
                                      {"reason", dds::str(s->failsafe_reason)},
                                      {"prearm", dds::str(s->prearm)},
                                      {"last_error", dds::str(s->last_error)},
                                      {"link_lost",
                                       s->link_state ==
                                           kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_LOST}}
                     : nlohmann::json()},
      {"disturbance_force_N", vec(d.force_N.x(), d.force_N.y(), d.force_N.z())},
      {"latency_s", num(d.latency_s)},
      {"odometry_source",
       d.odometry_source.empty() ? nlohmann::json() : nlohmann::json(d.odometry_source)},
      {"control_latency_ms",
       {{"p50", num(d.loop_latency_p50_ms)}, {"p99", num(d.loop_latency_p99_ms)}}},
      {"nmpc_solve_p99_ms", num(d.nmpc_p99_ms)},
      {"rates_hz",
       {{"autopilot_state", rate_or_null(t.autopilot.rate)},
        {"odometry", rate_or_null(t.odometry.rate)},
        {"status", rate_or_null(t.status.rate)},
        {"reference", rate_or_null(t.reference.rate)},
        {"broadcast", s ? num(s->broadcast_rate_hz) : nlohmann::json()},
        {"setpoints", s ? num(s->setpoint_rate_hz) : nlohmann::json()}}},
      {"link", link},
      {"vi_sensor", vi},
      {"age_s",
       {{"status", age(t.status)},
        {"autopilot_state", age(t.autopilot)},
        {"odometry", age(t.odometry)}}},
  };
}

std::string format_dashboard(const std::map<std::string, VehicleTelemetry>& vehicles,
                             std::int64_t now_steady_ns, std::int64_t now_wall_ns, bool ansi,
                             const std::string& title) {
  const std::string eol = ansi ? "\033[K\n" : "\n";
  const std::string bold = ansi ? "\033[1m" : "", reset = ansi ? "\033[0m" : "";
  auto colour = [&](const std::string& text, bool good, bool bad) {
    if (!ansi) return text;
    return std::string(good ? "\033[32m" : bad ? "\033[31m" : "\033[33m") + text + reset;
  };
  std::string out = bold + title + reset + eol;
  if (vehicles.empty()) out += "  no vehicle seen yet" + eol;
  for (const auto& [name, t] : vehicles) {
    const Derived d = derive(t, now_wall_ns);
    const msgs::VehicleStatus* s = t.status.sample ? t.status.sample->get() : nullptr;
    out += eol;
    if (s) {
      const bool up = s->link_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP;
      const bool lost = s->link_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_LOST;
      const bool auth =
          s->authority_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED;
      out += bold + name + reset + "  link " + colour(link_state_name(s->link_state), up, lost) +
             "  authority " + colour(authority_state_name(s->authority_state), auth, false) +
             "  flight " + flight_status_name(s->flight_status) + "  driver " +
             std::string(dds::str(s->driver_state)) + eol;
    } else {
      out += bold + name + reset + "  status n/a" + eol;
    }
    out += "  position  " + f3(d.p, "%8.2f") + " m   (" +
           (d.source.empty() ? std::string("n/a") : d.source) +
           (d.source == "odometry" && !d.odometry_source.empty() ? ": " + d.odometry_source : "") +
           ")" + (d.sigma_p.allFinite() ? "  sigma " + f3(d.sigma_p, "%.3f") + " m" : "") + eol;
    out += "  velocity  " + f3(d.v, "%8.2f") + " m/s" + eol;
    out += "  attitude  " + f3(d.rpy_deg, "%8.1f") + " deg (roll pitch yaw)" + eol;
    out += "  setpoint  " + f3(d.setpoint, "%8.2f") +
           (d.setpoint_source.empty() ? "" : " m (" + d.setpoint_source + ")") + "   error " +
           f(d.setpoint_error_m, "%.2f m") + eol;
    out += "  battery   " + f(d.battery_pct, "%.0f %%") +
           (std::isfinite(d.battery_v) ? "  " + f(d.battery_v, "%.2f V") : "") + "   controller " +
           (s && !dds::str(s->controller_state).empty() ? std::string(dds::str(s->controller_state))
                                                        : "n/a") +
           "   estimator " +
           (s && !dds::str(s->estimator_state).empty() ? std::string(dds::str(s->estimator_state))
                                                       : "n/a") +
           eol;
    const std::string failsafe = s ? std::string(dds::str(s->failsafe_state)) : "";
    if (s && !failsafe.empty() && (failsafe != "none" || !dds::str(s->failsafe_reason).empty())) {
      out += "  failsafe  " + colour(failsafe + ": " + std::string(dds::str(s->failsafe_reason)), false, true) + eol;
    }
    if (s && !dds::str(s->prearm).empty()) out += "  pre-arm   " + colour(std::string(dds::str(s->prearm)), false, false) + eol;
    out += "  link err  " +
           (s ? (dds::str(s->last_error).empty()
                     ? colour("none", true, false)
                     : colour("last error: " + std::string(dds::str(s->last_error)), false, true))
              : std::string("n/a")) +
           "   disturbance " + f3(d.force_N, "%.1f") + (d.force_N.allFinite() ? " N" : "") + eol;
    out += "  loops     autopilot/state " + rate(t.autopilot.rate, now_steady_ns) + "  odometry " +
           rate(t.odometry.rate, now_steady_ns) + "  status " + rate(t.status.rate, now_steady_ns) +
           "  N1 broadcast " + (s ? f(s->broadcast_rate_hz, "%.1f Hz") : "n/a") + "  setpoints " +
           (s ? f(s->setpoint_rate_hz, "%.1f Hz") : "n/a") + "  latency " +
           f(d.latency_s * 1e3, "%.1f ms") + eol;
    out += "  control   odometry->setpoint latency p50 " + f(d.loop_latency_p50_ms, "%.1f ms") +
           " p99 " + f(d.loop_latency_p99_ms, "%.1f ms") + "   NMPC solve p99 " +
           f(d.nmpc_p99_ms, "%.2f ms") + eol;
    if (s && s->image_latency_samples > 0) {  // kestreld --odometry vio
      out += "  estimate  image->setpoint latency p50 " + f(s->image_latency_p50_ms, "%.1f ms") +
             " p99 " + f(s->image_latency_p99_ms, "%.1f ms") + " (daemon's share p99 " +
             f(s->image_arrival_latency_p99_ms, "%.1f ms") + ")   estimator " +
             std::string(dds::str(s->estimator_state)) + eol;
    }
    if (t.link.sample) {
      const msgs::LinkHealth& l = **t.link.sample;
      char b[256];
      std::snprintf(
          b, sizeof b,
          "  link      frames %llu  CRC errors %llu  gaps %llu  retransmissions %llu  "
          "ack timeouts %llu  last frame %s",
          static_cast<unsigned long long>(l.frames_ok),
          static_cast<unsigned long long>(l.crc16_errors + l.crc32_errors),
          static_cast<unsigned long long>(l.sequence_gaps),
          static_cast<unsigned long long>(l.retransmissions),
          static_cast<unsigned long long>(l.ack_timeouts),
          l.last_frame_age_ns < 0
              ? "n/a"
              : f(static_cast<double>(l.last_frame_age_ns) * 1e-6, "%.0f ms ago").c_str());
      out += b + eol;
    } else {
      out += "  link      n/a" + eol;
    }
    std::string vi = "  VI sensor ";
    if (!d.vi_present) {
      vi += "n/a";
    } else {
      for (const auto& [k, v] : d.vi) vi += k + " " + v + "  ";
    }
    out += vi + eol;
  }
  return out;
}

}  // namespace kestrel::gcs
