// Is the vehicle's calibration current? The age of the actuator calibration (trim, dead zones:
// from the date its procedure wrote) and of the identified vehicle model (kestrel calib sysid -o:
// the file's modification time), against a limit; and, when required, that the calibration was
// written by a procedure at all (shipped or hand-made values have no date: their file time says
// when they were copied, not measured). Shared by kestreld's pre-arm check (autonomous
// flight refused while something is stale: `kestrel preflight` says which) and `kestrel calib
// show`. Pure: the caller passes the files' times and the present time.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daemon/flight/actuator_calibration.h"

namespace kestrel::calibration {

struct CalibrationAgeOptions {
  double max_age_days = 90.0;      // older is stale; <= 0: no age limit
  bool require_procedure = false;  // shipped or hand-made values (version 0) count as stale
};

/// "2026-12-15T00:00:00Z" (what the procedures write) as UNIX seconds; -1 when not in that form.
int64_t parse_utc_date(const std::string& date);

/// Days since the calibration was written: its date if a procedure wrote one, else `file_mtime_s`.
double actuator_calibration_age_days(const flight::ActuatorCalibration& c, int64_t file_mtime_s,
                                     int64_t now_s);

/// What is stale, one sentence each saying which calibration and what to run; empty = current.
/// `params_mtime_s`: the identified model's file time, if kestreld flies one.
std::vector<std::string> calibration_problems(const flight::ActuatorCalibration& c, int64_t file_mtime_s,
                                              std::optional<int64_t> params_mtime_s, int64_t now_s,
                                              const CalibrationAgeOptions& options);

}  // namespace kestrel::calibration
