#include "sim/pilot/pilot.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

namespace kestrel::sim {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }

std::vector<double> parse_list(const std::string& key, const std::string& text) {
  std::vector<double> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::invalid_argument(key + "=" + text + ": '" + item + "' is not a number");
    }
  }
  return out;
}

double parse_number(const std::string& key, const std::string& text) {
  const std::vector<double> v = parse_list(key, text);
  if (v.size() != 1) throw std::invalid_argument(key + "=" + text + ": one number expected");
  return v.front();
}

const char* phase_name(SimPilot::Phase p) {
  switch (p) {
    case SimPilot::Phase::kIdle: return "idle";
    case SimPilot::Phase::kSettling: return "settling";
    case SimPilot::Phase::kManoeuvre: return "manoeuvre";
    case SimPilot::Phase::kSettlingAfter: return "settling after";
    case SimPilot::Phase::kDone: return "done";
    case SimPilot::Phase::kStopped: return "stopped";
  }
  return "?";
}

}  // namespace

const char* to_string(PilotAxis axis) {
  switch (axis) {
    case PilotAxis::kRoll: return "roll";
    case PilotAxis::kPitch: return "pitch";
    case PilotAxis::kYaw: return "yaw";
  }
  return "?";
}

std::optional<std::string> PilotOptions::validate() const {
  const calib::sysid::ExcitationOptions& e = excitation;
  if (axes.empty()) return "axes: none given";
  if (!(e.amplitude > 0.0 && e.amplitude <= 1.0)) return "amplitude must be in (0, 1] (of full stick)";
  if (!(e.dt_s > 0.0 && e.dt_s <= 0.1)) return "dt_s must be in (0, 0.1] s";
  if (!(e.chirp_duration_s >= 0.0 && e.chirp_duration_s <= 120.0)) return "chirp_s must be in [0, 120] s";
  if (!(e.chirp_start_hz > 0.0 && e.chirp_end_hz >= e.chirp_start_hz && e.chirp_end_hz <= 10.0)) {
    return "chirp band must satisfy 0 < chirp_start_hz <= chirp_end_hz <= 10";
  }
  for (double w : e.doublet_half_widths_s) {
    if (!(w > 0.0 && w <= 10.0)) return "doublets: each half width must be in (0, 10] s";
  }
  if (!(e.rest_s >= 0.0 && e.rest_s <= 30.0)) return "rest_s must be in [0, 30] s";
  if (!(settle_s >= 0.0 && settle_s <= 60.0)) return "settle_s must be in [0, 60] s";
  if (!(max_correction >= 0.0 && max_correction <= 0.5)) return "max_correction must be in [0, 0.5]";
  if (mode == ModeSwitch::kF || mode == ModeSwitch::kP) {
    return "the excitation is flown in A (sticks command attitude); F and P command velocity";
  }
  return std::nullopt;
}

PilotOptions parse_pilot_options(const std::vector<std::string>& words) {
  PilotOptions o;
  for (const std::string& w : words) {
    const size_t eq = w.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("'" + w + "': expected key=value");
    const std::string key = w.substr(0, eq), value = w.substr(eq + 1);
    if (key == "axes") {
      o.axes.clear();
      std::istringstream in(value);
      std::string a;
      while (std::getline(in, a, ',')) {
        if (a == "roll") o.axes.push_back(PilotAxis::kRoll);
        else if (a == "pitch") o.axes.push_back(PilotAxis::kPitch);
        else if (a == "yaw") o.axes.push_back(PilotAxis::kYaw);
        else throw std::invalid_argument("axes=" + value + ": '" + a + "' is not roll, pitch or yaw");
      }
    } else if (key == "amplitude") {
      o.excitation.amplitude = parse_number(key, value);
    } else if (key == "chirp_s") {
      o.excitation.chirp_duration_s = parse_number(key, value);
    } else if (key == "chirp_start_hz") {
      o.excitation.chirp_start_hz = parse_number(key, value);
    } else if (key == "chirp_end_hz") {
      o.excitation.chirp_end_hz = parse_number(key, value);
    } else if (key == "doublets") {
      o.excitation.doublet_half_widths_s = value.empty() ? std::vector<double>{} : parse_list(key, value);
    } else if (key == "rest_s") {
      o.excitation.rest_s = parse_number(key, value);
    } else if (key == "settle_s") {
      o.settle_s = parse_number(key, value);
    } else if (key == "return") {
      try {
        o.return_mode = parse_mode_switch(value);
      } catch (const std::exception&) {
        throw std::invalid_argument("return=" + value + ": expected F, P or A");
      }
    } else {
      throw std::invalid_argument("'" + key + "': unknown (axes, amplitude, chirp_s, chirp_start_hz, "
                                  "chirp_end_hz, doublets, rest_s, settle_s, return)");
    }
  }
  if (auto why = o.validate()) throw std::invalid_argument(*why);
  return o;
}

