#include "gcs/client/demo.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <memory>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "gcs/client/command.h"
#include "gcs/client/exit_codes.h"
#include "gcs/client/interrupt.h"
#include "gcs/client/names.h"

namespace kestrel::gcs {
namespace {

constexpr std::int64_t kSliceNs = 20'000'000;

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

bool on_ground(std::uint8_t flight_status) {
  return flight_status == kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_STANDBY ||
         flight_status ==
             kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_FINISHED_LANDING;
}

class Demo {
 public:
  Demo(const DemoOptions& o, std::FILE* progress) : o_(o), progress_(progress) {}

  DemoReport run() {
    t0_ = steady_s();
    try {
      if (!o_.attach) {
        say("starting kestrel-sim and kestreld (vehicle %s)", o_.sim.vehicle.c_str());
        runner_ = std::make_unique<SimRunner>(o_.sim);
        report_.run_dir = runner_->run_dir();
        runner_->start();
      }
      participant_ = std::make_unique<dds::Participant>();
      const std::string& v = o_.sim.vehicle;
      status_ = std::make_unique<dds::Reader<msgs::VehicleStatus>>(
          *participant_, dds::topic_name(v, msgs::topics::kStatus), msgs::QosProfile::kLatched);
      state_ = std::make_unique<dds::Reader<msgs::AutopilotState>>(
          *participant_, dds::topic_name(v, msgs::topics::kAutopilotState),
          msgs::QosProfile::kSensorData);
      commands_ = std::make_unique<CommandClient>(*participant_, v);

      if (step_ready() && step_takeoff() && step_hold() && step_land()) report_.ok = true;
    } catch (const std::exception& e) {
      fail(report_.failed_step.empty() ? "start" : report_.failed_step, e.what(), kExitChildFailed);
    }
    if (runner_) {
      for (const std::string& note : runner_->stop()) {
        say("stop: %s", note.c_str());
        if (report_.ok) fail("stop", note, kExitChildFailed);
      }
    }
    report_.total_s = steady_s() - t0_;
    if (flying_samples_ > 0 && flying_end_s_ > flying_start_s_) {
      report_.broadcast_rate_hz =
          static_cast<double>(flying_samples_) / (flying_end_s_ - flying_start_s_);
    }
    report_.exit_code = report_.ok ? kExitOk : report_.exit_code;
    return report_;
  }

 private:
  void say(const char* fmt, ...) __attribute__((format(printf, 2, 3))) {
    if (progress_ == nullptr) return;
    std::fprintf(progress_, "[%6.2f s] ", steady_s() - t0_);
    va_list args;
    va_start(args, fmt);
    std::vfprintf(progress_, fmt, args);
    va_end(args);
    std::fputc('\n', progress_);
    std::fflush(progress_);
  }

  bool fail(const std::string& step, const std::string& why, int code) {
    if (report_.failure.empty()) {
      report_.failed_step = step;
      report_.failure = why;
      report_.exit_code = code;
    }
    report_.ok = false;
    return false;
  }

  // Drains the telemetry readers; false (with the failure recorded) if a child died or Ctrl-C.
  bool pump(const std::string& step) {
    while (auto s = status_->take()) status_last_ = std::move(*s);
    state_->take_each([&](const msgs::AutopilotState& a, const dds_sample_info_t&) {
      ++report_.autopilot_samples;
      height_m_ = a.height_m;
      flight_status_ = a.flight_status;
      have_state_ = true;
      if (counting_) {
        ++flying_samples_;
        flying_end_s_ = steady_s();
        report_.max_height_m = std::max(report_.max_height_m, static_cast<double>(a.height_m));
      }
    });
    if (status_last_) report_.reported_broadcast_rate_hz = (*status_last_)->broadcast_rate_hz;
    if (interrupted()) return fail(step, "interrupted", kExitInterrupted);
    if (runner_) {
      if (auto died = runner_->check()) return fail(step, *died, kExitChildFailed);
    }
    return true;
  }

  // Waits until pred() holds; fails the step with `what` on timeout.
  template <class Pred>
  bool wait_until(const std::string& step, double timeout_s, const std::string& what, Pred pred) {
    const double deadline = steady_s() + timeout_s;
    for (;;) {
      if (!pump(step)) return false;
      if (pred()) return true;
      if (steady_s() > deadline)
        return fail(step, "timeout after " + std::to_string(timeout_s) + " s: " + what,
                    kExitTimeout);
      state_->wait_for_data(kSliceNs);
    }
  }

  bool command(const std::string& step, std::uint8_t kind, double height_m = NAN) {
    CommandRequest req;
    req.kind = kind;
    req.target_height_m = height_m;
    const CommandResult r = commands_->run(req, /*until_done=*/false,
                                           static_cast<std::int64_t>(o_.ack_timeout_s * 1e9));
    say("%s: %s%s%s", command_kind_name(kind).c_str(), to_string(r.outcome),
        r.reason.empty() ? "" : ": ", r.reason.c_str());
    if (r.outcome == CommandOutcome::kAccepted || r.outcome == CommandOutcome::kDone) return true;
    return fail(step,
                command_kind_name(kind) + " " + to_string(r.outcome) +
                    (r.reason.empty() ? "" : ": " + r.reason),
                exit_code(r.outcome));
  }

