// kestreld: the onboard daemon. Opens the N1 serial link, runs the driver and the supervisor in
// one control loop, and bridges telemetry and commands to DDS. The same program flies the vehicle
// and the simulator: only the device path (and, for the simulator, an optional lockstep clock)
// differ.
#include <sys/stat.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/msgs/topics.h"
#include "common/time/clock.h"
#include "common/math/so3.h"
#include "common/time/lockstep.h"
#include "common/auth/command_auth.h"
#include "daemon/app/command_gate.h"
#include "daemon/app/dds_bridge.h"
#include "daemon/app/setpoint_publisher.h"
#include "daemon/calibration/calibration_age.h"
#include "daemon/calibration/calibration_service.h"
#include "daemon/calibration/vehicle_params.h"
#include "daemon/control/disturbance_observer.h"
#include "daemon/control/nmpc_options.h"
#include "daemon/flight/latency_window.h"
#include "daemon/flight/position_controller.h"
#include "daemon/flight/sim_truth_odometry.h"
#include "daemon/flight_log/onboard_log.h"
#include "daemon/app/vi_sensor_node.h"
#include "daemon/app/estimation_node.h"
#include "daemon/app/estimation_replay.h"
#include "daemon/mission/mission_executor.h"
#include "daemon/n1_driver/n1_driver.h"
#include "daemon/n1_driver/n1_driver_options.h"
#include "daemon/safety/safety_stage.h"
#include "daemon/serial/serial_port.h"
#include "daemon/supervisor/supervisor.h"

