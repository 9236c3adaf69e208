#include "gcs/client/status.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/dds/names.h"
#include "common/msgs/topics.h"
#include "gcs/client/names.h"

namespace kestrel::gcs {
namespace {
constexpr std::int64_t kPollSliceNs = 20'000'000;

nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

struct StatusMonitor::Subscription {
  Subscription(const dds::Participant& p, const std::string& vehicle)
      : status(p, dds::topic_name(vehicle, msgs::topics::kStatus), msgs::QosProfile::kLatched),
        link(p, dds::topic_name(vehicle, msgs::topics::kLink), msgs::QosProfile::kLatched),
        estimator(p, dds::topic_name(vehicle, msgs::topics::kEstimatorHealth),
                  msgs::QosProfile::kLatched) {}
  dds::Reader<msgs::VehicleStatus> status;
  dds::Reader<msgs::LinkHealth> link;
  dds::Reader<msgs::EstimatorHealth> estimator;
};

StatusMonitor::StatusMonitor(const dds::Participant& participant, std::string only_vehicle)
    : participant_(participant), discovery_(participant, std::move(only_vehicle)) {
  if (!discovery_.watching_domain()) {
    for (const std::string& v : discovery_.poll(0)) subscribe(v);
  }
}

StatusMonitor::~StatusMonitor() = default;

void StatusMonitor::subscribe(const std::string& vehicle) {
  if (subs_.count(vehicle)) return;
  subs_[vehicle] = std::make_unique<Subscription>(participant_, vehicle);
  views_[vehicle].vehicle = vehicle;
}

std::vector<std::string> StatusMonitor::poll(std::int64_t timeout_ns) {
  const std::int64_t slice = std::clamp<std::int64_t>(timeout_ns, 0, kPollSliceNs);
  if (discovery_.watching_domain()) {
    for (const std::string& v : discovery_.poll(slice)) subscribe(v);
  } else {
    // Nothing to discover: wait on the named vehicle's status reader.
    subs_.begin()->second->status.wait_for_data(slice);
  }
  std::vector<std::string> changed;
  for (auto& [vehicle, sub] : subs_) {
    VehicleView& view = views_[vehicle];
    bool any = false;
    while (auto s = sub->status.take()) {
      view.status = std::move(*s);
      ++view.status_count;
      any = true;
    }
    while (auto l = sub->link.take()) {
      view.link = std::move(*l);
      ++view.link_count;
      any = true;
    }
    while (auto e = sub->estimator.take()) view.estimator = std::move(*e);
    if (any) changed.push_back(vehicle);
  }
  return changed;
}

bool StatusMonitor::complete() const {
  if (views_.empty()) return false;
  for (const auto& [vehicle, view] : views_) {
    if (!view.status) return false;
    if (!view.link && subs_.at(vehicle)->link.matched_writers() > 0) return false;
  }
  return true;
}

nlohmann::json to_json(const msgs::VehicleStatus& s) {
  return nlohmann::json{
      {"vehicle", dds::str(s.vehicle)},
      {"stamp_ns", dds::from_ros_time(s.header.stamp)},
      {"link_state", link_state_name(s.link_state)},
      {"authority", authority_state_name(s.authority_state)},
      {"driver_state", dds::str(s.driver_state)},
      {"flight_status", flight_status_name(s.flight_status)},
      {"flight_status_code", s.flight_status},
      {"battery_pct", number_or_null(s.battery_pct)},
      {"control_device", control_device_name(s.control_device)},
      {"control_mode", s.control_mode},
      {"mode_switch", mode_switch_name(s.mode_switch)},
      {"broadcast_rate_hz", number_or_null(s.broadcast_rate_hz)},
      {"setpoint_rate_hz", number_or_null(s.setpoint_rate_hz)},
      {"estimator_state", dds::str(s.estimator_state)},
      {"controller_state", dds::str(s.controller_state)},
      {"firmware_version", dds::str(s.firmware_version)},
      {"last_error", dds::str(s.last_error)},
      {"uptime_s", static_cast<double>(s.uptime_ns) * 1e-9},
      {"odometry_source", dds::str(s.odometry_source)},
      {"odometry_age_s", s.odometry_age_ns < 0
                             ? nlohmann::json(nullptr)
                             : nlohmann::json(static_cast<double>(s.odometry_age_ns) * 1e-9)},
      {"position_w_m", std::isfinite(s.position_w_m.x)
                           ? nlohmann::json{s.position_w_m.x, s.position_w_m.y, s.position_w_m.z}
                           : nlohmann::json(nullptr)},
      {"external_force_w_n",
       std::isfinite(s.external_force_w_n.x)
           ? nlohmann::json{s.external_force_w_n.x, s.external_force_w_n.y, s.external_force_w_n.z}
           : nlohmann::json(nullptr)},
      {"latency_p50_ms", number_or_null(s.latency_p50_ms)},
      {"latency_p99_ms", number_or_null(s.latency_p99_ms)},
      {"latency_samples", s.latency_samples},
      {"nmpc_solve_p99_ms", number_or_null(s.nmpc_solve_p99_ms)},
      {"image_latency_p50_ms", number_or_null(s.image_latency_p50_ms)},
      {"image_latency_p99_ms", number_or_null(s.image_latency_p99_ms)},
      {"image_latency_samples", s.image_latency_samples},
      {"image_arrival_latency_p50_ms", number_or_null(s.image_arrival_latency_p50_ms)},
      {"image_arrival_latency_p99_ms", number_or_null(s.image_arrival_latency_p99_ms)},
      {"failsafe", dds::str(s.failsafe_state)},
      {"failsafe_reason", dds::str(s.failsafe_reason)},
      {"prearm", dds::str(s.prearm)},
  };
}

nlohmann::json to_json(const msgs::LinkHealth& l) {
  return nlohmann::json{
      {"port", dds::str(l.port)},
      {"broadcast_rate_hz", number_or_null(l.broadcast_rate_hz)},
      {"setpoint_rate_hz", number_or_null(l.setpoint_rate_hz)},
      {"frames_ok", l.frames_ok},
      {"frames_sent", l.frames_sent},
      {"crc16_errors", l.crc16_errors},
      {"crc32_errors", l.crc32_errors},
      {"bytes_discarded", l.bytes_discarded},
      {"sequence_gaps", l.sequence_gaps},
      {"retransmissions", l.retransmissions},
      {"ack_timeouts", l.ack_timeouts},
      {"last_frame_age_s", l.last_frame_age_ns < 0
                               ? nlohmann::json(nullptr)
                               : nlohmann::json(static_cast<double>(l.last_frame_age_ns) * 1e-9)},
  };
}

nlohmann::json to_json(const VehicleView& view) {
  nlohmann::json j =
      view.status ? to_json(**view.status) : nlohmann::json{{"vehicle", view.vehicle}};
  j["vehicle"] = view.vehicle;  // the topic's namespace is authoritative
  j["link"] = view.link ? to_json(**view.link) : nlohmann::json(nullptr);
  if (view.estimator) {
    const msgs::EstimatorHealth& e = **view.estimator;
    j["estimator"] = {{"state", dds::str(e.state)},
                      {"tracked_features", e.tracked_features},
                      {"active_features", e.active_features},
                      {"frame_cpu_p50_ms", number_or_null(e.frame_cpu_p50_ms)},
                      {"frame_cpu_p99_ms", number_or_null(e.frame_cpu_p99_ms)},
                      {"recent_nis", number_or_null(e.recent_nis)},
                      {"gated_features", e.gated_features},
                      {"vio_mean_gate_nis", number_or_null(e.vio_mean_gate_nis)},
                      {"vio_max_gate_nis", number_or_null(e.vio_max_gate_nis)},
                      {"poses_applied", e.poses_applied},
                      {"poses_rejected", e.poses_rejected},
                      {"truth_position_error_m", number_or_null(e.truth_position_error_m)},
                      {"truth_position_rms_m", number_or_null(e.truth_position_rms_m)},
                      {"truth_yaw_error_deg", number_or_null(e.truth_yaw_error_deg)}};
  }
  return j;
}

std::string format_table(const std::map<std::string, VehicleView>& views) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line,
                "%-12s %-10s %-10s %-24s %-16s %6s %-8s %-4s %8s %8s %-12s %-14s %9s\n", "VEHICLE",
                "LINK", "AUTHORITY", "DRIVER", "FLIGHT", "BATT%", "CONTROL", "MODE", "BCAST_HZ",
                "SETPT_HZ", "ESTIMATOR", "CONTROLLER", "UPTIME_S");
  out += line;
  for (const auto& [name, view] : views) {
    if (!view.status) {
      std::snprintf(line, sizeof line, "%-12s (no status received)\n", name.c_str());
      out += line;
      continue;
    }
    const msgs::VehicleStatus& s = **view.status;
    char batt[16];
    if (std::isfinite(s.battery_pct)) {
      std::snprintf(batt, sizeof batt, "%.0f", static_cast<double>(s.battery_pct));
    } else {
      std::snprintf(batt, sizeof batt, "-");
    }
    std::snprintf(
        line, sizeof line,
        "%-12s %-10s %-10s %-24s %-16s %6s %-8s %-4s %8.1f %8.1f %-12s %-14s %9.1f\n", name.c_str(),
        link_state_name(s.link_state).c_str(), authority_state_name(s.authority_state).c_str(),
        std::string(dds::str(s.driver_state)).c_str(), flight_status_name(s.flight_status).c_str(),
        batt, control_device_name(s.control_device).c_str(),
        mode_switch_name(s.mode_switch).c_str(), static_cast<double>(s.broadcast_rate_hz),
        static_cast<double>(s.setpoint_rate_hz), std::string(dds::str(s.estimator_state)).c_str(),
        std::string(dds::str(s.controller_state)).c_str(), static_cast<double>(s.uptime_ns) * 1e-9);
    out += line;
    if (view.link) {
      const msgs::LinkHealth& l = **view.link;
      char age[32];
      if (l.last_frame_age_ns >= 0) {
        std::snprintf(age, sizeof age, "%.0f ms", static_cast<double>(l.last_frame_age_ns) * 1e-6);
      } else {
        std::snprintf(age, sizeof age, "never");
      }
      std::snprintf(
          line, sizeof line,
          "  link %s: frames ok %llu, sent %llu, crc16 err %llu, crc32 err %llu, discarded %llu B, "
          "gaps %llu, retx %llu, ack timeouts %llu, last frame %s\n",
          std::string(dds::str(l.port)).c_str(), static_cast<unsigned long long>(l.frames_ok),
          static_cast<unsigned long long>(l.frames_sent),
          static_cast<unsigned long long>(l.crc16_errors),
          static_cast<unsigned long long>(l.crc32_errors),
          static_cast<unsigned long long>(l.bytes_discarded),
          static_cast<unsigned long long>(l.sequence_gaps),
          static_cast<unsigned long long>(l.retransmissions),
          static_cast<unsigned long long>(l.ack_timeouts), age);
      out += line;
    }
    const std::string failsafe(dds::str(s.failsafe_state));
    if ((!failsafe.empty() && failsafe != "none") || !dds::str(s.failsafe_reason).empty()) {
      std::snprintf(line, sizeof line, "  FAILSAFE %s: %s\n", failsafe.c_str(),
                    std::string(dds::str(s.failsafe_reason)).c_str());
      out += line;
    }
    if (!dds::str(s.prearm).empty()) {
      std::snprintf(line, sizeof line, "  pre-arm: %s\n", std::string(dds::str(s.prearm)).c_str());
      out += line;
    }
    const std::string odometry(dds::str(s.odometry_source));
    if (!odometry.empty() && odometry != "none") {
      const bool truth = odometry == "sim_ground_truth";
      std::snprintf(line, sizeof line, "  odometry %s%s, age %.0f ms", odometry.c_str(),
                    truth ? " (SIMULATOR GROUND TRUTH, not an estimate)" : "",
                    static_cast<double>(s.odometry_age_ns) * 1e-6);
      out += line;
      if (std::isfinite(s.position_w_m.x)) {
        std::snprintf(line, sizeof line, ", position (%.3f, %.3f, %.3f) m", s.position_w_m.x,
                      s.position_w_m.y, s.position_w_m.z);
        out += line;
      }
      out += "\n";
      if (s.latency_samples > 0) {
        std::snprintf(line, sizeof line,
                      "  control latency (odometry -> setpoint frame written) p50 %.2f ms, p99 "
                      "%.2f ms over %u; nmpc solve p99 %.3f ms\n",
                      static_cast<double>(s.latency_p50_ms), static_cast<double>(s.latency_p99_ms),
                      s.latency_samples, static_cast<double>(s.nmpc_solve_p99_ms));
        out += line;
      }
      if (s.image_latency_samples > 0) {
        std::snprintf(line, sizeof line,
                      "  end-to-end latency (image exposure -> setpoint frame written) p50 %.2f ms, "
                      "p99 %.2f ms over %u frames; the daemon's share (frame read -> setpoint) p50 "
                      "%.2f ms, p99 %.2f ms\n",
                      static_cast<double>(s.image_latency_p50_ms),
                      static_cast<double>(s.image_latency_p99_ms), s.image_latency_samples,
                      static_cast<double>(s.image_arrival_latency_p50_ms),
                      static_cast<double>(s.image_arrival_latency_p99_ms));
        out += line;
      }
      if (view.estimator) {
        const msgs::EstimatorHealth& e = **view.estimator;
        std::snprintf(line, sizeof line,
                      "  estimator %s: %u/%u features tracked, VIO %.2f ms CPU per frame (p99 %.2f), "
                      "gate NIS mean %.2f max %.2f over %u, fusion NIS %.1f, poses %llu applied %llu "
                      "rejected\n",
                      std::string(dds::str(e.state)).c_str(), e.tracked_features, e.active_features,
                      static_cast<double>(e.frame_cpu_p50_ms), static_cast<double>(e.frame_cpu_p99_ms),
                      static_cast<double>(e.vio_mean_gate_nis), static_cast<double>(e.vio_max_gate_nis),
                      e.gated_features, static_cast<double>(e.recent_nis),
                      static_cast<unsigned long long>(e.poses_applied),
                      static_cast<unsigned long long>(e.poses_rejected));
        out += line;
        if (std::isfinite(e.truth_position_error_m)) {
          std::snprintf(line, sizeof line,
                        "  estimate vs SIMULATOR GROUND TRUTH: position %.3f m (RMS %.3f m over ~10 s), "
                        "yaw %.2f deg\n",
                        static_cast<double>(e.truth_position_error_m),
                        static_cast<double>(e.truth_position_rms_m),
                        static_cast<double>(e.truth_yaw_error_deg));
          out += line;
        }
      }
      if (std::isfinite(s.external_force_w_n.x)) {
        std::snprintf(line, sizeof line, "  external force (observer) (%.2f, %.2f, %.2f) N\n",
                      s.external_force_w_n.x, s.external_force_w_n.y, s.external_force_w_n.z);
        out += line;
      }
    }
    if (!dds::str(s.last_error).empty()) {
      out += "  last error: " + std::string(dds::str(s.last_error)) + "\n";
    }
  }
  return out;
}

}  // namespace kestrel::gcs