  bool step_ready() {
    say("waiting for link up and control authority");
    const bool ok = wait_until(
        "ready", o_.ready_timeout_s, "vehicle status with link up and authority obtained", [&] {
          return status_last_ &&
                 (*status_last_)->link_state ==
                     kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP &&
                 (*status_last_)->authority_state ==
                     kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED;
        });
    if (!ok && status_last_) {
      report_.failure +=
          " (last status: link " + link_state_name((*status_last_)->link_state) + ", authority " +
          authority_state_name((*status_last_)->authority_state) + ", driver " +
          std::string(dds::str((*status_last_)->driver_state)) +
          (dds::str((*status_last_)->last_error).empty()
               ? std::string()
               : ", last error: " + std::string(dds::str((*status_last_)->last_error))) +
          ")";
    }
    if (!ok) return false;
    report_.ready_s = steady_s() - t0_;
    say("ready: link up, authority obtained, broadcast %.1f Hz",
        static_cast<double>((*status_last_)->broadcast_rate_hz));
    return true;
  }

  bool step_takeoff() {
    const double start = steady_s();
    counting_ = true;
    flying_start_s_ = start;
    if (!command("takeoff", kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF,
                 o_.takeoff_height_m))
      return false;
    if (!wait_until(
            "takeoff", o_.step_timeout_s,
            "in the air above " + std::to_string(o_.airborne_height_m) + " m", [&] {
              return have_state_ &&
                     flight_status_ ==
                         kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR &&
                     height_m_ > o_.airborne_height_m;
            })) {
      report_.failure += " (flight status " + flight_status_name(flight_status_) + ", height " +
                         std::to_string(height_m_) + " m)";
      return false;
    }
    report_.takeoff_s = steady_s() - start;
    say("airborne: height %.2f m after %.1f s", height_m_, report_.takeoff_s);
    return true;
  }

  bool step_hold() {
    const double start = steady_s();
    if (!command("hold", kestrel_msgs_msg_dds__Command_Constants_KIND_HOLD)) return false;
    const double until = start + o_.hold_s;
    if (!wait_until("hold", o_.hold_s + 1.0, "hold", [&] { return steady_s() >= until; }))
      return false;
    if (flight_status_ != kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR) {
      return fail(
          "hold",
          "left the air while holding (flight status " + flight_status_name(flight_status_) + ")",
          kExitFailure);
    }
    report_.hold_s = steady_s() - start;
    say("held %.1f s at %.2f m", report_.hold_s, height_m_);
    return true;
  }

  bool step_land() {
    const double start = steady_s();
    if (!command("land", kestrel_msgs_msg_dds__Command_Constants_KIND_LAND)) return false;
    if (!wait_until("land", o_.step_timeout_s, "on the ground", [&] {
          return have_state_ && on_ground(flight_status_) && height_m_ < o_.landed_height_m;
        })) {
      return false;
    }
    report_.landing_s = steady_s() - start;
    counting_ = false;
    say("landed after %.1f s", report_.landing_s);
    return true;
  }

  const DemoOptions& o_;
  std::FILE* progress_;
  DemoReport report_;
  double t0_ = 0;
  std::unique_ptr<SimRunner> runner_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msgs::VehicleStatus>> status_;
  std::unique_ptr<dds::Reader<msgs::AutopilotState>> state_;
  std::unique_ptr<CommandClient> commands_;
  std::optional<dds::Sample<msgs::VehicleStatus>> status_last_;
  double height_m_ = 0;
  std::uint8_t flight_status_ = 0;
  bool have_state_ = false;
  bool counting_ = false;
  std::uint64_t flying_samples_ = 0;
  double flying_start_s_ = 0, flying_end_s_ = 0;
};

}  // namespace

std::optional<std::string> DemoOptions::validate() const {
  if (auto e = sim.validate()) return e;
  if (!(takeoff_height_m > airborne_height_m))
    return "take-off height must be above the airborne threshold";
  if (!(airborne_height_m > landed_height_m))
    return "airborne threshold must be above the landed threshold";
  if (!(hold_s >= 0)) return "hold time must be >= 0 s";
  if (!(ready_timeout_s > 0 && step_timeout_s > 0 && ack_timeout_s > 0))
    return "timeouts must be > 0 s";
  return std::nullopt;
}

DemoReport run_demo(const DemoOptions& options, std::FILE* progress) {
  return Demo(options, progress).run();
}

nlohmann::json to_json(const DemoReport& r) {
  return nlohmann::json{{"ok", r.ok},
                        {"failed_step", r.failed_step},
                        {"failure", r.failure},
                        {"exit_code", r.exit_code},
                        {"ready_s", num(r.ready_s)},
                        {"takeoff_s", num(r.takeoff_s)},
                        {"hold_s", num(r.hold_s)},
                        {"landing_s", num(r.landing_s)},
                        {"total_s", num(r.total_s)},
                        {"max_height_m", r.max_height_m},
                        {"broadcast_rate_hz", num(r.broadcast_rate_hz)},
                        {"reported_broadcast_rate_hz", num(r.reported_broadcast_rate_hz)},
                        {"autopilot_samples", r.autopilot_samples},
                        {"run_dir", r.run_dir}};
}

std::string format_report(const DemoReport& r) {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "demo %s%s%s\n"
      "  ready after      %6.2f s\n"
      "  take-off         %6.2f s\n"
      "  hold             %6.2f s\n"
      "  landing          %6.2f s\n"
      "  total            %6.2f s\n"
      "  max height       %6.2f m\n"
      "  broadcast rate   %6.1f Hz seen here, %.1f Hz reported by kestreld (%llu samples)\n",
      r.ok ? "ok" : "FAILED", r.ok ? "" : (" at " + r.failed_step + ": ").c_str(),
      r.ok ? "" : r.failure.c_str(), r.ready_s, r.takeoff_s, r.hold_s, r.landing_s, r.total_s,
      r.max_height_m, r.broadcast_rate_hz, r.reported_broadcast_rate_hz,
      static_cast<unsigned long long>(r.autopilot_samples));
  return buf;
}

}  // namespace kestrel::gcs
