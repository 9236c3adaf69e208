// `kestrel calib sysid LOG... [--validate LOG] [-o params.yaml] [--json]`: batch system
// identification (calib/sysid) from recorded flights, fit quality per axis, the parameter file.
//
// Inputs, by extension:
//  - .mcap: the N1 broadcast (topic ".../autopilot/state", kestrel_msgs/AutopilotState) and the
//    setpoints kestreld sent to the N1 (".../control/n1_setpoint", kestrel_msgs/N1Setpoint), both
//    on their header stamps (the daemon's clock). A log gives up to two tables:
//    * the spans its setpoints cover with the remote in F (`kestrel calib excite`): every
//      known-unit fit: roll/pitch command against attitude (first and second order), yaw-rate
//      command against the yaw rate, throttle against the vertical acceleration (from the
//      broadcast's specific force and attitude; with --mass);
//    * the spans with the remote in A (`kestrel calib excite --remote`, a pilot's manual flight):
//      the sticks (rc_roll, rc_pitch, rc_yaw, in the broadcast's +-10000 unless
//      --stick-neutral/--stick-half-range; interpolated, as the broadcast samples them) against
//      attitude and yaw rate. Given with a known-unit log (VAF >= 90 %), the stick scale: the
//      attitude (and yaw rate) per full stick through the fitted attitude model; alone, that
//      times the N1's gain (not separable).
//  - .csv: a header row and uniformly sampled rows; column t_s and any of the pairs
//    roll_cmd_rad,roll_rad  pitch_cmd_rad,pitch_rad  yaw_rate_cmd_radps,yaw_rate_radps
//    rc_roll,rc_pitch (with roll_rad/pitch_rad)  throttle_pct,a_up_mps2,tilt_cos (with --mass).
// Each fit takes every table that holds its columns, one after the other (the model restarts at
// each table's start from the measured state); tables of one fit must share a sample period.
//
// Exit codes: 0 identified (and written); 1 a file cannot be read or holds too little; 2 usage.
#pragma once

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace kestrel::gcs {

struct SysidArgs {
  std::vector<std::string> logs;
  std::string validate_log;
  std::string out_path;
  double mass_kg = 0.0;            // needed for the thrust map
  double stick_neutral = -1.0;     // <0: 1024 for CSV, 0 for MCAP
  double stick_half_range = -1.0;  // <0: 660 for CSV, 10000 for MCAP
  bool dead_time = true;           // first-order fits with a dead time
  bool json = false;
  std::string report_dir;          // measured vs model plots (gnuplot), "" = none
};

/// Columns of a recording, resampled to a uniform `dt_s` ("t_s" excluded).
struct SysidTable {
  double dt_s = 0.0;
  std::map<std::string, std::vector<double>> columns;
  bool from_mcap = false;
  std::vector<int> restarts;  // rows after a gap in the log (the models restart there)
  int gaps = 0;               // gaps found (lost samples of the recording)
};

/// Reads a CSV (see above); throws std::runtime_error naming the file and line.
SysidTable read_sysid_csv(const std::string& path);
/// Reads the autopilot/state topic of an MCAP log; throws std::runtime_error naming the file.
SysidTable read_sysid_mcap(const std::string& path);
SysidTable read_sysid_input(const std::string& path);
/// An MCAP log's tables: the spans under onboard setpoints (if any) and the spans with the remote
/// in A (if any), in that order; throws when it has neither.
std::vector<SysidTable> read_sysid_mcap_tables(const std::string& path);
/// A CSV's table, or an MCAP's tables.
std::vector<SysidTable> read_sysid_inputs(const std::string& path);

int run_sysid(const SysidArgs& args, std::ostream& out, std::ostream& err);

}  // namespace kestrel::gcs
