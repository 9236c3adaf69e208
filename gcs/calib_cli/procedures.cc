#include "gcs/calib_cli/procedures.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/dds/participant.h"
#include "common/dds/sample.h"
#include "common/msgs/types.h"
#include "gcs/client/command.h"
#include "gcs/client/exit_codes.h"
#include "gcs/client/interrupt.h"
#include "gcs/client/names.h"
#include "gcs/client/sim_control.h"
#include "gcs/client/status.h"

namespace kestrel::gcs {
namespace {

constexpr std::uint8_t kKindCalibration = kestrel_msgs_msg_dds__CalibrationCommand_Constants_KIND_CALIBRATION;
constexpr std::uint8_t kKindHold = kestrel_msgs_msg_dds__Command_Constants_KIND_HOLD;
constexpr double kOpHover = kestrel_msgs_msg_dds__CalibrationCommand_Constants_OP_HOVER_STATS;
constexpr double kOpDoublet = kestrel_msgs_msg_dds__CalibrationCommand_Constants_OP_DOUBLET;
constexpr double kOpExcite = kestrel_msgs_msg_dds__CalibrationCommand_Constants_OP_EXCITE;
constexpr double kOpSet = kestrel_msgs_msg_dds__CalibrationCommand_Constants_OP_SET;
constexpr double kOpRevert = kestrel_msgs_msg_dds__CalibrationCommand_Constants_OP_REVERT;
constexpr double kOpWrite = kestrel_msgs_msg_dds__CalibrationCommand_Constants_OP_WRITE;
constexpr std::int64_t kNsPerS = 1'000'000'000;

// A procedure's thread of text (or JSON), its questions and its link to the vehicle.
class Session {
 public:
  Session(const ProcedureArgs& a, const std::string& name, std::istream& in, std::ostream& out,
          std::ostream& err)
      : a_(a), in_(in), out_(out), err_(err), client_(participant_, a.vehicle),
        monitor_(participant_, a.vehicle) {
    result_["procedure"] = name;
    result_["vehicle"] = a.vehicle;
    install_interrupt_handlers();
  }

  void say(const std::string& text) {
    if (!a_.json) out_ << text << "\n" << std::flush;
  }
  void step(int n, const std::string& title) {
    if (!a_.json) out_ << "\n[" << n << "] " << title << "\n" << std::flush;
    result_["steps"].push_back(title);
  }
  bool confirm(const std::string& question) {
    if (a_.yes) {
      say(question + " yes (--yes)");
      return true;
    }
    if (a_.json) return false;
    out_ << question << " [y/N] " << std::flush;
    std::string line;
    if (!std::getline(in_, line)) return false;
    return line == "y" || line == "Y" || line == "yes";
  }
  nlohmann::json& result() { return result_; }

  struct StatusView {
    int flight_status = 0;
    double battery_pct = NAN;
    std::string odometry_source, controller_state;
    std::int64_t odometry_age_ns = -1;
    std::uint8_t mode_switch = 0;  // VehicleStatus MODE_SWITCH_*
  };
  // The vehicle's status (latched), waiting up to the timeout for one that knows the flight
  // status (a daemon that just started publishes before the first N1 broadcast).
  std::optional<StatusView> status(double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::optional<StatusView> last;
    while (std::chrono::steady_clock::now() < deadline && !interrupted()) {
      monitor_.poll(50'000'000);
      const auto it = monitor_.vehicles().find(a_.vehicle);
      if (it == monitor_.vehicles().end() || !it->second.status) continue;
      const msgs::VehicleStatus& m = **it->second.status;
      StatusView v;
      v.flight_status = m.flight_status;
      v.battery_pct = m.battery_pct;
      v.odometry_source = std::string(dds::str(m.odometry_source));
      v.controller_state = std::string(dds::str(m.controller_state));
      v.odometry_age_ns = m.odometry_age_ns;
      v.mode_switch = m.mode_switch;
      last = v;
      if (v.flight_status != kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_UNKNOWN &&
          v.odometry_source != "none") {
        return v;
      }
    }
    return last;
  }

  // One calibration operation, until done; the DONE reason parsed as JSON.
  CommandResult op(std::vector<double> params, double duration_s, nlohmann::json* done) {
    CommandRequest r;
    r.kind = kKindCalibration;
    r.params = std::move(params);
    CommandResult res = client_.run(r, true, static_cast<std::int64_t>((duration_s + a_.timeout_s) * kNsPerS));
    if (res.outcome == CommandOutcome::kDone && done != nullptr) {
      try {
        *done = nlohmann::json::parse(res.reason);
      } catch (const std::exception&) {
        *done = nlohmann::json::object();
      }
    }
    return res;
  }
  CommandResult hold() {
    CommandRequest r;
    r.kind = kKindHold;
    return client_.run(r, false, static_cast<std::int64_t>(a_.timeout_s * kNsPerS));
  }