namespace {

// The file's modification time (UNIX s); 0 when it cannot be read (then it counts as old).
int64_t file_mtime_s(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<int64_t>(st.st_mtime) : 0;
}

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

using kestrel::time::kNsPerMs;
using kestrel::time::kNsPerS;

constexpr int64_t kStatusPeriodNs = 500 * kNsPerMs;   // status and link health at 2 Hz
constexpr int64_t kBarrierTimeoutNs = 2 * kNsPerS;    // lockstep: wait for the sim's bytes

struct Args {
  std::string n1_port;
  std::string vehicle{kestrel::msgs::kDefaultVehicle};
  std::string lockstep;
  std::string n1_config;
  int baud = 921600;
  // Position control (daemon/flight): the odometry source and the controller's files.
  std::string odometry = "none";  // none | sim-truth | vio
  std::string truth_path;         // "" = /dev/shm/kestrel-<vehicle>-truth
  std::string nmpc_config, observer_config, flight_config, calibration, vehicle_params;
  std::string safety_config;  // "" = the built-in defaults (config/safety.yaml documents them)
  kestrel::daemon::ViSensorArgs vi;  // --vi-sensor ... (daemon/app/vi_sensor_node.h)
  std::string vi_driver_config;      // --vi-driver-config: ViDriverOptions (config/vi_driver.yaml)
  kestrel::daemon::EstimationArgs estimation;  // --odometry vio (daemon/app/estimation_node.h)
  kestrel::daemon::ReplayArgs replay;          // --replay DIR --trajectory OUT.txt
  kestrel::daemon::CommandGateArgs auth;  // --auth ... (daemon/app/command_gate.h)
  kestrel::daemon::OnboardLogArgs log;  // --no-log, --log-dir ... (daemon/flight_log)
  std::vector<std::string> command_line;
  // Simulation: publish the truth page on sim/ground_truth (evaluation only); in lockstep, hold
  // the simulated time once ready (link up, in control) until a mission starts, so that a mission
  // sent over DDS starts at the same simulated time in every run (the campaign's determinism).
  bool publish_sim_truth = false;
  bool lockstep_hold_for_mission = false;
};

constexpr int64_t kOdometryPublishPeriodNs = 20 * kNsPerMs;  // nav_msgs/Odometry at 50 Hz
constexpr int64_t kMissionProgressPeriodNs = 200 * kNsPerMs;  // mission progress at 5 Hz
constexpr int64_t kSimTruthPublishPeriodNs = 10 * kNsPerMs;  // sim/ground_truth: <= 100 Hz
constexpr uint64_t kWrenchDecimation = 5;  // the observer's force at 10 Hz (reliable topic)

// The simulator's ground truth as an Odometry message (frame "base_link_sim_ground_truth", the
// truth page's known uncertainty): what --odometry sim-truth and --publish-sim-truth publish.
template <typename TruthSample>
kestrel::daemon::OdometryMessage sim_truth_message(const TruthSample& o) {
  kestrel::daemon::OdometryMessage m;
  m.stamp_ns = o.stamp_ns;
  m.frame_id = "world";
  m.child_frame_id = "base_link_sim_ground_truth";
  m.p_w_b_m = o.p_w_b_m;
  m.q_w_b = o.q_w_b;
  m.v_w_b_mps = o.v_w_b_mps;
  m.w_b_radps = o.w_b_radps;
  m.position_std_m = kestrel::flight::TruthUncertainty::kPosition_m;
  m.attitude_std_rad = kestrel::flight::TruthUncertainty::kAttitude_rad;
  m.velocity_std_mps = kestrel::flight::TruthUncertainty::kVelocity_mps;
  m.angular_rate_std_radps = kestrel::flight::TruthUncertainty::kAngularRate_radps;
  return m;
}

// Reads everything the port has into the driver.
void drain(kestrel::daemon::SerialPort& port, kestrel::daemon::N1Driver& driver) {
  uint8_t buffer[4096];
  while (true) {
    const size_t n = port.read_available(buffer);
    if (n == 0) return;
    driver.on_bytes({buffer, n});
  }
}

int run(const Args& args) {
  using namespace kestrel;
  const int64_t start_wall_ns = auth::wall_clock_ns();  // commands signed before are refused
  if (auto err = dds::vehicle_name_error(args.vehicle)) {
    std::fprintf(stderr, "kestreld: --vehicle %s: %s\n", args.vehicle.c_str(), err->c_str());
    return 2;
  }
  daemon::N1DriverOptions n1_options;
  if (!args.n1_config.empty()) n1_options = daemon::load_n1_driver_options(args.n1_config);
  std::optional<calibration::VehicleParams> vehicle_params;  // kestrel calib sysid -o (issue 7)
  if (!args.vehicle_params.empty()) {
    vehicle_params = calibration::load_vehicle_params(args.vehicle_params);
    vehicle_params->apply_to_driver(n1_options);
    std::fprintf(stderr, "kestreld: vehicle params: %s\n", vehicle_params->describe().c_str());
  }
  daemon::ViSensorArgs vi_args = args.vi;
  if (!args.vi_driver_config.empty()) {
    vi_args.driver = vi_sensor::load_vi_driver_options(args.vi_driver_config);
  }

  // The port opens first: in lockstep the simulator starts writing as soon as the clock attaches,
  // and those bytes are counted by the lockstep barrier, so the port must not flush them.
  daemon::SerialOptions serial_options;
  serial_options.path = args.n1_port;
  serial_options.baud = args.baud;
  serial_options.flush_on_open = args.lockstep.empty();
  daemon::SerialPort port = daemon::SerialPort::open(serial_options);

  std::unique_ptr<time::Clock> clock;
  time::LockstepClock* lockstep = nullptr;
  if (!args.lockstep.empty()) {
    auto ls = std::make_unique<time::LockstepClock>(args.lockstep);
    lockstep = ls.get();
    clock = std::move(ls);
  } else {
    clock = std::make_unique<time::WallClock>();
  }
  daemon::N1Driver driver(n1_options, *clock);

  // Position control on odometry. sim-truth: THE SIMULATOR'S GROUND TRUTH, marked as such.
  std::unique_ptr<flight::SimTruthOdometry> truth;
  std::unique_ptr<flight::PositionController> position;
  std::unique_ptr<calibration::CalibrationService> calib;  // guided calibration (issue 7)
  std::string odometry_source = "none";
  const std::string truth_path =
      args.truth_path.empty() ? sim::default_truth_path(args.vehicle) : args.truth_path;
  if (args.odometry != "none") {
    if (args.odometry == "sim-truth") {
      truth = std::make_unique<flight::SimTruthOdometry>(truth_path, lockstep != nullptr);
      odometry_source = std::string(flight::kSimTruthSource);
    } else {
      odometry_source = "vio";
    }
    flight::ActuatorCalibration calibration;
    if (!args.calibration.empty()) calibration = flight::load_actuator_calibration(args.calibration);
    control::NmpcOptions nmpc_options =
        args.nmpc_config.empty() ? control::NmpcOptions{} : control::load_nmpc_options(args.nmpc_config);
    control::DisturbanceObserverOptions observer_options =
        args.observer_config.empty() ? control::DisturbanceObserverOptions{}
                                     : control::load_disturbance_observer_options(args.observer_config);
    if (vehicle_params) vehicle_params->apply_to_controller(nmpc_options, observer_options, calibration);
    position = std::make_unique<flight::PositionController>(
        nmpc_options, observer_options,
        calibration,
        args.flight_config.empty() ? flight::FlightOptions{} : flight::load_flight_options(args.flight_config),
        n1_options);
    calib = std::make_unique<calibration::CalibrationService>(*position, args.calibration, calibration);
    if (truth) {
      std::fprintf(stderr,
                   "kestreld: odometry: SIMULATOR GROUND TRUTH from %s (odometry_source=%s; not an "
                   "estimate)\n",
                   truth_path.c_str(), odometry_source.c_str());
    }
    std::fprintf(stderr, "kestreld: calibration: %s%s\n", calibration.source.c_str(),
                 args.calibration.empty() ? " (trim and dead-zone compensation off)" : "");
  }
  // Ground truth for evaluation (sim/ground_truth): its own reader of the page, whatever the
  // controller's odometry source.
  std::unique_ptr<flight::SimTruthOdometry> truth_topic;
  int64_t next_truth_publish_ns = 0;
  if (args.publish_sim_truth) {
    const std::string path = args.truth_path.empty() ? sim::default_truth_path(args.vehicle) : args.truth_path;
    truth_topic = std::make_unique<flight::SimTruthOdometry>(path, lockstep != nullptr);
    std::fprintf(stderr, "kestreld: publishing the simulator's ground truth on %s (evaluation only)\n",
                 std::string(msgs::topics::kSimGroundTruth).c_str());
  }
  bool mission_hold_released = !(lockstep && args.lockstep_hold_for_mission);
  bool mission_hold_announced = false;
  daemon::Supervisor supervisor(daemon::SupervisorOptions{}, driver, position.get());
  // Failsafes, pre-arm checks and the command gate (daemon/safety).
  const safety::SafetyOptions safety_options =
      args.safety_config.empty() ? safety::SafetyOptions{} : safety::load_safety_options(args.safety_config);
  safety::SafetyStage safety(safety_options, supervisor, driver, position != nullptr, !args.calibration.empty());
  // A stale calibration refuses take-off (pre-arm): checked now and every few seconds, since a
  // procedure may write a new one (calib->file_values()) and time passes.
  calibration::CalibrationAgeOptions calibration_age;
  calibration_age.max_age_days = safety_options.prearm.max_calibration_age_days;
  calibration_age.require_procedure = safety_options.prearm.require_procedure_calibration;
  auto check_calibration = [&] {
    if (!calib || args.calibration.empty()) return std::vector<std::string>{};
    std::optional<int64_t> params_mtime_s;
    if (!args.vehicle_params.empty()) params_mtime_s = file_mtime_s(args.vehicle_params);
    const int64_t now_s = static_cast<int64_t>(std::time(nullptr));
    std::vector<std::string> problems = calibration::calibration_problems(
        calib->file_values(), file_mtime_s(args.calibration), params_mtime_s, now_s, calibration_age);
    safety.set_calibration_problems(problems);
    return problems;
  };
  for (const std::string& p : check_calibration()) {
    std::fprintf(stderr, "kestreld: stale calibration (take-off refused): %s\n", p.c_str());
  }
  int64_t next_calibration_check_ns = 0;
  std::optional<Eigen::Vector3d> last_reference_w_m;  // the position controller's, while it flies
  // Missions (uploads, start/pause/resume/abort) need the position controller.
  std::unique_ptr<mission::MissionExecutor> missions;
  if (position) missions = std::make_unique<mission::MissionExecutor>(supervisor, *position);
  uint64_t mission_changes_published = ~uint64_t{0};
  int64_t next_mission_progress_ns = 0;
  // 10 s at 50 Hz (the image latency: one sample per camera frame, 16 s at 30 Hz).
  flight::LatencyWindow latency(500), solve_times(500), image_latency(500), image_arrival_latency(500);
  int64_t next_odometry_publish_ns = 0;
  struct Pending {  // the setpoint handed to the driver, waiting for its frame to be written
    int64_t odometry_stamp_ns = 0;
    int64_t odometry_read_ns = 0;       // daemon clock when the sample was read
    int64_t odometry_read_mono_ns = 0;  // host monotonic clock then
    int64_t image_stamp_ns = -1;        // --odometry vio: exposure of the newest fused frame
    int64_t image_received_ns = -1;     // when the daemon read that frame (daemon clock)
  };
  Pending pending, last_read;
  bool have_pending = false;
  int64_t last_image_counted_ns = -1;  // exposure of the newest image in image_latency
  dds::Participant participant;
  daemon::DdsBridge bridge(participant, args.vehicle);
  vi_args.drain = args.odometry != "vio";  // the estimator consumes the queues
  daemon::CommandGate gate(
      args.auth, [](const std::string& s) { std::fprintf(stderr, "kestreld: auth: %s\n", s.c_str()); },
      start_wall_ns);
  bridge.set_command_gate(&gate);
  bridge.set_retransmit_retention(static_cast<int64_t>(args.auth.retransmit_retention_s * 1e9));
  std::fprintf(stderr, "kestreld: auth: %s\n", gate.describe().c_str());
  daemon::SetpointPublisher setpoints(participant, args.vehicle);
  std::unique_ptr<daemon::ViSensorNode> vi =
      daemon::ViSensorNode::create(vi_args, participant, args.vehicle);
  if (vi) std::fprintf(stderr, "kestreld: VI sensor: %s\n", vi->description().c_str());
  // The images' stamps are the exposure start + timeshift_cam_imu (vi_types.h SyncedImage).
  const int64_t image_timeshift_ns =
      vi && !vi->calibration().cameras.empty()
          ? time::from_s(vi->calibration().cameras.front().timeshift_cam_imu_s)
          : 0;
  std::unique_ptr<daemon::EstimationNode> estimation;
  if (args.odometry == "vio") {
    if (!vi) throw std::runtime_error("--odometry vio needs --vi-sensor");
    daemon::EstimationArgs e = args.estimation;
    e.truth_path = truth_path;
    e.truth_sample_time = lockstep != nullptr;
    estimation = std::make_unique<daemon::EstimationNode>(e, *vi, participant, args.vehicle);
    supervisor.set_takeoff_gate([&estimation] { return estimation->takeoff_blocker(); });
    std::fprintf(stderr, "kestreld: odometry: %s\n", estimation->description().c_str());
  }
  // The effective configuration (latched topic) and the onboard flight log of this run.
  daemon::OnboardLog onboard_log(
      participant, args.vehicle, args.log,
      daemon::effective_config(args.vehicle, args.command_line,
                               {{"n1_driver", args.n1_config}, {"nmpc", args.nmpc_config},
                                {"observer", args.observer_config}, {"flight", args.flight_config},
                                {"calibration", args.calibration},
                                {"vehicle_params", args.vehicle_params},
                                {"vi_calibration", args.vi.calibration},
                                {"vi_driver", args.vi_driver_config},
                                {"vio", args.estimation.vio_config},
                                {"fusion", args.estimation.fusion_config},
                                {"estimator", args.estimation.estimator_config}}));
  std::fprintf(stderr, "kestreld: %s\n", onboard_log.description().c_str());
  bool was_in_air = false;
  uint64_t fence_change_count = ~uint64_t{0};  // the mission executor's, when its fence was set
  std::string fenced_mission;                  // whose fence is in force ("" none)
  uint64_t safety_pauses = 0;                  // missions paused by an engaged failsafe
  constexpr int64_t kViPollNs = 2 * kNsPerMs;  // read the VI socket this often

  std::fprintf(stderr, "kestreld: vehicle %s, N1 on %s at %d baud, clock %s\n",
               args.vehicle.c_str(), args.n1_port.c_str(), args.baud,
               lockstep ? ("lockstep " + args.lockstep).c_str() : "wall");

  const int64_t start_ns = clock->now_ns();
  int64_t next_status_ns = start_ns;
  uint64_t published_sequence = 0;
  daemon::DaemonHealth health;
  health.port = args.n1_port;

  while (!g_stop) {
    int64_t now = clock->now_ns();
    int64_t deadline = std::min(driver.next_deadline_ns(), next_status_ns);
    if (vi) deadline = std::min(deadline, vi->next_deadline_ns(now));
    if (!mission_hold_released && missions &&
        missions->progress().state != mission::MissionState::kNone &&
        missions->progress().state != mission::MissionState::kReady) {
      mission_hold_released = true;
      std::fprintf(stderr, "kestreld: lockstep: mission started, simulated time runs\n");
    }
    // With the estimator in the loop, ready also means it may take off (static start-up done,
    // initialised): the simulated time runs until then, and until the position controller has
    // the fused state (the estimator may be ready a frame before its first state is handed out).
    const bool mission_hold = !mission_hold_released && driver.in_control() &&
                              driver.link_state() == daemon::LinkState::kStreaming &&
                              (!estimation || (estimation->takeoff_blocker().empty() &&
                                               position && position->odometry_fresh(now)));
    if (mission_hold) {
      // Simulated time stands still (the simulator waits at its barrier); commands, uploads and
      // their acks are served on the host clock. The status goes out once at the hold's start,
      // so that a ground station waiting for "in control" sees it.
      if (!mission_hold_announced) {
        mission_hold_announced = true;
        next_status_ns = now;
        std::fprintf(stderr, "kestreld: lockstep: ready; simulated time held until a mission starts\n");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } else if (lockstep) {
      // The VI socket is read every kViPollNs of simulated time, as on the wall clock: a frame
      // is processed within that of its arrival, not at the next setpoint slot.
      if (vi) deadline = std::min(deadline, now + kViPollNs);
      if (deadline <= now) deadline = now + 1;
      lockstep->report_tx_bytes(time::LockstepStream::kN1Serial, port.tx_bytes_total());
      if (!lockstep->sleep_until_ns(deadline)) {
        std::fprintf(stderr, "kestreld: the simulator stopped; exiting\n");
        break;
      }
      // The simulator's bytes up to now are on their way through the pty: wait for all of them.
      const uint64_t expected = lockstep->expected_rx_bytes(time::LockstepStream::kN1Serial);
      const int64_t give_up = time::monotonic_ns() + kBarrierTimeoutNs;
      drain(port, driver);
      while (port.rx_bytes_total() < expected && time::monotonic_ns() < give_up) {
        port.wait_readable(kNsPerMs);
        drain(port, driver);
      }
      if (vi && vi->uses_lockstep_bytes()) {
        vi->wait_for_bytes(lockstep->expected_rx_bytes(time::LockstepStream::kSensor),
                           kBarrierTimeoutNs);
      }
    } else {
      if (deadline > now) {
        port.wait_readable(vi ? std::min(deadline - now, kViPollNs) : deadline - now);
      }
      drain(port, driver);
    }
    if (port.hung_up()) {
      std::fprintf(stderr, "kestreld: %s hung up: %s\n", args.n1_port.c_str(),
                   port.last_error().c_str());
      break;
    }
    now = clock->now_ns();
    // The host time before this iteration's input is processed: the latency counts the VI
    // stage, the VIO and the fusion too (in lockstep the simulated clock stands still meanwhile).
    const int64_t input_mono_ns = time::monotonic_ns();
    bool new_camera_pose = false;  // the fused state took in a camera pose: control at once
    if (vi) vi->step(now);
    if (estimation) {
      if (auto o = estimation->step(now, driver.telemetry())) {
        position->on_odometry(*o);
        const int64_t image_ns = estimation->fused_image_stamp_ns();
        last_read = Pending{o->stamp_ns, now, input_mono_ns, image_ns, estimation->image_received_ns(image_ns)};
        new_camera_pose = estimation->last_odometry_has_new_pose() && position->options().step_on_new_pose;
      }
    }

    // DDS output of this iteration goes out after the serial write (off the latency path).
    std::optional<daemon::OdometryMessage> odometry_message, reference_message;
    bool wrench_due = false;
    if (truth) {
      if (auto o = truth->poll(now)) {
        position->on_odometry(*o);
        last_read = Pending{o->stamp_ns, now, input_mono_ns};
        if (o->stamp_ns >= next_odometry_publish_ns) {
          next_odometry_publish_ns = o->stamp_ns + kOdometryPublishPeriodNs;
          odometry_message = sim_truth_message(*o);  // published after the setpoint is written
        }
      }
    }
    std::optional<daemon::OdometryMessage> truth_message;
    Eigen::Vector3d truth_air_force_w_N = Eigen::Vector3d::Zero();
    if (truth_topic) {
      if (auto o = truth_topic->poll(now); o && o->stamp_ns >= next_truth_publish_ns) {
        next_truth_publish_ns = o->stamp_ns + kSimTruthPublishPeriodNs;
        truth_message = sim_truth_message(*o);
        if (truth_topic->last_sample()) truth_air_force_w_N = truth_topic->last_sample()->air_force_w_N;
      }
    }
    {
      safety::EstimatorHealth estimator;  // the odometry source's health (VIO + fusion: theirs)
      std::optional<Eigen::Vector3d> p_w_m;
      if (position) {
        if (estimation) estimator = estimation->safety_health();  // covariance, NIS, tracking
        estimator.source = odometry_source;
        if (const auto& o = position->odometry()) {
          if (!estimation) estimator.initialised = true;
          estimator.stamp_ns = o->stamp_ns;
          // The truth's uncertainty is known (VIO + fusion give theirs above).
          if (odometry_source == flight::kSimTruthSource) estimator.position_std_m = flight::TruthUncertainty::kPosition_m;
          p_w_m = o->p_w_b_m;
        }
      }
      if (missions && missions->change_count() != fence_change_count) {
        // The flown mission's own geofence and breach action apply too (set on each change).
        fence_change_count = missions->change_count();
        const missions::Mission* m = missions->flown_mission();
        safety.set_mission_fence(m ? &m->geofence : nullptr, m ? m->home_w_m : Eigen::Vector2d::Zero(),
                                 m ? m->name : std::string());
        if (m && m->name != fenced_mission) {
          std::fprintf(stderr, "kestreld: geofence: mission '%s' fence in force (height %.1f m, %.1f m from its home%s, breach %s)\n",
                       m->name.c_str(), m->geofence.max_height_m, m->geofence.max_distance_m,
                       m->geofence.polygon_w_m.empty() ? "" : ", polygon", missions::to_string(m->geofence.breach_action));
        }
        fenced_mission = m ? m->name : std::string();
      }
      if (now >= next_calibration_check_ns) {
        check_calibration();
        next_calibration_check_ns = now + 5 * time::kNsPerS;
      }
      safety.step(now, estimator, p_w_m, supervisor.position_control_active() ? last_reference_w_m : std::nullopt);
      for (const auto& note : safety.take_notes()) std::fprintf(stderr, "kestreld: %s\n", note.c_str());
      // An engaged failsafe ends any calibration manoeuvre and pauses a running mission (its
      // action owns the vehicle now; `kestrel mission resume` once the operator has confirmed).
      if (calib && safety.monitor().engaged()) calib->abort("failsafe: " + safety.reason(), now);
      if (missions && safety.monitor().engaged() && missions->flying() &&
          missions->progress().state == mission::MissionState::kRunning) {
        daemon::CommandRequest pause;
        pause.kind = daemon::CommandKind::kMissionPause;
        pause.source = "kestreld/safety";
        pause.request_id = ++safety_pauses;
        missions->submit(pause, now);
        std::fprintf(stderr, "kestreld: mission paused by the failsafe (%s)\n", safety.reason().c_str());
      }
    }
    std::vector<daemon::CommandReply> mission_replies;
    for (const auto& request : bridge.take_commands()) {
      if (request.kind == daemon::CommandKind::kGcsHeartbeat) {
        safety.on_gcs_heartbeat(request.source, !request.params.empty() && request.params[0] != 0.0, now);
        continue;
      }
      if (calibration::CalibrationService::handles(request)) {
        if (calib) {
          calib->submit(request, supervisor.position_control_active() && position->mode() == flight::FlightMode::kHold &&
                                     !safety.monitor().engaged(), now);
        } else {
          supervisor.submit(request, now);  // rejected there: no position controller
        }
        continue;
      }
      if (calib) calib->abort(std::string("superseded by ") + daemon::command_kind_name(request.kind), now);
      if (daemon::is_mission_kind(request.kind)) {
        if (missions) {
          missions->submit(request, now);
        } else {
          mission_replies.push_back({request.request_id, request.source, request.kind,
                                     daemon::CommandState::kRejected,
                                     "missions need the position controller (kestreld --odometry)", now});
        }
      } else {
        supervisor.submit(request, now);
      }
    }
    for (const auto& request : bridge.take_goal_poses()) {
      if (gate.accepts_goal_pose()) {
        supervisor.submit(request, now);
      } else {
        std::fprintf(stderr, "kestreld: auth: ignored goal_pose (%.2f, %.2f, %.2f): unsigned (--allow-goal-pose accepts it)\n",
                     request.position_w_m.x(), request.position_w_m.y(), request.position_w_m.z());
      }
    }
    if (missions) {
      for (const auto& chunk : bridge.take_mission_chunks()) missions->on_chunk(chunk, now);
      for (const auto& request : missions->take_requests()) supervisor.submit(request, now);
    } else {
      bridge.take_mission_chunks();
    }
    for (auto& reply : bridge.take_rejected(now)) mission_replies.push_back(std::move(reply));
    supervisor.step(now);
    if (const bool air = supervisor.in_air(); air != was_in_air) {  // one log file per flight
      was_in_air = air;
      if (air && onboard_log.on_takeoff()) {
        std::fprintf(stderr, "kestreld: take-off: the flight log goes on in a new file (one per flight)\n");
      }
    }
    for (const auto& note : supervisor.take_notes()) std::fprintf(stderr, "kestreld: %s\n", note.c_str());
    if (position && supervisor.position_control_active()) {
      if (auto out = new_camera_pose ? position->step_now(now) : position->step(now)) {
        if (calib) calib->on_control_step(*out, driver.telemetry(), now);
        driver.set_attitude_setpoint(out->setpoint);
        if (new_camera_pose) driver.send_setpoint_now();
        last_reference_w_m = out->reference.p_w_m;
        const bool calibrating = calib && calib->overriding();
        setpoints.publish(now, daemon::kFlagAttitudeThrust, calibrating,
                          calibrating ? calib->activity() : supervisor.controller_state(),
                          out->wire, out->desired_wire);
        daemon::OdometryMessage ref;
        ref.stamp_ns = out->odometry_stamp_ns;
        ref.frame_id = "world";
        ref.child_frame_id = "base_link_reference";
        ref.p_w_b_m = out->reference.p_w_m;
        ref.q_w_b = math::quat_from_euler({out->reference_rpy_rad.x(), out->reference_rpy_rad.y(),
                                           out->reference_rpy_rad.z()});
        ref.v_w_b_mps = out->reference.v_w_mps;
        ref.w_b_radps = {0.0, 0.0, out->reference.yaw_rate_radps};
        reference_message = std::move(ref);
        wrench_due = position->steps() % kWrenchDecimation == 0;
        solve_times.add(out->solve_time_ns);
        pending = last_read;
        pending.odometry_stamp_ns = out->odometry_stamp_ns;
        have_pending = true;
      }
    } else {
      have_pending = false;
      if (calib) calib->abort("the position controller stopped", now);
    }
    std::vector<daemon::CommandReply> replies = supervisor.take_replies();
    if (calib) {
      for (auto& reply : calib->take_replies()) replies.push_back(std::move(reply));
    }
    if (missions) {
      for (const auto& reply : replies) {
        if (reply.source == mission::kSource) missions->on_supervisor_reply(reply, now);
      }
      missions->step(now);
      for (const auto& request : missions->take_requests()) supervisor.submit(request, now);
      for (auto& reply : supervisor.take_replies()) {
        if (reply.source == mission::kSource) missions->on_supervisor_reply(reply, now);
        replies.push_back(std::move(reply));
      }
      for (auto& reply : missions->take_replies()) mission_replies.push_back(std::move(reply));
    }
    for (auto& reply : mission_replies) replies.push_back(std::move(reply));
    for (const auto& reply : replies) {
      std::fprintf(stderr, "kestreld: command %llu %s from %s: %s%s%s\n",
                   static_cast<unsigned long long>(reply.request_id),
                   daemon::command_kind_name(reply.kind), reply.source.c_str(),
                   daemon::command_state_name(reply.state), reply.reason.empty() ? "" : ": ",
                   reply.reason.c_str());
      bridge.publish_reply(reply);
    }

    const uint64_t setpoints_before = driver.link_health().setpoints_sent;
    const std::vector<uint8_t> out = driver.tick(now);
    if (!out.empty()) port.write_all(out);
    if (have_pending && driver.link_health().setpoints_sent != setpoints_before) {
      // Odometry stamp -> setpoint frame written: the sample's age when read (daemon clock) plus
      // the host time from the read to the write (in lockstep the simulated clock stands still
      // while the daemon computes, so the host clock measures that part).
      latency.add((pending.odometry_read_ns - pending.odometry_stamp_ns) +
                  (time::monotonic_ns() - pending.odometry_read_mono_ns));
      // Image exposure -> the first setpoint written whose state holds that image's pose, the
      // same way: once per image (later setpoints on the same pose are not that image's latency).
      // From the start of the exposure: the image's stamp less the calibration's time shift.
      if (pending.image_stamp_ns >= 0 && pending.image_stamp_ns > last_image_counted_ns) {
        last_image_counted_ns = pending.image_stamp_ns;
        const int64_t host_ns = time::monotonic_ns() - pending.odometry_read_mono_ns;
        const int64_t exposure_start_ns = pending.image_stamp_ns - image_timeshift_ns;
        image_latency.add((pending.odometry_read_ns - exposure_start_ns) + host_ns);
        if (pending.image_received_ns >= 0) {  // the daemon's share: read -> written
          image_arrival_latency.add((pending.odometry_read_ns - pending.image_received_ns) + host_ns);
        }
      }
      have_pending = false;
    }
    if (estimation) estimation->publish(now);
    if (odometry_message) bridge.publish_odometry(*odometry_message);
    if (reference_message) bridge.publish_reference(*reference_message);
    if (truth_message) {
      bridge.publish_sim_ground_truth(*truth_message);
      bridge.publish_sim_air_force(truth_message->stamp_ns, truth_air_force_w_N);
    }
    if (wrench_due) bridge.publish_external_force(reference_message->stamp_ns, position->external_force_w_N());

    const daemon::N1Telemetry& telemetry = driver.telemetry();
    if (telemetry.sequence != published_sequence) {
      published_sequence = telemetry.sequence;
      bridge.publish_broadcast(telemetry, telemetry.stamp_ns);
    }
    if (missions && (missions->change_count() != mission_changes_published ||
                     now >= next_mission_progress_ns)) {
      mission_changes_published = missions->change_count();
      next_mission_progress_ns = now + kMissionProgressPeriodNs;
      bridge.publish_mission_progress(missions->progress(), now);
    }
    if (now >= next_status_ns) {
      next_status_ns = now + kStatusPeriodNs;
      health.uptime_ns = now - start_ns;
      health.controller_state = supervisor.controller_state();
      health.failsafe_state = safety.state();
      health.failsafe_reason = safety.reason();
      health.prearm = safety.prearm();
      health.prearm_categories = safety.prearm_categories();
      health.odometry_source = odometry_source;
      if (position && position->odometry()) {
        health.odometry_age_ns = now - position->odometry()->stamp_ns;
        health.position_w_m = position->odometry()->p_w_b_m;
      }
      health.external_force_w_N = position && position->engaged()
                                      ? position->external_force_w_N()
                                      : Eigen::Vector3d::Constant(NAN);
      health.latency_samples = static_cast<uint32_t>(latency.size());
      health.latency_p50_ms = latency.size() ? latency.percentile(0.5) * 1e-6 : NAN;
      health.latency_p99_ms = latency.size() ? latency.percentile(0.99) * 1e-6 : NAN;
      health.nmpc_solve_p99_ms = solve_times.size() ? solve_times.percentile(0.99) * 1e-6 : NAN;
      if (estimation) health.estimator_state = estimation->state_name();
      health.image_latency_samples = static_cast<uint32_t>(image_latency.size());
      health.image_latency_p50_ms = image_latency.size() ? image_latency.percentile(0.5) * 1e-6 : NAN;
      health.image_latency_p99_ms = image_latency.size() ? image_latency.percentile(0.99) * 1e-6 : NAN;
      health.image_arrival_latency_p50_ms =
          image_arrival_latency.size() ? image_arrival_latency.percentile(0.5) * 1e-6 : NAN;
      health.image_arrival_latency_p99_ms =
          image_arrival_latency.size() ? image_arrival_latency.percentile(0.99) * 1e-6 : NAN;
      bridge.publish_status(driver, health, now);
    }
  }
  port.flush(100 * kNsPerMs);
  std::fprintf(stderr, "kestreld: stopped\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"kestreld: the Kestrel onboard daemon (N1 link, supervisor, DDS bridge)"};
  Args args;
  app.add_option("--n1-port", args.n1_port,
                 "Serial device of the N1 autopilot (tty or pty); required unless --replay");
  app.add_option("--vehicle", args.vehicle, "Vehicle name: the DDS namespace rt/<vehicle>/...")
      ->capture_default_str();
  app.add_option("--lockstep", args.lockstep,
                 "Run on the simulator's clock from this lockstep channel (kestrel-sim --lockstep)");
  app.add_option("--n1-config", args.n1_config, "N1 driver options (YAML, e.g. config/n1_driver.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--baud", args.baud, "Serial baud rate")->capture_default_str();
  app.add_option("--odometry", args.odometry,
                 "Odometry for the position controller: none, sim-truth (the simulator's "
                 "ground-truth page; marked sim_ground_truth everywhere), or vio (the estimator: "
                 "--vi-sensor's VIO fused with the N1 IMU)")
      ->check(CLI::IsMember({"none", "sim-truth", "vio"}))
      ->capture_default_str();
  app.add_option("--truth-path", args.truth_path,
                 "Ground-truth page of kestrel-sim (default /dev/shm/kestrel-<vehicle>-truth)");
  app.add_option("--nmpc-config", args.nmpc_config, "NMPC options (YAML, e.g. config/nmpc.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--observer-config", args.observer_config,
                 "Disturbance observer options (YAML, e.g. config/disturbance_observer.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--flight-config", args.flight_config,
                 "Position-control stage options (YAML, e.g. config/flight.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--calibration", args.calibration,
                 "Actuator calibration: trim and dead zones (YAML, config/calibration/*.yaml); "
                 "none: no compensation")
      ->check(CLI::ExistingFile);
  app.add_option("--vehicle-params", args.vehicle_params,
                 "Identified vehicle model (kestrel calib sysid -o FILE): roll/pitch for the NMPC and "
                 "the observer, yaw rate, thrust map, hover throttle; overrides those fields")
      ->check(CLI::ExistingFile);
  app.add_option("--safety-config", args.safety_config,
                 "Failsafes and pre-arm checks (YAML, e.g. config/safety.yaml; default: its built-in values)")
      ->check(CLI::ExistingFile);
  app.add_option("--vi-sensor", args.vi.spec,
                 "VI sensor: none | sim[:SOCKET] (kestrel-sim's ZR300) | replay:DIR | "
                 "replay-fast:DIR (ASL/EuRoC folder)")
      ->capture_default_str()
      ->check([](const std::string& s) { return kestrel::daemon::vi_sensor_spec_error(s); });
  app.add_option("--vi-calibration", args.vi.calibration,
                 "VI sensor calibration (e.g. calib/params/zr300_raven.yaml; default: built-in ZR300)")
      ->check(CLI::ExistingFile);
  app.add_option("--vi-driver-config", args.vi_driver_config,
                 "VI driver options: rings, interpolation, clock mapping (YAML, config/vi_driver.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--vi-image-rate", args.vi.image_rate_hz,
                 "Rate of camera/image (mono8, best effort) in Hz; 0: off")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  kestrel::daemon::add_estimation_options(app, args.estimation, args.replay);
  kestrel::daemon::add_command_gate_options(app, args.auth);
  kestrel::daemon::add_onboard_log_options(app, args.log);
  app.add_flag("--publish-sim-truth", args.publish_sim_truth,
               "Simulation: publish the simulator's ground truth on sim/ground_truth (evaluation only)");
  app.add_flag("--lockstep-hold-for-mission", args.lockstep_hold_for_mission,
               "Lockstep: once ready, hold the simulated time until a mission starts (deterministic "
               "mission start times)");
  CLI11_PARSE(app, argc, argv);
  args.command_line.assign(argv + 1, argv + argc);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  try {
    if (!args.replay.folder.empty()) {
      return kestrel::daemon::run_replay(args.replay, args.estimation, args.vi);
    }
    if (args.n1_port.empty()) {
      std::fprintf(stderr, "kestreld: --n1-port is required (or --replay DIR)\n");
      return 2;
    }
    return run(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kestreld: %s\n", e.what());
    return 1;
  }
}
