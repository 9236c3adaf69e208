// The N1 autopilot driver of kestreld: pure protocol logic, no I/O, no threads.
//
// The caller owns the serial port and the loop:
//   driver.on_bytes(bytes_read);            // every chunk read from the port
//   auto out = driver.tick(clock.now_ns()); // at least every 2.5 ms (400 Hz) or so
//   port.write_all(out);                    // requests, retransmissions, ACKs, setpoints
// and reads typed telemetry, status and link health through getters.
//
// Connection state machine (status().link):
//   kDisconnected --(start / reacquire delay over)--> kVersion: 00/00 get version, retried; the
//     reply's version name selects the broadcast layout (n1::layout_from_version_name)
//   kVersion --(version ok)--> kActivating: 00/01 with app id, api level, firmware, bundle id;
//     a refusal (code 3: the new app id needs the DJI app once; others) is reported in the status
//     and retried every activation_retry_period_ns
//   kActivating --(code 0)--> kConfiguring: 00/10, items 0-11 at 50 Hz
//   kConfiguring --(ACK and a broadcast)--> kStreaming
//   kStreaming/kConfiguring --(no broadcast for link_loss_timeout_ns)--> kDisconnected
//     (authority reset), then kVersion again after reacquire_delay_ns.
// Authority sub-state while streaming (status().authority):
//   kNoAuthority --(wanted: obtain_control_on_start or request_control())--> kRequesting:
//     01/00 obtain, 500 ms x 2 sends; "in progress" (3) sends the next request at once
//   kRequesting --(2 obtained)--> kInControl;  --(0 refused: remote not in F)--> kRefused
//   kRefused: asks again every authority_retry_period_ns, and at once when the remote's mode
//     switch returns to F while the control device is not the onboard computer (ETH code)
//   kInControl --(02/01 pushed, or the broadcast's control device is not the onboard computer
//     after the grace period)--> kLost, which re-requests like kRefused when reacquire_on_mode_f
//   release_control(): 01/00 release ("in progress" 4 resends) -> kNoAuthority, no re-request.
// Setpoints go out at setpoint_rate_hz (session 0, flag 0x2A or 0x48) only in kInControl and
// only while the last setpoint is younger than setpoint_stale_ns: a stale setpoint stops the
// stream and the N1 holds. send_setpoint_now() sends the current one before its slot (not
// closer than setpoint_min_interval_ns to the previous frame) and re-phases the stream from it.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/time/clock.h"
#include "daemon/n1_driver/n1_driver_options.h"
#include "daemon/n1_driver/setpoint.h"

namespace kestrel::n1 {
struct SendOutcome;
}

namespace kestrel::daemon {

enum class LinkState : uint8_t { kDisconnected, kVersion, kActivating, kConfiguring, kStreaming };
enum class AuthorityState : uint8_t { kNoAuthority, kRequesting, kInControl, kRefused, kLost, kReleasing };
const char* link_state_name(LinkState s);        // "disconnected", "version", ...
const char* authority_state_name(AuthorityState s);  // "no_authority", "requesting", ...

/// Autopilot tasks (01/01).
enum class N1Task : uint8_t { kGoHome = 1, kTakeOff = 4, kLand = 6 };
const char* task_name(N1Task t);
enum class TaskOutcome : uint8_t {
  kStarted,        // ACK 2
  kFailed,         // ACK 1 (or another code, see TaskResult::code)
  kTimeout,        // no ACK after task_sends x task_timeout_ns
  kNotInControl,   // not sent: the driver does not hold control authority
  kBusy,           // not sent: another task request is waiting for its ACK
};
const char* task_outcome_name(TaskOutcome o);
struct TaskResult {
  N1Task task = N1Task::kTakeOff;
  TaskOutcome outcome = TaskOutcome::kFailed;
  uint16_t code = 0;       // the ACK code when one came
  int64_t stamp_ns = 0;    // when the outcome was known (driver clock)
};
using TaskCallback = std::function<void(const TaskResult&)>;

/// The autopilot's broadcast, decoded and converted. Raw N1 frames (n: NED, d: FRD body) and the
/// paper's frames (w: north-west-up world, b: FLU body; common/math/frames.h) side by side.
/// Each group has a `valid` flag: false until the item arrived once; values persist until the next
/// broadcast that carries the item.
struct N1Telemetry {
  int64_t stamp_ns = 0;          // receive time of the last broadcast (driver clock) [ns]
  uint16_t presence = 0;         // items present in the last broadcast
  uint64_t sequence = 0;         // broadcasts decoded so far
  uint16_t broadcast_seq = 0;    // SEQ of the last broadcast frame