  // Ctrl-C: the calibration back to the file's values, a hold; exit 130.
  int interrupted_exit() {
    reset_interrupted();
    const CommandResult rv = op({kOpRevert}, 0.0, nullptr);
    const CommandResult h = hold();
    say("\nInterrupted: the calibration in use is the vehicle's file again (" +
        std::string(to_string(rv.outcome)) + "), the vehicle holds its position (" +
        to_string(h.outcome) + "). Nothing was written.");
    result_["outcome"] = "interrupted";
    result_["revert"] = to_string(rv.outcome);
    result_["hold"] = to_string(h.outcome);
    return finish(kExitInterrupted);
  }
  int fail(const std::string& why, int code = kExitFailure) {
    if (!a_.json) err_ << "kestrel calib: " << why << "\n";
    result_["outcome"] = "failed";
    result_["error"] = why;
    return finish(code);
  }
  int finish(int code) {
    result_["exit_code"] = code;
    if (a_.json) out_ << result_.dump(2) << "\n";
    return code;
  }
  // Handles a failed operation: interrupted, or failure with the reason.
  int op_failed(const CommandResult& r, const std::string& what) {
    if (r.outcome == CommandOutcome::kInterrupted || interrupted()) return interrupted_exit();
    if (r.outcome == CommandOutcome::kNoVehicle || r.outcome == CommandOutcome::kTimeout) {
      return fail(what + ": " + r.reason, kExitTimeout);
    }
    // Something else took over, or it was refused: the calibration back to the file's values.
    op({kOpRevert}, 0.0, nullptr);
    return fail(what + ": " + to_string(r.outcome) + ": " + r.reason);
  }