std::optional<std::string> SimPilot::start(const PilotOptions& options, const TrueState& truth) {
  if (active()) return std::string("a manoeuvre is running (pilot stop first)");
  if (auto why = options.validate()) return why;
  if (!truth.motors_on || truth.on_ground || truth.p_w_b_m.z() < options.min_height_m) {
    return std::string("the vehicle must be flying (motors on, above ") +
           std::to_string(options.min_height_m).substr(0, 4) + " m)";
  }
  options_ = options;
  manoeuvre_ = calib::sysid::axis_excitation(options_.excitation);
  axis_index_ = 0;
  switched_ = false;
  hold_p_w_m_ = truth.p_w_b_m;
  hold_yaw_rad_ = truth.yaw_rad;
  stop_reason_.clear();
  started_ns_ = truth.t_ns;
  last_ns_ = truth.t_ns;
  phase_start_ns_ = truth.t_ns;
  phase_ = Phase::kSettling;
  sticks_ = RcSticks{};
  total_s_ = 2.0 * options_.settle_s +
             static_cast<double>(manoeuvre_.size() * options_.axes.size()) * options_.excitation.dt_s;
  std::ostringstream n;
  n.setf(std::ios::fixed);
  n.precision(1);
  n << "pilot: excitation in " << to_string(options_.mode) << " on";
  for (PilotAxis a : options_.axes) n << " " << to_string(a);
  n << ", amplitude " << options_.excitation.amplitude << " of full stick, " << total_s_ << " s";
  notes_.push_back(n.str());
  return std::nullopt;
}

void SimPilot::stop(const std::string& why) {
  if (!active()) return;
  stop_reason_ = why;
  phase_ = Phase::kStopped;
  notes_.push_back("pilot: stopped (" + why + "), sticks centred, switch back to " +
                   to_string(options_.return_mode));
}

RcSticks SimPilot::corrections(const TrueState& t) const {
  const PilotOptions& o = options_;
  // Errors in the heading frame (x forward, y left).
  const Eigen::Rotation2Dd R_h_w(-t.yaw_rad);
  const Eigen::Vector2d e_h = R_h_w * (hold_p_w_m_ - t.p_w_b_m).head<2>();
  const Eigen::Vector2d v_h = R_h_w * t.v_w_b_mps.head<2>();
  const double c = o.max_correction;
  RcSticks s;
  // Pitch forward accelerates forward, roll right accelerates to the right (-y).
  s.pitch = std::clamp(o.position_gain_per_m * e_h.x() - o.velocity_gain_per_mps * v_h.x(), -c, c);
  s.roll = std::clamp(-(o.position_gain_per_m * e_h.y() - o.velocity_gain_per_mps * v_h.y()), -c, c);
  s.throttle = std::clamp(o.height_gain_per_m * (hold_p_w_m_.z() - t.p_w_b_m.z()), -c, c);
  // Yaw stick clockwise + turns to negative yaw (counter-clockwise positive in w).
  s.yaw = std::clamp(-o.heading_gain_per_rad * wrap_pi(hold_yaw_rad_ - t.yaw_rad), -c, c);
  return s;
}

void SimPilot::finish(SimVehicle& vehicle) {
  sticks_ = RcSticks{};
  vehicle.set_rc_sticks(sticks_);
  if (switched_) vehicle.set_mode_switch(options_.return_mode);
  switched_ = false;
}