  bool time_valid = false;
  uint32_t ticks_400hz = 0;      // autopilot time, ticks of 1/400 s
  uint32_t time_ns = 0;
  uint8_t time_sync_flag = 0;

  bool attitude_valid = false;
  Eigen::Quaterniond q_n_d = Eigen::Quaterniond::Identity();  // FRD body -> NED (as broadcast)
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();  // FLU body -> NWU world
  Eigen::Vector3d euler_w_b_rad = Eigen::Vector3d::Zero();   // ZYX (roll, pitch, yaw) of q_w_b

  bool acceleration_valid = false;
  // As broadcast: units and frame (NED ground or FRD body) as configured in the DJI assistant.
  Eigen::Vector3d acc_raw = Eigen::Vector3d::Zero();
  // The same turned by Rx(pi) as the paper does (into w when raw is NED, into b when it is FRD:
  // the matrix is the same).
  Eigen::Vector3d acc_zup = Eigen::Vector3d::Zero();

  bool velocity_valid = false;
  Eigen::Vector3d v_n_mps = Eigen::Vector3d::Zero();  // NED
  Eigen::Vector3d v_w_mps = Eigen::Vector3d::Zero();  // NWU
  uint8_t velocity_health = 0;

  bool angular_rate_valid = false;
  Eigen::Vector3d w_d_radps = Eigen::Vector3d::Zero();  // FRD body rates
  Eigen::Vector3d w_b_radps = Eigen::Vector3d::Zero();  // FLU body rates (p, -q, -r)

  bool position_valid = false;
  double latitude_rad = 0.0;
  double longitude_rad = 0.0;
  double altitude_m = 0.0;   // barometric altitude
  double height_m = 0.0;     // height above the take-off point (ultrasonic / fused)
  uint8_t position_health = 0;

  bool magnetometer_valid = false;
  int16_t mag_x = 0, mag_y = 0, mag_z = 0;

  bool rc_valid = false;
  int16_t rc_roll = 0, rc_pitch = 0, rc_yaw = 0, rc_throttle = 0, rc_mode = 0, rc_gear = 0;
  bool rc_mode_f = false;    // mode switch in F (8000): API control possible

  bool gimbal_valid = false;
  float gimbal_roll = 0.0f, gimbal_pitch = 0.0f, gimbal_yaw = 0.0f;

  bool flight_status_valid = false;
  uint8_t flight_status = 0;   // 1 standby, 2 take-off, 3 in air, 4 landing, 5 landed

  bool battery_valid = false;
  uint8_t battery_pct = 0;

  bool control_info_valid = false;
  uint8_t control_mode = 0;
  uint8_t control_device = 0;  // 0 remote, 1 mobile app, 2 onboard computer
};

/// Link health (rates over health_window_ns, counters since construction).
struct N1LinkHealth {
  double broadcast_rate_hz = 0.0;
  double setpoint_rate_hz = 0.0;      // movement-control frames sent
  uint64_t frames_ok = 0;             // valid frames decoded
  uint64_t frames_sent = 0;           // frames returned by tick() (requests, resends, ACKs, setpoints)
  uint64_t broadcasts = 0;
  uint64_t crc16_errors = 0;
  uint64_t crc32_errors = 0;
  uint64_t invalid_headers = 0;       // incl. oversize frames
  uint64_t discarded_bytes = 0;
  uint64_t undecodable_frames = 0;    // valid CRCs but a payload that does not parse
  uint64_t unexpected_frames = 0;     // ACKs nobody waits for, unknown commands
  uint64_t broadcast_gaps = 0;        // missed broadcast slots, from the 400 Hz tick
  uint64_t retransmissions = 0;
  uint64_t timeouts = 0;              // requests that ran out of sends
  uint64_t setpoints_sent = 0;
  uint64_t setpoints_clamped = 0;     // setpoints that hit a limit
  uint64_t setpoints_rejected = 0;    // non-finite setpoints refused
  uint64_t setpoints_stale = 0;       // stream slots skipped because the setpoint was stale
  uint64_t link_losses = 0;
  uint64_t authority_losses = 0;
  uint64_t rx_bytes = 0;              // bytes given to on_bytes()
  uint64_t tx_bytes = 0;              // bytes returned by tick()
  int64_t last_broadcast_age_ns = -1; // at the last tick; -1 before any broadcast
  int64_t last_frame_age_ns = -1;
};

/// State for the status topic.
struct N1Status {
  LinkState link = LinkState::kDisconnected;
  AuthorityState authority = AuthorityState::kNoAuthority;
  std::string text;                   // one line: state and the last event, e.g.
                                      // "streaming, in_control: in control"
  std::string last_error;             // the last error event (refusal, timeout, loss); "" if none
  std::string version_name;           // from the version reply
  uint32_t firmware_version = 0;      // parsed from it
  std::string layout;                 // broadcast layout in use
  std::optional<uint16_t> activation_code;  // last activation ACK code
  std::optional<uint16_t> authority_code;   // last control-authority ACK code
  int64_t link_state_since_ns = 0;
  int64_t authority_state_since_ns = 0;
  bool want_control = false;
  bool setpoint_fresh = false;        // the stream is running
};

class N1Driver {
 public:
  /// Validates the options (throws std::invalid_argument). `clock` stamps received telemetry and
  /// setpoints; it must outlive the driver.
  N1Driver(N1DriverOptions options, const time::Clock& clock);
  ~N1Driver();
  N1Driver(const N1Driver&) = delete;
  N1Driver& operator=(const N1Driver&) = delete;