  // Flying, holding, battery, estimator: "" when all hold, else why not. Commands a hold first
  // when the vehicle flies but the position controller does not hold.
  std::string preconditions(bool* simulator) {
    const std::optional<StatusView> st = status(a_.timeout_s);
    if (!st) return "no status from vehicle '" + a_.vehicle + "' (is kestreld running?)";
    const StatusView& s = *st;
    const std::string& source = s.odometry_source;
    if (simulator) *simulator = source == "sim_ground_truth";
    nlohmann::json& p = result_["preconditions"];
    p["flight_status"] = s.flight_status;
    p["battery_pct"] = s.battery_pct;
    p["odometry_source"] = source;
    p["odometry_age_s"] = static_cast<double>(s.odometry_age_ns) * 1e-9;
    p["controller_state"] = s.controller_state;
    say("  flight status " + std::to_string(s.flight_status) + ", battery " +
        (std::isfinite(s.battery_pct) ? std::to_string(static_cast<int>(s.battery_pct)) + " %" : "unknown") +
        ", odometry " + source + ", controller " + s.controller_state);
    if (s.flight_status != kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR) {
      return "the vehicle is not flying (take off first: kestrel takeoff)";
    }
    if (std::isfinite(s.battery_pct) && s.battery_pct < a_.min_battery_pct) {
      return "battery " + std::to_string(s.battery_pct) + " % is below " +
             std::to_string(a_.min_battery_pct) + " % (land and change it)";
    }
    if (source == "none" || s.odometry_age_ns < 0 || s.odometry_age_ns > 200'000'000) {
      return "the estimator is not healthy (no fresh odometry: source '" + source + "')";
    }
    if (s.controller_state != "nmpc_hold") {
      say("  the position controller does not hold a point: commanding a hold");
      const CommandResult h = hold();
      if (h.outcome != CommandOutcome::kAccepted && h.outcome != CommandOutcome::kDone) {
        return "hold refused: " + h.reason;
      }
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(a_.timeout_s);
      for (;;) {
        const std::optional<StatusView> now = status(1.0);
        if (now && now->controller_state == "nmpc_hold") break;
        if (interrupted()) return "interrupted";
        if (std::chrono::steady_clock::now() > deadline) {
          return "the position controller did not take over the hold (controller " +
                 (now ? now->controller_state : std::string("?")) + ")";
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    return "";
  }

 private:
  const ProcedureArgs& a_;
  std::istream& in_;
  std::ostream& out_;
  std::ostream& err_;
  dds::Participant participant_;
  CommandClient client_;
  StatusMonitor monitor_;
  nlohmann::json result_;
};

std::string fixed(double v, int digits = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

double mean_of(const nlohmann::json& j) { return j.value("mean", NAN); }
double std_of(const nlohmann::json& j) {
  const double s = j.value("std_of_mean", NAN);
  return std::isfinite(s) ? s : 0.0;
}

struct TrimEstimate {
  double roll_deg = NAN, pitch_deg = NAN, roll_std_deg = NAN, pitch_std_deg = NAN;
  double desired_roll_deg = NAN, desired_pitch_deg = NAN;
  double position_error_m = NAN, max_speed_mps = NAN;
};

// See the header: T = tilt - command.
TrimEstimate trim_of(const nlohmann::json& h) {
  TrimEstimate t;
  const auto& sent = h["sent"];
  const auto& att = h["attitude"];
  t.roll_deg = mean_of(att["roll_deg"]) - mean_of(sent["roll_deg"]);
  t.pitch_deg = mean_of(att["pitch_deg"]) - mean_of(sent["pitch_deg"]);
  t.roll_std_deg = std::hypot(std_of(att["roll_deg"]), std_of(sent["roll_deg"]));
  t.pitch_std_deg = std::hypot(std_of(att["pitch_deg"]), std_of(sent["pitch_deg"]));
  t.desired_roll_deg = mean_of(h["desired"]["roll_deg"]);
  t.desired_pitch_deg = mean_of(h["desired"]["pitch_deg"]);
  const auto& pe = h["position_error_w_m"];
  if (pe.is_array() && pe.size() == 3) {
    t.position_error_m = std::hypot(mean_of(pe[0]), mean_of(pe[1]));
  }
  t.max_speed_mps = h.value("max_speed_mps", NAN);
  return t;
}

nlohmann::json trim_json(const TrimEstimate& t) {
  return {{"trim_roll_deg", t.roll_deg},         {"trim_pitch_deg", t.pitch_deg},
          {"trim_roll_std_deg", t.roll_std_deg}, {"trim_pitch_std_deg", t.pitch_std_deg},
          {"desired_roll_deg", t.desired_roll_deg}, {"desired_pitch_deg", t.desired_pitch_deg},
          {"horizontal_position_error_m", t.position_error_m}, {"max_speed_mps", t.max_speed_mps}};
}

int axis_code(const std::string& name) {
  if (name == "roll") return 0;
  if (name == "pitch") return 1;
  if (name == "yaw_rate" || name == "yaw") return 2;
  if (name == "thrust") return 3;
  return -1;
}

}  // namespace

int run_trim(const TrimArgs& args, std::istream& in, std::ostream& out, std::ostream& err) {
  Session s(args.common, "trim", in, out, err);
  s.say("kestrel calib trim: the auto-trim offset of vehicle '" + args.common.vehicle + "'.\n"
        "What it does: holds a hover for " + fixed(args.hover_s, 0) + " s and measures the roll/pitch\n"
        "command that balances the vehicle, proposes it as the new trim with its uncertainty,\n"
        "verifies it by a second hover with the new trim, and writes it to the vehicle's\n"
        "calibration file (versioned, the previous value kept) only after your confirmation.\n"
        "What you do: fly in mode F, in calm air, clear of obstacles (1 m around), remote ready to\n"
        "take over. Ctrl-C at any time leaves the vehicle hovering and the calibration unchanged.");
  s.step(1, "preconditions: flying, hovering, battery, estimator");
  if (const std::string why = s.preconditions(nullptr); !why.empty()) {
    return interrupted() ? s.interrupted_exit() : s.fail(why);
  }
  nlohmann::json settle;
  CommandResult r = s.op({kOpHover, args.settle_s}, args.settle_s, &settle);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "settling hover");
  if (settle.value("max_speed_mps", 0.0) > 0.5) {
    return s.fail("the vehicle is not hovering (speed " + fixed(settle.value("max_speed_mps", 0.0)) +
                  " m/s): wait for calm air");
  }

  s.step(2, "hover " + fixed(args.hover_s, 0) + " s with the current trim");
  nlohmann::json h1;
  r = s.op({kOpHover, args.hover_s}, args.hover_s, &h1);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "hover");
  const TrimEstimate before = trim_of(h1);
  const double cur_roll = h1["calibration"].value("trim_roll_deg", NAN);
  const double cur_pitch = h1["calibration"].value("trim_pitch_deg", NAN);
  const int cur_version = h1["calibration"].value("version", 0);
  s.result()["current"] = {{"trim_roll_deg", cur_roll}, {"trim_pitch_deg", cur_pitch},
                           {"version", cur_version}};
  s.result()["first_hover"] = trim_json(before);

  s.step(3, "the balancing point");
  s.say("  current trim: roll " + fixed(cur_roll) + " deg, pitch " + fixed(cur_pitch) + " deg (version " +
        std::to_string(cur_version) + ")");
  s.say("  proposed:     roll " + fixed(before.roll_deg) + " +- " + fixed(before.roll_std_deg) +
        " deg, pitch " + fixed(before.pitch_deg) + " +- " + fixed(before.pitch_std_deg) +
        " deg (1 sigma)");
  s.say("  the controller's own command held roll " + fixed(before.desired_roll_deg) + " deg, pitch " +
        fixed(before.desired_pitch_deg) + " deg; horizontal position error " +
        fixed(before.position_error_m) + " m");

  s.step(4, "verification: a second hover with the proposed trim");
  nlohmann::json set;
  r = s.op({kOpSet, before.roll_deg, before.pitch_deg, NAN, NAN, NAN}, 0.0, &set);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "applying the proposed trim");
  r = s.op({kOpHover, args.settle_s}, args.settle_s, &settle);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "settling hover");
  nlohmann::json h2;
  r = s.op({kOpHover, args.hover_s}, args.hover_s, &h2);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "verification hover");
  const TrimEstimate after = trim_of(h2);
  s.result()["second_hover"] = trim_json(after);
  const double tol_roll = std::max(0.1, 3.0 * std::hypot(before.roll_std_deg, after.roll_std_deg));
  const double tol_pitch = std::max(0.1, 3.0 * std::hypot(before.pitch_std_deg, after.pitch_std_deg));
  const bool agree = std::abs(after.roll_deg - before.roll_deg) <= tol_roll &&
                     std::abs(after.pitch_deg - before.pitch_deg) <= tol_pitch;
  s.say("  re-estimate:  roll " + fixed(after.roll_deg) + " deg, pitch " + fixed(after.pitch_deg) +
        " deg (agreement within " + fixed(tol_roll) + " / " + fixed(tol_pitch) + " deg: " +
        (agree ? "yes" : "NO") + ")");
  s.say("  the controller's own command now holds roll " + fixed(after.desired_roll_deg) +
        " deg, pitch " + fixed(after.desired_pitch_deg) + " deg; horizontal position error " +
        fixed(after.position_error_m) + " m");
  s.result()["verified"] = agree;
  if (!agree) {
    s.op({kOpRevert}, 0.0, nullptr);
    return s.fail("verification failed: the second hover does not confirm the trim (gusts? payload "
                  "moving?); the previous trim is back in use, nothing written");
  }

