// The flight supervisor of kestreld: turns ground-station commands into what the N1 driver does
// (autopilot tasks, hold, raw attitude setpoints), tracks each command to its end and reports
// acknowledgements. Pure logic: no I/O, no threads, driven by step(now) from the control loop.
//
// Until the position controller lands (issue 5), flight uses the autopilot's own take-off, land
// and go-home tasks and its velocity loop for hold; GOTO is rejected with that reason.
//
// Command life: accepted or rejected at once (rejected says why), then done or failed. A new
// command that moves the vehicle replaces the running one (which ends "failed: superseded").
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "daemon/n1_driver/n1_driver.h"

namespace kestrel::daemon {

enum class CommandKind : uint8_t {
  kNone = 0,
  kTakeOff = 1,
  kLand = 2,
  kHold = 3,
  kGoto = 4,
  kRelease = 5,
  kObtain = 6,
  kGoHome = 7,
  kAbort = 8,
  kAttitude = 9,  // params: roll_rad, pitch_rad, thrust_N, yaw_rate_radps, duration_s
};
const char* command_kind_name(CommandKind k);

enum class CommandState : uint8_t { kAccepted = 1, kRejected = 2, kDone = 3, kFailed = 4 };
const char* command_state_name(CommandState s);

struct CommandRequest {
  uint64_t request_id = 0;
  std::string source;
  CommandKind kind = CommandKind::kNone;
  double target_height_m = 0.0;  // NaN = default
  Eigen::Vector3d position_w_m = Eigen::Vector3d::Constant(0.0);
  double yaw_w_rad = 0.0;
  std::vector<double> params;
};

struct CommandReply {
  uint64_t request_id = 0;
  std::string source;
  CommandKind kind = CommandKind::kNone;
  CommandState state = CommandState::kRejected;
  std::string reason;
  int64_t stamp_ns = 0;
};

struct SupervisorOptions {
  double takeoff_height_m = 1.2;        // the N1 take-off task's height (M100: about 1.2 m)
  double takeoff_height_tolerance_m = 0.2;  // requested heights this close to it are accepted
  double airborne_height_m = 0.8;       // take-off counts as done above this and in air
  int64_t authority_wait_ns = 5'000'000'000;  // a command that needs control waits this long
  int64_t takeoff_timeout_ns = 20'000'000'000;
  int64_t land_timeout_ns = 60'000'000'000;
  double max_attitude_duration_s = 10.0;
  double max_attitude_rad = 0.35;       // raw attitude commands beyond ~20 deg are refused
};

/// The supervisor's current activity, for the status topic.
enum class Activity : uint8_t { kIdle, kTakingOff, kLanding, kGoingHome, kHolding, kAttitude };
const char* activity_name(Activity a);

class Supervisor {
 public:
  Supervisor(SupervisorOptions options, N1Driver& driver);

  /// Queues a command; its replies come out of step() / take_replies().
  void submit(const CommandRequest& request, int64_t now_ns);
  /// Advances the running command and feeds setpoints to the driver.
  void step(int64_t now_ns);
  /// Replies produced since the last call.
  std::vector<CommandReply> take_replies();

  Activity activity() const { return activity_; }
  const char* controller_state() const { return activity_name(activity_); }

 private:
  struct Running {
    CommandRequest request;
    int64_t started_ns = 0;
    bool task_sent = false;
    bool task_started = false;
    double duration_s = 0.0;
  };
  void reply(const CommandRequest& r, CommandState s, std::string reason, int64_t now_ns);
  void start(const CommandRequest& r, int64_t now_ns);
  void finish(CommandState s, std::string reason, int64_t now_ns);
  void step_task(N1Task task, int64_t now_ns);
  bool airborne() const;
  bool on_ground() const;

  SupervisorOptions options_;
  N1Driver& driver_;
  std::optional<Running> running_;
  Activity activity_ = Activity::kIdle;
  std::vector<CommandReply> replies_;
  std::optional<TaskResult> task_result_;
  uint64_t task_epoch_ = 0;
};

}  // namespace kestrel::daemon
