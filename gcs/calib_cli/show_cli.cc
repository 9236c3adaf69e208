#include "gcs/calib_cli/show_cli.h"

#include <sys/stat.h>

#include <cmath>
#include <ctime>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "daemon/calibration/calibration_age.h"
#include "daemon/calibration/vehicle_params.h"
#include "daemon/flight/actuator_calibration.h"
#include "gcs/client/exit_codes.h"

namespace kestrel::gcs {
namespace {

int64_t file_mtime_s(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error(path + ": cannot be read");
  return static_cast<int64_t>(st.st_mtime);
}

nlohmann::json values_json(const flight::ActuatorCalibration& c) {
  return {{"version", c.version},
          {"date", c.date},
          {"procedure", c.procedure},
          {"trim_roll_deg", c.trim_roll_deg},
          {"trim_pitch_deg", c.trim_pitch_deg},
          {"attitude_scale_roll", c.attitude_scale_roll},
          {"attitude_scale_pitch", c.attitude_scale_pitch},
          {"dead_zone_roll_pitch_deg", c.dead_zone_roll_pitch_deg},
          {"dead_zone_yaw_rate_degps", c.dead_zone_yaw_rate_degps},
          {"dead_zone_thrust_pct", c.dead_zone_thrust_pct},
          {"thrust_neutral_pct", c.thrust_neutral_pct}};
}

}  // namespace

nlohmann::json calibration_report(const CalibShowArgs& args, int64_t now_s) {
  const flight::ActuatorCalibration c = flight::load_actuator_calibration(args.calibration);
  nlohmann::json j;
  j["calibration_file"] = args.calibration;
  j["current"] = values_json(c);
  nlohmann::json history = nlohmann::json::array();
  for (const flight::ActuatorCalibration& h : c.history) history.push_back(values_json(h));
  j["history"] = history;
  nlohmann::json advice = nlohmann::json::array();
  calibration::CalibrationAgeOptions age_options;
  age_options.max_age_days = args.max_age_days;
  age_options.require_procedure = true;  // shipped or hand-made values: redo before autonomous flight
  const int64_t cal_mtime_s = file_mtime_s(args.calibration);
  std::optional<int64_t> params_mtime_s;
  if (!args.params.empty()) params_mtime_s = file_mtime_s(args.params);
  const std::vector<std::string> problems =
      calibration::calibration_problems(c, cal_mtime_s, params_mtime_s, now_s, age_options);
  const bool stale = !problems.empty();
  for (const std::string& p : problems) advice.push_back(p);
  j["age_days"] = calibration::actuator_calibration_age_days(c, cal_mtime_s, now_s);
  advice.push_back("after moving the payload or the battery (the centre of gravity): redo kestrel calib trim");
  advice.push_back("after changing the payload mass or the battery type: redo kestrel calib excite + "
                   "kestrel calib sysid (hover throttle, thrust map)");
  if (!args.params.empty()) {
    const calibration::VehicleParams p = calibration::load_vehicle_params(args.params);
    j["vehicle_params"] = {{"file", args.params},
                           {"age_days", static_cast<double>(now_s - *params_mtime_s) / 86400.0},
                           {"applied", p.describe()}};
  }
  j["stale"] = stale;
  j["max_age_days"] = args.max_age_days;
  j["advice"] = advice;
  return j;
}

int run_calib_show(const CalibShowArgs& args, std::ostream& out, std::ostream& err) {
  nlohmann::json j;
  try {
    j = calibration_report(args, static_cast<int64_t>(std::time(nullptr)));
  } catch (const std::exception& e) {
    err << "kestrel calib show: " << e.what() << "\n";
    return kExitFailure;
  }
  if (args.json) {
    out << j.dump(2) << "\n";
    return kExitOk;
  }
  auto row = [&](const nlohmann::json& v) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(3) << "trim roll " << v["trim_roll_deg"].get<double>() << " pitch "
      << v["trim_pitch_deg"].get<double>() << " deg; dead zone roll/pitch "
      << v["dead_zone_roll_pitch_deg"].get<double>() << " deg, yaw rate "
      << v["dead_zone_yaw_rate_degps"].get<double>() << " deg/s, thrust " << v["dead_zone_thrust_pct"].get<double>()
      << " %; hover throttle " << v["thrust_neutral_pct"].get<double>() << " %";
    return s.str();
  };
  auto origin = [](const nlohmann::json& v) {
    const std::string proc = v["procedure"], date = v["date"];
    return "version " + std::to_string(v["version"].get<int>()) + ", " + (date.empty() ? "undated" : date) +
           ", " + (proc.empty() ? "not written by a procedure" : proc);
  };
  out << "Calibration " << args.calibration << " (" << origin(j["current"]) << "):\n  " << row(j["current"])
      << "\n";
  out << std::fixed << std::setprecision(1) << "  age " << j["age_days"].get<double>() << " days (limit "
      << args.max_age_days << ")\n";
  if (!j["history"].empty()) {
    out << "History (newest first):\n";
    for (const nlohmann::json& h : j["history"]) out << "  " << origin(h) << ": " << row(h) << "\n";
  }
  if (j.contains("vehicle_params")) {
    out << "Identified model: " << j["vehicle_params"]["applied"].get<std::string>() << " (age "
        << j["vehicle_params"]["age_days"].get<double>() << " days)\n";
  }
  out << (j["stale"].get<bool>() ? "STALE: redo before autonomous flight.\n" : "Current.\n");
  for (const nlohmann::json& a : j["advice"]) out << "  - " << a.get<std::string>() << "\n";
  return kExitOk;
}

}  // namespace kestrel::gcs