  s.step(5, "confirmation");
  if (!s.confirm("Write trim roll " + fixed(before.roll_deg) + " deg, pitch " + fixed(before.pitch_deg) +
                 " deg to the vehicle's calibration (version " + std::to_string(cur_version + 1) + ")?")) {
    if (interrupted()) return s.interrupted_exit();
    s.op({kOpRevert}, 0.0, nullptr);
    s.say("Not written; the previous trim is back in use.");
    s.result()["outcome"] = "declined";
    return s.finish(kExitDeclined);
  }
  nlohmann::json written;
  r = s.op({kOpWrite, 1.0}, 0.0, &written);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "writing the calibration");
  s.result()["written"] = written;
  s.result()["outcome"] = "written";
  s.say("Written: " + written.value("path", std::string("?")) + " version " +
        std::to_string(written.value("version", 0)) + " (the previous values are under history).");
  s.say("Redo this procedure when the payload or the battery moves, after changing propellers or\n"
        "arms, after a crash, or when a hover drifts or leans in calm air.");
  return s.finish(kExitOk);
}

int run_deadzone(const DeadzoneArgs& args, std::istream& in, std::ostream& out, std::ostream& err) {
  Session s(args.common, "deadzone", in, out, err);
  s.say("kestrel calib deadzone: the N1's command dead zones of vehicle '" + args.common.vehicle + "'.\n"
        "What it does: from a hover, flies doublets of raw commands about the neutral on each axis\n"
        "(" + std::to_string(args.iterations + 2) + " per axis, " + fixed(2 * args.half_width_s, 1) +
        " s each), finds the smallest command that moves the vehicle from the velocity changes,\n"
        "and writes the ranges to the vehicle's calibration after your confirmation.\n"
        "Hardware in the loop only (the simulator): against a real vehicle it needs --force-real.\n"
        "What you do: nothing; Ctrl-C at any time leaves the vehicle hovering, calibration unchanged.");
  std::vector<int> axes;
  for (const std::string& a : args.axes) {
    const int c = axis_code(a);
    if (c < 0) return s.fail("unknown axis '" + a + "' (roll, pitch, yaw_rate, thrust)", kExitUsage);
    axes.push_back(c);
  }
  s.step(1, "preconditions: simulator, flying, hovering, battery, estimator");
  bool simulator = false;
  if (const std::string why = s.preconditions(&simulator); !why.empty()) {
    return interrupted() ? s.interrupted_exit() : s.fail(why);
  }
  s.result()["simulator"] = simulator;
  if (!simulator && !args.force_real) {
    return s.fail("refused: the dead-zone sweep runs in the hardware-in-the-loop simulator (its "
                  "odometry is the simulator's ground truth); against a real vehicle pass --force-real");
  }
  nlohmann::json settle;
  CommandResult r = s.op({kOpHover, 2.0}, 2.0, &settle);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "settling hover");
  const nlohmann::json cal = settle["calibration"];

  const char* names[] = {"roll", "pitch", "yaw_rate", "thrust"};
  const char* units[] = {"deg", "deg", "deg/s", "%"};
  const double maxima[] = {args.max_roll_pitch_deg, args.max_roll_pitch_deg, args.max_yaw_rate_degps,
                           args.max_thrust_pct};
  double found[4] = {NAN, NAN, NAN, NAN}, found_res[4] = {NAN, NAN, NAN, NAN};
  int step_no = 2;
  for (int axis : axes) {
    s.step(step_no++, std::string("sweep ") + names[axis]);
    auto metric = [&](double amplitude, double* m) -> std::optional<CommandResult> {
      nlohmann::json d;
      CommandResult res = s.op({kOpDoublet, static_cast<double>(axis), amplitude, args.half_width_s,
                                args.settle_s},
                               2.0 * args.half_width_s + args.settle_s, &d);
      if (res.outcome != CommandOutcome::kDone) return res;
      const auto& a = d["dv1_h_mps"];
      const auto& b = d["dv2_h_mps"];
      switch (axis) {  // signed: first half minus second half
        case 0: *m = a[1].get<double>() - b[1].get<double>(); break;
        case 1: *m = a[0].get<double>() - b[0].get<double>(); break;
        case 2: *m = d.value("yaw_rate1_degps", 0.0) - d.value("yaw_rate2_degps", 0.0); break;
        default: *m = a[2].get<double>() - b[2].get<double>(); break;
      }
      return std::nullopt;
    };
    // The neutral doublet (both halves at the neutral) gives what the manoeuvre alone does (the
    // transient from the balance); responses are measured against it.
    double base = 0.0, m0 = 0.0;
    if (auto bad = metric(0.0, &base)) return s.op_failed(*bad, "doublet");
    if (auto bad = metric(maxima[axis], &m0)) return s.op_failed(*bad, "doublet");
    m0 = std::abs(m0 - base);
    const double slope = m0 / maxima[axis];
    s.say("  neutral: response " + fixed(base, 4) + "; " + fixed(maxima[axis], 2) + " " + units[axis] +
          ": response " + fixed(m0, 4) + " above it");
    if (!(slope > 0.0)) return s.fail(std::string("no motion on ") + names[axis] + " even at the largest amplitude");
    double lo = 0.0, hi = maxima[axis];
    nlohmann::json probes = nlohmann::json::array();
    probes.push_back({{"amplitude", 0.0}, {"metric", base}});
    probes.push_back({{"amplitude", maxima[axis]}, {"metric", m0}});
    for (int i = 0; i < args.iterations; ++i) {
      const double mid = 0.5 * (lo + hi);
      double m = 0.0;
      if (auto bad = metric(mid, &m)) return s.op_failed(*bad, "doublet");
      m = std::abs(m - base);
      const bool moved = m > 0.5 * slope * mid;
      (moved ? hi : lo) = mid;
      probes.push_back({{"amplitude", mid}, {"metric", m}, {"moved", moved}});
      s.say("  " + fixed(mid, 3) + " " + units[axis] + ": response " + fixed(m, 4) +
            (moved ? "  moved" : "  no motion") + "  (edge in [" + fixed(lo, 3) + ", " + fixed(hi, 3) + "])");
    }
    found[axis] = 0.5 * (lo + hi);
    found_res[axis] = 0.5 * (hi - lo);
    s.result()["axes"][names[axis]] = {{"half_width", found[axis]}, {"resolution", found_res[axis]},
                                       {"unit", units[axis]}, {"probes", probes}};
    s.say(std::string("  dead zone ") + names[axis] + ": +-" + fixed(found[axis]) + " +- " +
          fixed(found_res[axis]) + " " + units[axis]);
  }
  // Roll and pitch share one width in the calibration: their mean.
  double rp = NAN;
  if (std::isfinite(found[0]) && std::isfinite(found[1])) rp = 0.5 * (found[0] + found[1]);
  else if (std::isfinite(found[0])) rp = found[0];
  else if (std::isfinite(found[1])) rp = found[1];
  s.result()["proposed"] = {{"dead_zone_roll_pitch_deg", rp}, {"dead_zone_yaw_rate_degps", found[2]},
                            {"dead_zone_thrust_pct", found[3]}};
  s.step(step_no++, "result");
  s.say("  current: roll/pitch " + fixed(cal.value("dead_zone_roll_pitch_deg", NAN)) + " deg, yaw rate " +
        fixed(cal.value("dead_zone_yaw_rate_degps", NAN)) + " deg/s, thrust " +
        fixed(cal.value("dead_zone_thrust_pct", NAN)) + " %");
  s.say("  found:   roll/pitch " + fixed(rp) + " deg, yaw rate " + fixed(found[2]) + " deg/s, thrust " +
        fixed(found[3]) + " % (NaN: not swept, kept)");
  s.step(step_no++, "confirmation");
  if (!s.confirm("Write these dead zones to the vehicle's calibration (version " +
                 std::to_string(cal.value("version", 0) + 1) + ")?")) {
    if (interrupted()) return s.interrupted_exit();
    s.say("Not written.");
    s.result()["outcome"] = "declined";
    return s.finish(kExitDeclined);
  }
  nlohmann::json set, written;
  r = s.op({kOpSet, NAN, NAN, rp, found[2], found[3]}, 0.0, &set);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "applying the dead zones");
  r = s.op({kOpWrite, 2.0}, 0.0, &written);
  if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "writing the calibration");
  s.result()["written"] = written;
  s.result()["outcome"] = "written";
  s.say("Written: " + written.value("path", std::string("?")) + " version " +
        std::to_string(written.value("version", 0)) + "; the driver now maps commands inside each range\n"
        "to its edges. Redo after an autopilot firmware update or a change of the remote's settings.");
  return s.finish(kExitOk);
}

