#include "sim/app/control_commands.h"

#include <cmath>
#include <sstream>
#include <vector>

namespace kestrel::sim {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;

nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
Eigen::Vector3d ned(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }

std::string error(const std::string& what) {
  return nlohmann::json{{"ok", false}, {"error", what}}.dump();
}
}  // namespace

nlohmann::json status_json(const SimVehicle& vehicle, const N1Emulator* emulator,
                           const SimRunInfo& info) {
  const TrueState t = vehicle.truth();
  nlohmann::json j;
  j["ok"] = true;
  j["vehicle"] = info.vehicle;
  j["scenario"] = vehicle.scenario().name;
  j["seed"] = vehicle.scenario().seed;
  j["clock"] = info.clock;
  j["pty"] = info.pty_path;
  j["pty_link"] = info.link_path;
  j["t_ns"] = t.t_ns;
  j["sim_time_s"] = static_cast<double>(t.tick_400hz) * SimVehicle::kStepS;
  j["tick_400hz"] = t.tick_400hz;
  j["real_time_factor"] = info.real_time_factor;
  j["position_w_m"] = vec(t.p_w_b_m);
  j["velocity_w_mps"] = vec(t.v_w_b_mps);
  j["acceleration_w_mps2"] = vec(t.a_w_mps2);
  j["attitude"] = {{"roll_deg", t.roll_rad * kRadToDeg},
                   {"pitch_deg", t.pitch_rad * kRadToDeg},
                   {"yaw_deg", t.yaw_rad * kRadToDeg},
                   {"q_w_b_wxyz", {t.q_w_b.w(), t.q_w_b.x(), t.q_w_b.y(), t.q_w_b.z()}}};
  j["angular_rate_b_radps"] = vec(t.w_b_radps);
  // The same in the N1's frames (NED, FRD): roll = roll, pitch = -pitch, yaw = -yaw.
  j["ned"] = {{"position_n_m", vec(ned(t.p_w_b_m))},
              {"velocity_n_mps", vec(ned(t.v_w_b_mps))},
              {"roll_deg", t.roll_rad * kRadToDeg},
              {"pitch_deg", -t.pitch_rad * kRadToDeg},
              {"yaw_deg", -t.yaw_rad * kRadToDeg}};
  j["thrust_N"] = t.thrust_N;
  j["thrust_target_N"] = t.thrust_target_N;
  j["battery"] = {{"percent", t.battery_pct}, {"voltage_V", t.battery_V}, {"current_A", t.battery_A}};
  j["wind"] = {{"preset", t.wind_preset}, {"w_mps", vec(t.wind_w_mps)}};
  j["flight_status"] = static_cast<int>(t.flight_status);
  j["motors_on"] = t.motors_on;
  j["on_ground"] = t.on_ground;
  j["mode_switch"] = to_string(t.mode_switch);
  j["onboard_in_control"] = t.onboard_in_control;
  j["activity"] = t.activity;
  const RcSticks& rc = vehicle.flight_controller().rc_sticks();
  j["rc"] = {{"roll", rc.roll}, {"pitch", rc.pitch}, {"yaw", rc.yaw}, {"throttle", rc.throttle}};
  if (emulator != nullptr) {
    const N1EmulatorCounters& c = emulator->counters();
    j["n1"] = {{"activated", emulator->activated()},
               {"frames_in", c.frames_in},
               {"acks_sent", c.acks_sent},
               {"broadcasts_sent", c.broadcasts_sent},
               {"setpoints_applied", c.setpoints_applied},
               {"setpoints_ignored", c.setpoints_ignored},
               {"authority_lost_pushes", c.authority_lost_pushes},
               {"tasks_started", c.tasks_started},
               {"crc16_errors", c.decoder.crc16_errors},
               {"crc32_errors", c.decoder.crc32_errors}};
  }
  return j;
}

std::string handle_control_command(const std::string& line, SimVehicle& vehicle,
                                   const N1Emulator* emulator, SimRunInfo& info) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  if (words.empty()) return error("empty command");
  const std::string& cmd = words[0];
  if (cmd == "status") return status_json(vehicle, emulator, info).dump();
  if (cmd == "mode") {
    if (words.size() != 2) return error("usage: mode F|P|A");
    try {
      vehicle.set_mode_switch(parse_mode_switch(words[1]));
    } catch (const std::invalid_argument& e) {
      return error(e.what());
    }
    return nlohmann::json{{"ok", true},
                          {"mode_switch", to_string(vehicle.mode_switch())},
                          {"onboard_in_control", vehicle.onboard_in_control()}}
        .dump();
  }
  if (cmd == "wind") {
    if (words.size() != 2) return error("usage: wind none|calm|fan|outdoor");
    try {
      if (words[1] == "custom") throw std::invalid_argument("custom wind needs a scenario file");
      vehicle.set_wind(wind_preset(words[1]));
    } catch (const std::invalid_argument& e) {
      return error(e.what());
    }
    return nlohmann::json{{"ok", true}, {"wind", words[1]}}.dump();
  }
  if (cmd == "rc") {
    if (words.size() != 5) return error("usage: rc ROLL PITCH YAW THROTTLE (each -1..1)");
    double v[4];
    for (int i = 0; i < 4; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(words[static_cast<size_t>(i) + 1].c_str(), &end);
      if (end == words[static_cast<size_t>(i) + 1].c_str() || *end != '\0' || !(std::abs(v[i]) <= 1.0)) {
        return error("rc: '" + words[static_cast<size_t>(i) + 1] + "' is not a number in -1..1");
      }
    }
    vehicle.set_rc_sticks({v[0], v[1], v[2], v[3]});
    return nlohmann::json{{"ok", true}}.dump();
  }
  if (cmd == "config") return nlohmann::json{{"ok", true}, {"yaml", vehicle.scenario().to_yaml()}}.dump();
  if (cmd == "quit") {
    info.stop_requested = true;
    return nlohmann::json{{"ok", true}}.dump();
  }
  if (cmd == "help") {
    return nlohmann::json{{"ok", true},
                          {"commands", {"status", "mode F|P|A", "wind none|calm|fan|outdoor",
                                        "rc ROLL PITCH YAW THROTTLE", "config", "quit", "help",
                                        "fault KIND key=value ... | fault list (sim/faults/fault.h)",
                                        "pilot excite [key=value ...] | pilot stop | pilot status (sim/pilot/pilot.h)"}}}
        .dump();
  }
  return error("unknown command '" + cmd + "' (status, mode, wind, rc, config, fault, pilot, quit, help)");
}

}  // namespace kestrel::sim
