// `kestrel sim`: runs the simulated vehicle locally, kestrel-sim (the M100 and its N1 over a pty)
// and kestreld (the onboard daemon) from the folder of the kestrel program, connected by the pty
// link that kestrel-sim creates:
//   kestrel-sim --pty-link <run>/n1 --vehicle V [--scenario F] [--seed N] [--lockstep <shm>]
//   kestreld    --n1-port <run>/n1  --vehicle V [--lockstep <shm>]
//               --authorized-keys <run>/authorized_keys [--allow-goal-pose]
// where <run> is a fresh /tmp/kestrel-<V>-XXXXXX folder (also holding the children's logs when
// asked) and <shm> is /dev/shm/kestrel-<V>-<pid>.lockstep.
// Authentication stays on in the simulator (daemon/app/command_gate.h): the runner pairs this
// user's ground-station key with the simulated vehicle (creating the key on first use, as
// `kestrel pair keygen` would), so every `kestrel` of this user, and CommandClient in process,
// flies it; rviz2's unsigned goal_pose is accepted too, as a simulator is for playing with it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gcs/client/process.h"

namespace kestrel::gcs {

struct SimOptions {
  std::string vehicle = "m100";
  std::string scenario;  // "" = the simulator's default
  std::optional<std::uint64_t> seed;
  bool lockstep = false;
  double lockstep_max_speed = 0;     // lockstep: cap on simulated s per wall s (0: none)
  std::string bin_dir;            // "" = the folder of this executable
  bool log_to_files = false;      // children's output to <run>/<name>.log instead of ours
  double start_timeout_s = 10.0;  // for the pty link (and lockstep file) to appear
  double stop_grace_s = 5.0;      // SIGINT -> SIGKILL
  std::vector<std::string> daemon_args;  // more kestreld options, e.g. {"--odometry", "sim-truth"}
  std::vector<std::string> sim_args;     // more kestrel-sim options
  // kestrel-sim --nice: the stand-in hardware yields the CPU to the daemon (whose latency is
  // measured) when they share a machine. 0 by default: a nicer simulator also yields to every
  // other program, and in lockstep the whole flight then waits for it.
  int sim_nice = 0;
  bool pair_local_key = true;   // authorize this user's key (false: an unpaired vehicle, for tests)
  bool allow_goal_pose = true;  // kestreld --allow-goal-pose

  // Empty if valid, else the reason (vehicle name, missing scenario file, timeouts).
  std::optional<std::string> validate() const;
};

class SimRunner {
 public:
  explicit SimRunner(SimOptions options);
  ~SimRunner();  // stops the children

  // Starts kestrel-sim, waits for its pty link, starts kestreld. Throws std::runtime_error with the
  // reason (program missing, died at start, no pty link in time).
  void start();
  // Empty while both run; else which one died and how ("kestreld exited with status 1; log: ...").
  std::optional<std::string> check();
  // Stops kestreld then kestrel-sim (SIGINT, grace, SIGKILL). Returns a note per child that had to
  // be killed or had failed, empty when both stopped cleanly.
  std::vector<std::string> stop();
  // kestreld's pid (0 when not running), and a fresh kestreld with the same command line after the
  // old one ended (e.g. was killed): tests of a daemon crash mid-flight.
  pid_t daemon_pid() const;
  pid_t sim_pid() const;  // kestrel-sim's (0 when not running)
  void restart_daemon();

  const std::string& run_dir() const { return run_dir_; }
  const std::string& pty_link() const { return pty_link_; }
  const std::string& lockstep_path() const { return lockstep_path_; }
  const std::string& authorized_keys_path() const { return authorized_keys_path_; }
  // Fingerprint of the key paired at start(), "" if none.
  const std::string& paired_key() const { return paired_key_; }
  std::vector<std::string> sim_command() const;
  std::vector<std::string> daemon_command() const;

 private:
  std::string log_path(const std::string& name) const;

  SimOptions opt_;
  std::string run_dir_;
  std::string pty_link_;
  std::string lockstep_path_;
  std::string authorized_keys_path_;
  std::string paired_key_;
  std::unique_ptr<ChildProcess> sim_;
  std::unique_ptr<ChildProcess> daemon_;
  int daemon_restarts_ = 0;
};

}  // namespace kestrel::gcs