int run_excite(const ExciteArgs& args, std::ostream& out, std::ostream& err) {
  std::istringstream no_input;
  Session s(args.common, "excite", no_input, out, err);
  s.say("kestrel calib excite: identification manoeuvres on vehicle '" + args.common.vehicle + "'.\n"
        "What it does: from a hover, adds to the controller's command on each axis the doublets\n"
        "(0.3, 0.6, 1.2 s) and a " + fixed(args.chirp_s, 0) + " s chirp (0.15-2 Hz) a pilot would fly.\n"
        "What you do: record the flight (kestrel record -o LOG.mcap) and then run\n"
        "kestrel calib sysid LOG.mcap. Ctrl-C at any time leaves the vehicle hovering.");
  s.step(1, "preconditions: flying, hovering, battery, estimator");
  if (const std::string why = s.preconditions(nullptr); !why.empty()) {
    return interrupted() ? s.interrupted_exit() : s.fail(why);
  }
  int n = 2;
  for (const std::string& a : args.axes) {
    const int axis = axis_code(a);
    if (axis < 0) return s.fail("unknown axis '" + a + "'", kExitUsage);
    const double amp = axis == 2 ? args.yaw_rate_degps : axis == 3 ? args.thrust_pct : args.roll_pitch_deg;
    s.step(n++, "excite " + a);
    nlohmann::json d;
    CommandResult r = s.op({kOpHover, args.settle_s}, args.settle_s, &d);
    if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "hover");
    r = s.op({kOpExcite, static_cast<double>(axis), amp, args.chirp_s}, args.chirp_s + 20.0, &d);
    if (r.outcome != CommandOutcome::kDone) return s.op_failed(r, "excitation");
    s.result()["axes"][a] = d;
    s.say("  done (" + std::to_string(d.value("samples", 0)) + " samples)");
  }
  nlohmann::json d;
  s.op({kOpHover, args.settle_s}, args.settle_s, &d);
  s.result()["outcome"] = "flown";
  return s.finish(kExitOk);
}