void SimPilot::step(SimVehicle& vehicle) {
  if (phase_ == Phase::kStopped && switched_) {
    finish(vehicle);
    return;
  }
  if (!active()) return;
  const TrueState t = vehicle.truth();
  last_ns_ = t.t_ns;
  const double tilt_deg = std::acos(std::clamp((t.q_w_b * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)) * kRadToDeg;
  if (t.p_w_b_m.z() < options_.min_height_m || tilt_deg > options_.max_tilt_deg) {
    std::ostringstream why;
    why.setf(std::ios::fixed);
    why.precision(2);
    why << (tilt_deg > options_.max_tilt_deg ? "tilt " : "height ")
        << (tilt_deg > options_.max_tilt_deg ? tilt_deg : t.p_w_b_m.z())
        << (tilt_deg > options_.max_tilt_deg ? " deg over the limit" : " m under the limit");
    stop(why.str());
    finish(vehicle);
    return;
  }
  if (!switched_) {
    vehicle.set_mode_switch(options_.mode);
    switched_ = true;
  }
  const double in_phase_s = static_cast<double>(t.t_ns - phase_start_ns_) * 1e-9;
  RcSticks s = corrections(t);
  switch (phase_) {
    case Phase::kSettling:
      if (in_phase_s >= options_.settle_s) {
        phase_ = Phase::kManoeuvre;
        phase_start_ns_ = t.t_ns;
        notes_.push_back(std::string("pilot: ") + to_string(options_.axes[axis_index_]) + " manoeuvre");
      }
      break;
    case Phase::kManoeuvre: {
      const size_t i = static_cast<size_t>(std::floor(in_phase_s / options_.excitation.dt_s));
      if (i >= manoeuvre_.size()) {
        ++axis_index_;
        phase_start_ns_ = t.t_ns;
        if (axis_index_ >= options_.axes.size()) {
          phase_ = Phase::kSettlingAfter;
        } else {
          notes_.push_back(std::string("pilot: ") + to_string(options_.axes[axis_index_]) + " manoeuvre");
        }
        break;
      }
      const double m = manoeuvre_[i];
      switch (options_.axes[axis_index_]) {
        case PilotAxis::kRoll: s.roll = std::clamp(s.roll + m, -1.0, 1.0); break;
        case PilotAxis::kPitch: s.pitch = std::clamp(s.pitch + m, -1.0, 1.0); break;
        case PilotAxis::kYaw: s.yaw = std::clamp(m, -1.0, 1.0); break;  // the heading follows
      }
      break;
    }
    case Phase::kSettlingAfter:
      if (in_phase_s >= options_.settle_s) {
        phase_ = Phase::kDone;
        notes_.push_back(std::string("pilot: excitation done, switch back to ") + to_string(options_.return_mode));
        finish(vehicle);
        return;
      }
      break;
    default: break;
  }
  // A yaw manoeuvre moves the heading on purpose: hold the new one afterwards.
  if (phase_ == Phase::kManoeuvre && options_.axes[axis_index_] == PilotAxis::kYaw) hold_yaw_rad_ = t.yaw_rad;
  sticks_ = s;
  vehicle.set_rc_sticks(sticks_);
}

nlohmann::json SimPilot::status() const {
  nlohmann::json j;
  j["phase"] = phase_name(phase_);
  j["active"] = active();
  if (phase_ != Phase::kIdle) {
    nlohmann::json axes = nlohmann::json::array();
    for (PilotAxis a : options_.axes) axes.push_back(to_string(a));
    j["axes"] = axes;
    j["axis"] = phase_ == Phase::kManoeuvre && axis_index_ < options_.axes.size()
                    ? to_string(options_.axes[axis_index_]) : "";
    j["total_s"] = total_s_;
    j["elapsed_s"] = last_ns_ >= started_ns_ ? static_cast<double>(last_ns_ - started_ns_) * 1e-9 : 0.0;
    j["mode"] = to_string(options_.mode);
    j["return_mode"] = to_string(options_.return_mode);
    if (!stop_reason_.empty()) j["stop_reason"] = stop_reason_;
  }
  j["sticks"] = {{"roll", sticks_.roll}, {"pitch", sticks_.pitch}, {"yaw", sticks_.yaw},
                 {"throttle", sticks_.throttle}};
  return j;
}

std::vector<std::string> SimPilot::take_notes() { return std::exchange(notes_, {}); }

std::string handle_pilot_command(const std::string& line, SimPilot& pilot, const TrueState& truth) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  if (!words.empty()) words.erase(words.begin());  // "pilot"
  auto reply = [&](bool ok, const std::string& error = "") {
    nlohmann::json j = pilot.status();
    j["ok"] = ok;
    if (!ok) j["error"] = error;
    return j.dump();
  };
  if (words.empty() || words[0] == "status") return reply(true);
  if (words[0] == "stop") {
    if (!pilot.active()) return reply(false, "pilot stop: no manoeuvre is running");
    pilot.stop("pilot stop command");
    return reply(true);
  }
  if (words[0] == "excite") {
    try {
      const PilotOptions o = parse_pilot_options({words.begin() + 1, words.end()});
      if (auto why = pilot.start(o, truth)) return reply(false, "pilot excite: " + *why);
      return reply(true);
    } catch (const std::exception& e) {
      return reply(false, std::string("pilot excite: ") + e.what());
    }
  }
  return reply(false, "pilot: unknown '" + words[0] + "' (excite [key=value ...], stop, status)");
}

}  // namespace kestrel::sim
