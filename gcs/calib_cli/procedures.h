// The guided calibration procedures of the ground station, over DDS against kestreld (commands of
// kind KIND_CALIBRATION, daemon/calibration/calibration_service.h, and the vehicle's status):
//
//   kestrel calib trim      [--vehicle V] [--hover-s 20] [--min-battery 30] [--yes] [--json]
//   kestrel calib deadzone  [--vehicle V] [--axes roll,pitch,yaw_rate,thrust] [--force-real] ...
//   kestrel calib excite    [--vehicle V] [--axes ...] [--chirp-s 10]   (fly while `kestrel record`
//                           runs; then `kestrel calib sysid LOG.mcap`)
//
// Each is step by step: what it will do and what the user must do, its progress, the result, and a
// confirmation before anything is written (--yes answers it; --json prints one JSON object and no
// questions are asked without --yes: the answer is then "no"). Ctrl-C at any point: the procedure
// restores the calibration in use to the vehicle's file (revert), commands a hold, and exits 130;
// the file is written only after the confirmation, so it is untouched.
//
// Trim: with the position controller holding a point, the mean roll/pitch command sent to the N1
// (compensated) is the command that balances the vehicle when the measured tilt is ~0; the N1
// settles at gain * command + trim_tilt, so the trim in command degrees (the file's unit) is
//   T = tilt / gain - command  ~=  tilt - command   (gain ~ 1; tilt ~ 0 in a hover, so the
//   approximation costs < 0.05 * tilt),
// with the standard deviation of the mean from block means. Verified by a second hover with T in
// use: the re-estimate must agree within max(3 sigma, 0.1 deg), and the controller's own
// (uncompensated) roll/pitch must be near zero.
//
// Dead zone (hardware-in-the-loop only: refused unless the vehicle's odometry is the simulator's
// ground truth, or --force-real): per axis, doublets of raw commands about the neutral; inside the
// dead zone both halves act as the neutral and the velocity changes of the halves are equal, outside
// they differ by ~ slope * amplitude. A first doublet at the largest amplitude gives the slope, then
// a bisection on "moved = |metric| > slope * amplitude / 2" narrows the edge to max / 2^iterations.
// Metrics: roll, pitch: horizontal velocity change (heading frame y, x); thrust: vertical; yaw
// rate: the mean yaw rate of each half.
//
// Exit codes: 0 done (written, or flown for excite); 1 failed (precondition, verification,
// rejected); 2 usage; 3 no vehicle / timeout; 6 declined (nothing written); 130 interrupted.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace kestrel::gcs {

inline constexpr int kExitDeclined = 6;

struct ProcedureArgs {
  std::string vehicle = "m100";
  bool yes = false;
  bool json = false;
  double min_battery_pct = 30.0;
  double timeout_s = 60.0;  // for the vehicle and each operation beyond its own duration
};

struct TrimArgs {
  ProcedureArgs common;
  double hover_s = 20.0;
  double settle_s = 4.0;  // after a change, before measuring
};

struct DeadzoneArgs {
  ProcedureArgs common;
  std::vector<std::string> axes{"roll", "pitch", "yaw_rate", "thrust"};
  bool force_real = false;
  int iterations = 7;
  double half_width_s = 0.8;  // measured: 0.5 s halves leave the 1.25 deg edge within the noise
  double settle_s = 3.0;
  double max_roll_pitch_deg = 4.0, max_yaw_rate_degps = 15.0, max_thrust_pct = 6.0;
};

struct ExciteArgs {
  ProcedureArgs common;
  std::vector<std::string> axes{"roll", "pitch", "yaw_rate", "thrust"};
  double roll_pitch_deg = 5.0, yaw_rate_degps = 30.0, thrust_pct = 4.0;
  double chirp_s = 10.0;
  double settle_s = 2.0;
  // --remote: the manual-style flight on the remote's sticks in A (run_excite_remote).
  bool remote = false;
  bool sim_pilot = false;         // kestrel-sim's simulated pilot flies it (control socket)
  std::string sim_control;        // its socket; "" = /tmp/kestrel-<vehicle>-sim.sock
  double stick_amplitude = 0.25;  // fraction of full stick (the simulated pilot's)
  double remote_timeout_s = 600.0;
};

int run_trim(const TrimArgs& args, std::istream& in, std::ostream& out, std::ostream& err);
int run_deadzone(const DeadzoneArgs& args, std::istream& in, std::ostream& out, std::ostream& err);
int run_excite(const ExciteArgs& args, std::ostream& out, std::ostream& err);
/// `calib excite --remote [--sim-pilot]`: preconditions, the switch to A, the manoeuvres on the
/// sticks (a person, or kestrel-sim's pilot), the switch back; exit 0 when flown.
int run_excite_remote(const ExciteArgs& args, std::ostream& out, std::ostream& err);

/// Registers `trim`, `deadzone` and `excite` on the `calib` subcommand.
class ProcedureCommands {
 public:
  explicit ProcedureCommands(CLI::App& calib);
  /// The exit code when one of them was given.
  bool parsed() const;
  int run() const;

 private:
  CLI::App* trim_cmd_ = nullptr;
  CLI::App* deadzone_cmd_ = nullptr;
  CLI::App* excite_cmd_ = nullptr;
  TrimArgs trim_;
  DeadzoneArgs deadzone_;
  ExciteArgs excite_;
};

}  // namespace kestrel::gcs