int run_excite_remote(const ExciteArgs& args, std::ostream& out, std::ostream& err) {
  std::istringstream no_input;
  Session s(args.common, "excite --remote", no_input, out, err);
  const bool sim = args.sim_pilot;
  s.say("kestrel calib excite --remote: the identification flight on the remote control, vehicle '" +
        args.common.vehicle + "'.\n"
        "What it does: watches the remote's mode switch and guides the manual flight whose log\n"
        "`kestrel calib sysid` identifies the sticks' scale from (sticks in, attitude out).\n"
        "What you do: record the flight (kestrel record -o STICKS.mcap); switch the remote to A\n"
        "(sticks command attitude); on roll, pitch and yaw in turn fly doublets (0.3, 0.6 s, about a\n"
        "quarter of full stick) and a " + fixed(args.chirp_s, 0) + " s chirp, correcting gently to stay in place;\n"
        "switch back to F (kestreld takes control again). Ctrl-C: centre the sticks and switch to F.");
  std::unique_ptr<SimControlClient> pilot;
  if (sim) {
    const std::string path = args.sim_control.empty() ? default_sim_control_path(args.common.vehicle) : args.sim_control;
    pilot = std::make_unique<SimControlClient>(path, 2000);
    if (!pilot->connected()) {
      return s.fail("--sim-pilot: no kestrel-sim control socket at " + path +
                    " (the simulated pilot exists only in the simulator)", kExitUsage);
    }
  }
  s.step(1, "preconditions: flying, hovering, battery, estimator");
  if (const std::string why = s.preconditions(nullptr); !why.empty()) {
    return interrupted() ? s.interrupted_exit() : s.fail(why);
  }
  auto mode_now = [&]() -> std::uint8_t {
    const auto st = s.status(1.0);
    return st ? st->mode_switch : 0;
  };
  // Ctrl-C while the remote flies: the simulated pilot centres and switches back; a person is told.
  // Then, once the switch is back in F, the session's own interrupt path (calibration back to the
  // file's values, a hold).
  auto interrupted_remote = [&]() {
    reset_interrupted();
    if (pilot) pilot->request("pilot stop");
    s.say(pilot ? "\nInterrupted: the simulated pilot centred the sticks and switched back to F."
                : "\nInterrupted: centre the sticks and switch the remote back to F; kestreld takes control again.");
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(args.common.timeout_s);
    while (mode_now() != kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_F &&
           std::chrono::steady_clock::now() < until && !interrupted()) {
    }
    return s.interrupted_exit();
  };
  s.step(2, "switch the remote to A");
  if (pilot) {
    std::ostringstream cmd;
    cmd << "pilot excite axes=roll,pitch,yaw chirp_s=" << args.chirp_s << " amplitude=" << args.stick_amplitude
        << " settle_s=" << args.settle_s;
    const nlohmann::json r = pilot->request(cmd.str());
    if (!r.value("ok", false)) return s.fail("the simulated pilot refused: " + r.value("error", r.dump()));
    s.say("  the simulated pilot flies it (" + fixed(r.value("total_s", 0.0), 1) + " s)");
  } else {
    s.say("  waiting for the switch in A (" + fixed(args.remote_timeout_s, 0) + " s)");
  }
  const auto in_a_deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(args.common.timeout_s);
  while (mode_now() != kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_A) {
    if (interrupted()) return interrupted_remote();
    if (std::chrono::steady_clock::now() > in_a_deadline) {
      if (pilot) pilot->request("pilot stop");
      return s.fail("the remote did not switch to A within " + fixed(args.common.timeout_s, 0) + " s", kExitTimeout);
    }
  }
  s.step(3, "fly the manoeuvres in A: roll, pitch, yaw (doublets, then the chirp)");
  const auto a_since = std::chrono::steady_clock::now();
  const auto deadline = a_since + std::chrono::duration<double>(args.remote_timeout_s);
  auto last_report = a_since;
  std::string last_axis;
  std::uint8_t mode = kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_A;
  while ((mode = mode_now()) == kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_A) {
    if (interrupted()) return interrupted_remote();
    if (std::chrono::steady_clock::now() > deadline) {
      if (pilot) pilot->request("pilot stop");
      return s.fail("still in A after " + fixed(args.remote_timeout_s, 0) + " s: switch back to F", kExitTimeout);
    }
    if (pilot && std::chrono::steady_clock::now() - last_report > std::chrono::seconds(2)) {
      last_report = std::chrono::steady_clock::now();
      const nlohmann::json st = pilot->request("pilot status");
      const std::string axis = st.value("axis", "");
      if (!axis.empty() && axis != last_axis) s.say("  " + axis + " ...");
      last_axis = axis.empty() ? last_axis : axis;
    }
  }
  const double in_a_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - a_since).count();
  s.step(4, std::string("the remote is back in ") + mode_switch_name(mode));
  nlohmann::json& r = s.result();
  r["remote_mode_after"] = mode_switch_name(mode);
  r["seconds_in_a_wall"] = in_a_s;
  if (pilot) {
    const nlohmann::json st = pilot->request("pilot status");
    r["pilot"] = st;
    if (st.value("phase", "") != "done") {
      return s.fail("the simulated pilot ended early: " + st.value("stop_reason", st.value("phase", "?")));
    }
  }
  s.say("  flown in A (" + fixed(in_a_s, 1) + " s). Identify: kestrel calib sysid STICKS.mcap EXCITE.mcap\n"
        "  (EXCITE.mcap: a `kestrel calib excite` log, the attitude model in known units that separates\n"
        "  the N1's gain from the stick scale; without it the stick fit includes that gain)");
  r["outcome"] = "flown";
  return s.finish(kExitOk);
}