  /// Feeds bytes received from the autopilot (any chunking).
  void on_bytes(std::span<const uint8_t> bytes);
  /// Advances timers to `now_ns` and returns the bytes to write now (possibly none): handshake
  /// requests, retransmissions, ACKs owed to the autopilot, the setpoint stream.
  std::vector<uint8_t> tick(int64_t now_ns);
  /// The next time tick() has something scheduled (for a sleeping loop); at most 20 ms ahead.
  int64_t next_deadline_ns() const;

  // --- setpoints (stamped with the clock; the latest one of either kind is streamed) ---
  /// Attitude/thrust in the paper's body frame. False (and counted) if a value is not finite.
  bool set_attitude_setpoint(const AttitudeThrustSetpoint& sp);
  /// Same with the thrust given per unit mass [m/s^2], converted with vehicle_mass_kg.
  bool set_attitude_setpoint_mass_normalised(double roll_rad, double pitch_rad, double thrust_mps2,
                                             double yaw_rate_radps);
  /// Velocity in the world frame (north-west-up) and yaw rate, sent with flag 0x48 (hold: zeros).
  bool set_velocity_setpoint(const VelocitySetpoint& sp);
  /// Stops the stream at once (the N1 holds).
  void clear_setpoint();
  /// The current setpoint holds new information (a control step on a fresh camera pose): the
  /// next tick() writes it at once, at least setpoint_min_interval after the previous frame, and
  /// the stream continues one period after it. No effect while the stream does not run.
  void send_setpoint_now();

  // --- authority and tasks ---
  /// Asks for control authority (and keeps wanting it: re-requests per the state machine).
  void request_control();
  /// Releases control authority and stops wanting it.
  void release_control();
  /// Sends a task request (01/01). The callback runs once, from on_bytes() or tick() (or at once
  /// for kNotInControl / kBusy). Returns false when it was not sent.
  bool request_task(N1Task task, TaskCallback callback);

  // --- state ---
  const N1Telemetry& telemetry() const { return telemetry_; }
  const N1Status& status() const { return status_; }
  const N1LinkHealth& link_health() const { return health_; }
  LinkState link_state() const { return status_.link; }
  AuthorityState authority_state() const { return status_.authority; }
  bool in_control() const { return status_.authority == AuthorityState::kInControl; }
  /// The last movement command sent (wire units), if any.
  const std::optional<MovementCommand>& last_command() const { return last_command_; }
  const N1DriverOptions& options() const { return options_; }

 private:
  struct Impl;
  void handle_broadcast(std::span<const uint8_t> data, uint16_t seq, int64_t now);
  void handle_authority_lost(int64_t now);
  void enter_link(LinkState s, int64_t now);
  void enter_streaming(int64_t now);
  void lose_link(int64_t now, const std::string& why);
  void step_link(int64_t now);
  void step_authority(int64_t now);
  void step_setpoints(int64_t now, std::vector<uint8_t>& out);
  void send_authority_request(bool obtain, int64_t now);
  void on_version_reply(const n1::SendOutcome& o, uint64_t epoch);
  void on_activation_reply(const n1::SendOutcome& o, uint64_t epoch);
  void on_frequency_reply(const n1::SendOutcome& o, uint64_t epoch);
  void on_authority_reply(const n1::SendOutcome& o, uint64_t epoch, bool obtain);
  void deliver_task_results();
  void update_health_counters();
  void refresh_status_text();

  std::unique_ptr<Impl> impl_;
  N1DriverOptions options_;
  const time::Clock& clock_;
  N1Telemetry telemetry_;
  N1Status status_;
  N1LinkHealth health_;
  std::optional<MovementCommand> last_command_;
};

}  // namespace kestrel::daemon
