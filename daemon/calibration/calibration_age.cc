#include "daemon/calibration/calibration_age.h"

#include <ctime>
#include <iomanip>
#include <sstream>

namespace kestrel::calibration {
namespace {
std::string days(double d) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << d;
  return s.str();
}
}  // namespace

int64_t parse_utc_date(const std::string& date) {
  std::tm tm{};
  std::istringstream in(date);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%S");
  if (in.fail()) return -1;
  return static_cast<int64_t>(timegm(&tm));
}

double actuator_calibration_age_days(const flight::ActuatorCalibration& c, int64_t file_mtime_s, int64_t now_s) {
  const int64_t written_s = parse_utc_date(c.date);
  return static_cast<double>(now_s - (written_s >= 0 ? written_s : file_mtime_s)) / 86400.0;
}

std::vector<std::string> calibration_problems(const flight::ActuatorCalibration& c, int64_t file_mtime_s,
                                              std::optional<int64_t> params_mtime_s, int64_t now_s,
                                              const CalibrationAgeOptions& o) {
  std::vector<std::string> out;
  const bool by_procedure = c.version > 0 && !c.procedure.empty();
  if (o.require_procedure && !by_procedure) {
    out.push_back("actuator calibration " + c.source +
                  " was never written by a procedure (shipped or hand-made values): run kestrel calib trim "
                  "and kestrel calib deadzone");
  }
  // The age limit applies to what a procedure dated; shipped or hand-made values have no date
  // (their file time says when they were copied, not measured): require_procedure decides them.
  const double age = actuator_calibration_age_days(c, file_mtime_s, now_s);
  if (o.max_age_days > 0.0 && parse_utc_date(c.date) >= 0 && age > o.max_age_days) {
    out.push_back("actuator calibration " + c.source + " is " + days(age) + " days old (written " + c.date +
                  (c.procedure.empty() ? std::string() : " by " + c.procedure) + ") > " +
                  days(o.max_age_days) + " days: redo kestrel calib trim");
  }
  if (params_mtime_s && o.max_age_days > 0.0) {
    const double p_age = static_cast<double>(now_s - *params_mtime_s) / 86400.0;
    if (p_age > o.max_age_days) {
      out.push_back("identified vehicle model is " + days(p_age) + " days old > " + days(o.max_age_days) +
                    " days: fly kestrel calib excite and run kestrel calib sysid again");
    }
  }
  return out;
}

}  // namespace kestrel::calibration