ProcedureCommands::ProcedureCommands(CLI::App& calib) {
  auto common = [](CLI::App* c, ProcedureArgs& a) {
    c->add_option("--vehicle", a.vehicle, "Vehicle name")->capture_default_str();
    c->add_flag("--yes", a.yes, "Answer the confirmation with yes (non-interactive)");
    c->add_flag("--json", a.json, "Print one JSON object instead of the step-by-step text");
    c->add_option("--min-battery", a.min_battery_pct, "Refuse below this battery percentage")
        ->capture_default_str();
    c->add_option("--timeout", a.timeout_s, "Seconds to wait for the vehicle and each step's answer")
        ->capture_default_str();
  };
  trim_cmd_ = calib.add_subcommand("trim", "Guided auto-trim calibration (hover, propose, verify, write)");
  common(trim_cmd_, trim_.common);
  trim_cmd_->add_option("--hover-s", trim_.hover_s, "Seconds of each measuring hover")
      ->capture_default_str()->check(CLI::Range(2.0, 120.0));
  trim_cmd_->add_option("--settle-s", trim_.settle_s, "Seconds to settle before measuring")
      ->capture_default_str()->check(CLI::Range(1.0, 30.0));
  trim_cmd_->footer(kExitCodeHelp);

  deadzone_cmd_ = calib.add_subcommand("deadzone", "Guided dead-zone sweep (simulator / HIL only)");
  common(deadzone_cmd_, deadzone_.common);
  deadzone_cmd_->add_option("--axes", deadzone_.axes, "Axes to sweep: roll pitch yaw_rate thrust")
      ->delimiter(',');
  deadzone_cmd_->add_flag("--force-real", deadzone_.force_real, "Allow the sweep on a real vehicle");
  deadzone_cmd_->add_option("--iterations", deadzone_.iterations, "Bisection steps per axis")
      ->capture_default_str()->check(CLI::Range(2, 12));
  deadzone_cmd_->add_option("--half-width-s", deadzone_.half_width_s, "Doublet half width [s]")
      ->capture_default_str()->check(CLI::Range(0.2, 2.0));
  deadzone_cmd_->add_option("--settle-s", deadzone_.settle_s, "Hover between doublets [s]")
      ->capture_default_str()->check(CLI::Range(0.5, 10.0));
  deadzone_cmd_->footer(kExitCodeHelp);

  excite_cmd_ = calib.add_subcommand("excite", "Fly identification manoeuvres (record them for sysid)");
  common(excite_cmd_, excite_.common);
  excite_cmd_->add_option("--axes", excite_.axes, "Axes: roll pitch yaw_rate thrust")->delimiter(',');
  excite_cmd_->add_option("--chirp-s", excite_.chirp_s, "Chirp duration per axis [s]")
      ->capture_default_str()->check(CLI::Range(2.0, 60.0));
  excite_cmd_->add_option("--roll-pitch-deg", excite_.roll_pitch_deg, "Attitude amplitude [deg]")
      ->capture_default_str()->check(CLI::Range(0.5, 10.0));
  excite_cmd_->add_option("--yaw-rate-degps", excite_.yaw_rate_degps, "Yaw-rate amplitude [deg/s]")
      ->capture_default_str()->check(CLI::Range(1.0, 60.0));
  excite_cmd_->add_option("--thrust-pct", excite_.thrust_pct, "Thrust amplitude [%]")
      ->capture_default_str()->check(CLI::Range(0.5, 12.0));
  excite_cmd_->add_flag("--remote", excite_.remote,
                        "The manual-style flight on the remote's sticks in A (guided; log it for sysid)");
  excite_cmd_->add_flag("--sim-pilot", excite_.sim_pilot,
                        "With --remote against kestrel-sim: its simulated pilot flies the sticks");
  excite_cmd_->add_option("--sim-control", excite_.sim_control,
                          "kestrel-sim's control socket (default /tmp/kestrel-VEHICLE-sim.sock)");
  excite_cmd_->add_option("--stick-amplitude", excite_.stick_amplitude,
                          "With --sim-pilot: manoeuvre amplitude, fraction of full stick")
      ->capture_default_str()->check(CLI::Range(0.05, 0.6));
  excite_cmd_->add_option("--remote-timeout", excite_.remote_timeout_s, "With --remote: seconds allowed in A")
      ->capture_default_str()->check(CLI::Range(10.0, 3600.0));
  excite_cmd_->footer(kExitCodeHelp);
}

bool ProcedureCommands::parsed() const {
  return trim_cmd_->parsed() || deadzone_cmd_->parsed() || excite_cmd_->parsed();
}

int ProcedureCommands::run() const {
  if (trim_cmd_->parsed()) return run_trim(trim_, std::cin, std::cout, std::cerr);
  if (deadzone_cmd_->parsed()) return run_deadzone(deadzone_, std::cin, std::cout, std::cerr);
  if (excite_.sim_pilot && !excite_.remote) {
    std::cerr << "kestrel calib excite: --sim-pilot flies the remote's sticks: give --remote too\n";
    return kExitUsage;
  }
  if (excite_.remote) return run_excite_remote(excite_, std::cout, std::cerr);
  return run_excite(excite_, std::cout, std::cerr);
}

}  // namespace kestrel::gcs
