#include "gcs/client/flight_campaign.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/dds/raw.h"
#include "common/dds/reader.h"
#include "common/dds/sample.h"
#include "common/log/mcap_reader.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "common/time/clock.h"
#include "gcs/client/interrupt.h"
#include "gcs/client/mission_transfer.h"
#include "gcs/client/process.h"
#include "gcs/client/sim_runner.h"
#include "common/recorder/recorder.h"
#include "missions/format/mission.h"

namespace kestrel::gcs {
namespace {

namespace fs = std::filesystem;
using time::kNsPerMs;
using time::kNsPerS;

constexpr double kSettle_s = 5.0;  // the hold at the take-off point before every task
const char* const kTasks[] = {"hover", "step", "trajectory"};
const char* const kConditions[] = {"indoor", "indoor_wind", "outdoor"};
const char* const kAxes[] = {"pose", "x", "y", "z", "roll", "pitch", "yaw"};

std::string scenario_of(const std::string& condition) {
  if (condition == "indoor") return "sim/scenarios/hover_indoor.yaml";
  if (condition == "indoor_wind") return "sim/scenarios/fan_indoor.yaml";
  return "sim/scenarios/outdoor_wind.yaml";
}

// The paper's tables (Sa et al. 2018, Tables I and II): task -> condition -> axis; NaN: "---".
using PaperTable = std::map<std::string, std::map<std::string, std::array<double, 7>>>;
const PaperTable& paper_control() {
  static const PaperTable t = {
      {"hover",
       {{"indoor", {0.036, 0.016, 0.018, 0.026, 0.863, 0.793, 1.573}},
        {"indoor_wind", {0.049, 0.022, 0.012, 0.038, 1.389, 0.913, 3.024}},
        {"outdoor", {0.045, 0.030, 0.026, 0.022, NAN, NAN, NAN}}}},
      {"step",
       {{"indoor", {0.233, 0.155, 0.125, 0.122, NAN, NAN, 3.659}},
        {"indoor_wind", {0.395, 0.277, 0.230, 0.163, NAN, NAN, 6.865}},
        {"outdoor", {0.260, 0.189, 0.172, 0.049, NAN, NAN, NAN}}}},
      {"trajectory",
       {{"indoor", {0.083, 0.066, 0.039, 0.030, 1.396, 0.871, 1.344}},
        {"indoor_wind", {0.091, 0.042, 0.071, 0.038, 1.593, 1.067, 2.858}},
        {"outdoor", {0.100, 0.079, 0.056, 0.024, NAN, NAN, NAN}}}},
  };
  return t;
}
const PaperTable& paper_estimation() {
  static const PaperTable t = {
      {"hover",
       {{"indoor", {0.013, 0.008, 0.008, 0.007, 0.160, 0.103, 0.813}},
        {"indoor_wind", {0.019, 0.010, 0.014, 0.007, 0.322, 0.291, 0.977}},
        {"outdoor", {0.043, 0.026, 0.028, 0.019, NAN, NAN, NAN}}}},
      {"step",
       {{"indoor", {0.118, 0.103, 0.028, 0.050, NAN, NAN, 2.704}},
        {"indoor_wind", {0.133, 0.107, 0.048, 0.062, NAN, NAN, 3.789}},
        {"outdoor", {0.091, 0.054, 0.062, 0.041, NAN, NAN, NAN}}}},
      {"trajectory",
       {{"indoor", {0.091, 0.052, 0.062, 0.042, 0.857, 0.911, 0.883}},
        {"indoor_wind", {0.097, 0.075, 0.078, 0.065, 0.345, 0.309, 0.907}},
        {"outdoor", {0.099, 0.084, 0.048, 0.022, NAN, NAN, NAN}}}},
  };
  return t;
}
constexpr double kPaperDrift_percent = 0.82;

struct Spec {
  std::string name, task, condition, scenario;
  missions::Mission mission;
  double window_from_s = 0, window_to_s = 0;  // after RUNNING, in the plan's time
  std::uint64_t seed = 0;
};

missions::Mission load_example(const std::string& root, const std::string& file) {
  const std::string path = root + "/missions/examples/" + file;
  missions::MissionLoadResult r = missions::load_mission_file(path);
  if (!r.ok() || !r.mission) throw std::runtime_error(path + ": invalid mission:\n" + r.report());
  return *r.mission;
}

missions::MissionWaypoint settle_point(const missions::Mission& m) {
  missions::MissionWaypoint w;
  w.p_w_m = {m.home_w_m.x(), m.home_w_m.y(), m.takeoff_height_m};
  w.yaw_deg = m.home_yaw_deg;
  w.hold_s = kSettle_s;
  return w;
}

// The window: from the end of the settling hold (the last segment ending at waypoint 0) to the
// end of the trajectory.
void set_window(Spec& s) {
  const missions::MissionPlan plan = missions::plan_mission(s.mission);
  if (plan.trajectory.empty()) throw std::runtime_error(s.name + ": empty plan");
  double from = 0;
  for (std::size_t k = 0; k < plan.segment_waypoint.size(); ++k) {
    if (plan.segment_waypoint[k] == 0) {
      from = k + 1 < plan.segment_waypoint.size() ? plan.trajectory.segment_start_s(static_cast<int>(k + 1))
                                                  : plan.trajectory.duration_s();
    }
  }
  s.window_from_s = from;
  s.window_to_s = plan.trajectory.duration_s();
}

std::vector<Spec> experiments(const FlightCampaignOptions& o) {
  std::vector<Spec> out;
  const missions::Mission step_file = load_example(o.root_dir, "step_response.yaml");
  const missions::Mission trj_file = load_example(o.root_dir, "trajectory_gentle.yaml");
  const missions::Mission square_file = load_example(o.root_dir, "square_15m.yaml");
  for (const char* task : kTasks) {
    for (const char* cond : kConditions) {
      Spec s;
      s.task = task;
      s.condition = cond;
      s.name = std::string(task) + "/" + cond;
      s.scenario = scenario_of(cond);
      if (s.task == "hover") {
        missions::Mission m = load_example(o.root_dir, "hover.yaml");
        m.name = "campaign_hover";
        m.takeoff_height_m = 1.2;
        m.waypoints.clear();
        m.waypoints.push_back(settle_point(m));
        missions::MissionWaypoint w = settle_point(m);
        w.hold_s = o.quick ? 15.0 : 60.0;
        m.waypoints.push_back(w);
        s.mission = m;
      } else if (s.task == "step") {
        missions::Mission m = step_file;
        m.name = "campaign_step";
        // The file starts with its settling hold at the take-off point.
        if (o.quick) m.waypoints.resize(std::min<std::size_t>(3, m.waypoints.size()));
        s.mission = m;
      } else {
        missions::Mission m = trj_file;
        m.name = "campaign_trajectory";
        std::vector<missions::MissionWaypoint> w = {settle_point(m)};
        if (o.quick) {
          w.insert(w.end(), m.waypoints.begin(), m.waypoints.begin() + 3);
          w.push_back(m.waypoints.back());
        } else {
          w.insert(w.end(), m.waypoints.begin(), m.waypoints.end());
        }
        m.waypoints = w;
        s.mission = m;
      }
      out.push_back(std::move(s));
    }
  }
  {
    Spec s;
    s.task = "square";
    s.condition = "outdoor";
    s.name = "square";
    s.scenario = scenario_of("outdoor");
    missions::Mission m = square_file;
    m.name = "campaign_square";
    if (o.quick) {
      const double side_m = 5.0;
      for (missions::MissionWaypoint& w : m.waypoints) {
        w.p_w_m.x() = w.p_w_m.x() > 0 ? side_m : 0.0;
        w.p_w_m.y() = w.p_w_m.y() > 0 ? side_m : 0.0;
      }
      m.repeat = 1;
    }
    m.waypoints.insert(m.waypoints.begin(), settle_point(m));
    // The settling point is the square's last corner: with repeat, each lap closes there.
    s.mission = m;
    out.push_back(std::move(s));
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].seed = o.seed * 100 + i;
    set_window(out[i]);
  }
  if (!o.only.empty()) {
    std::vector<Spec> kept;
    for (Spec& s : out) {
      if (std::find(o.only.begin(), o.only.end(), s.name) != o.only.end()) kept.push_back(std::move(s));
    }
    out = std::move(kept);
  }
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string file_name_of(const std::string& name) {
  std::string f = name;
  std::replace(f.begin(), f.end(), '/', '_');
  return f;
}

// What the review does not take from a log: the mission's state changes (kestrel/mission_progress)
// and the forces (sim/air_force, control/external_wrench), each as (stamp ns, value).
struct LogExtras {
  std::vector<std::pair<std::int64_t, int>> states;
  std::vector<std::pair<std::int64_t, Eigen::Vector3d>> air_force_N, observer_force_N;
  // kestrel/status: (stamp, image latency p50, p99, its daemon's share p50, p99 [ms]) where the
  // daemon had samples.
  std::vector<std::tuple<std::int64_t, double, double, double, double>> image_latency_ms;
};

LogExtras read_extras(const std::string& log_path, const std::string& vehicle) {
  LogExtras out;
  log::FileSource source(log_path);
  log::StreamReader reader(source);
  log::MessageView m;
  const std::string prefix = "/" + vehicle + "/";
  const std::string progress = prefix + std::string(msgs::topics::kMissionProgress);
  const std::string air = prefix + std::string(msgs::topics::kSimAirForce);
  const std::string observer = prefix + std::string(msgs::topics::kExternalWrench);
  const std::string status = prefix + std::string(msgs::topics::kStatus);
  while (reader.next_message(m)) {
    const std::string& topic = m.channel->topic;
    try {
      if (topic == status) {
        auto st = dds::deserialize<msgs::VehicleStatus>(m.message->data);
        if (st->image_latency_samples > 0 && std::isfinite(st->image_latency_p50_ms)) {
          out.image_latency_ms.emplace_back(dds::from_ros_time(st->header.stamp), st->image_latency_p50_ms,
                                            st->image_latency_p99_ms, st->image_arrival_latency_p50_ms,
                                            st->image_arrival_latency_p99_ms);
        }
      } else if (topic == progress) {
        auto p = dds::deserialize<msgs::MissionProgress>(m.message->data);
        out.states.emplace_back(dds::from_ros_time(p->header.stamp), p->state);
      } else if (topic == air || topic == observer) {
        auto w = dds::deserialize<msgs::WrenchStamped>(m.message->data);
        const Eigen::Vector3d f(w->wrench.force.x, w->wrench.force.y, w->wrench.force.z);
        (topic == air ? out.air_force_N : out.observer_force_N).emplace_back(dds::from_ros_time(w->header.stamp), f);
      }
    } catch (const std::invalid_argument&) {
    }
  }
  std::stable_sort(out.states.begin(), out.states.end());
  return out;
}

// |mean of the horizontal force| over [from, to]; NaN without samples there.
double mean_horizontal_N(const std::vector<std::pair<std::int64_t, Eigen::Vector3d>>& s, std::int64_t from,
                         std::int64_t to) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (const auto& [t, f] : s) {
    if (t < from || t > to || !f.allFinite()) continue;
    sum += f.head<2>();
    ++n;
  }
  return n > 0 ? (sum / n).norm() : NAN;
}

std::optional<std::int64_t> first_state(const std::vector<std::pair<std::int64_t, int>>& states,
                                        std::initializer_list<int> wanted) {
  for (const auto& [t, s] : states) {
    if (std::find(wanted.begin(), wanted.end(), s) != wanted.end()) return t;
  }
  return std::nullopt;
}

const review::PoseSample* nearest(const review::PoseSeries& s, std::int64_t t_ns) {
  const review::PoseSample* best = nullptr;
  for (const review::PoseSample& p : s.samples) {
    if (!best || std::llabs(p.t_ns - t_ns) < std::llabs(best->t_ns - t_ns)) best = &p;
  }
  return best;
}

ExperimentResult fly(const FlightCampaignOptions& o, const Spec& s, int index, std::ostream* progress,
                     std::mutex& progress_mutex) {
  ExperimentResult r;
  r.name = s.name;
  r.task = s.task;
  r.condition = s.condition;
  r.seed = s.seed;
  const auto wall0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& line) {
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    *progress << "campaign: " << s.name << ": " << line << "\n" << std::flush;
  };
  const std::string base = file_name_of(s.name);
  const std::string mission_path = o.out_dir + "/missions/" + base + ".yaml";
  {
    std::ofstream f(mission_path);
    f << "# Written by kestrel demo --campaign (gcs/client/flight_campaign.cc) for " << s.name << ".\n"
      << missions::write_mission_yaml(s.mission);
    if (!f) throw std::runtime_error("cannot write " + mission_path);
  }
  r.log = o.out_dir + "/" + base + ".mcap";
  auto root = [&](const std::string& rel) { return o.root_dir + "/" + rel; };

  SimOptions so;
  so.vehicle = "cmp" + std::to_string(getpid()) + "_" + std::to_string(index);
  so.scenario = root(s.scenario);
  const bool vio = o.odometry == "vio";
  if (vio) {
    // The same condition with the simulated ZR300 on (its camera and IMU feed the VIO).
    so.scenario = o.out_dir + "/missions/" + base + ".scenario.yaml";
    std::ofstream f(so.scenario);
    f << "# Written by kestrel demo --campaign --odometry vio: " << s.scenario << " with the ZR300 on.\n"
      << "extends: " << root(s.scenario) << "\n"
      << "zr300:\n  enabled: true\n";
    if (!f) throw std::runtime_error("cannot write " + so.scenario);
  }
  // The VIO's parameter set: the paper's outdoor (farm-like) set outdoors, else the indoor one.
  const std::string vio_config =
      !o.vio_config.empty() ? o.vio_config
                            : root(s.condition == "outdoor" ? "config/vio_outdoor.yaml" : "config/vio_indoor.yaml");
  so.seed = s.seed;
  so.lockstep = true;
  so.sim_nice = o.sim_nice;
  so.lockstep_max_speed = o.lockstep_max_speed;
  so.bin_dir = o.bin_dir;
  so.log_to_files = true;
  so.daemon_args = {"--odometry",        o.odometry,
                    "--n1-config",       root("config/n1_driver.yaml"),
                    "--nmpc-config",     root("config/nmpc.yaml"),
                    "--observer-config", root("config/disturbance_observer.yaml"),
                    "--flight-config",   root("config/flight.yaml"),
                    "--calibration",     root("config/calibration/m100_sim.yaml"),
                    "--publish-sim-truth",
                    "--lockstep-hold-for-mission"};
  if (vio) {
    so.daemon_args.insert(so.daemon_args.end(),
                          {"--vi-sensor", "sim", "--vi-calibration", root("calib/params/zr300_sim.yaml"),
                           "--vi-image-rate", "0", "--vio-config", vio_config,
                           "--fusion-config", root("config/fusion_sim.yaml"),
                           "--estimator-config", root("config/estimator.yaml")});
  }
  if (!o.vehicle_params.empty()) so.daemon_args.insert(so.daemon_args.end(), {"--vehicle-params", o.vehicle_params});

  dds::Participant participant;
  log::RecorderOptions ro;
  ro.vehicle = so.vehicle;
  ro.keep_all = true;  // lockstep runs many times real time: lose nothing
  ro.config = {{"scenario.yaml", read_text(so.scenario)},
               {"mission.yaml", read_text(mission_path)},
               {"nmpc.yaml", read_text(root("config/nmpc.yaml"))},
               {"disturbance_observer.yaml", read_text(root("config/disturbance_observer.yaml"))},
               {"flight.yaml", read_text(root("config/flight.yaml"))},
               {"m100_sim.yaml", read_text(root("config/calibration/m100_sim.yaml"))}};
  if (vio) {
    ro.config["vio.yaml"] = read_text(vio_config);
    ro.config["fusion_sim.yaml"] = read_text(root("config/fusion_sim.yaml"));
    ro.config["estimator.yaml"] = read_text(root("config/estimator.yaml"));
    ro.config["zr300_sim.yaml"] = read_text(root("calib/params/zr300_sim.yaml"));
  }
  log::Recorder recorder(participant, ro);
  recorder.open(r.log);
  std::atomic<bool> recording{true};
  std::thread rec_thread([&] {
    while (recording) recorder.spin_once(20 * kNsPerMs);
  });
  auto stop_recording = [&] {
    if (!recording) return;
    recording = false;
    rec_thread.join();
    r.messages = recorder.close().messages;
  };

  SimRunner runner(so);
  try {
    runner.start();
    dds::Reader<msgs::VehicleStatus> status(participant, dds::topic_name(so.vehicle, msgs::topics::kStatus),
                                            msgs::QosProfile::kLatched);
    // Ready: link up and in control (the daemon then holds the simulated time for the mission).
    const std::int64_t give_up = time::monotonic_ns() + 60 * kNsPerS;
    bool ready = false;
    while (!ready && time::monotonic_ns() < give_up && !interrupted()) {
      if (auto why = runner.check()) throw std::runtime_error(*why);
      auto st = status.take(100 * kNsPerMs);
      if (!st) continue;
      r.odometry_source = dds::str((**st).odometry_source);
      // With VIO: its static start-up done (the daemon then holds the simulated time).
      const std::string estimator(dds::str((**st).estimator_state));
      ready = (**st).link_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP &&
              (**st).authority_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED &&
              (!vio || estimator == "tracking");
    }
    if (!ready) {
      throw std::runtime_error(std::string("the vehicle was not ready (link up, in control") +
                               (vio ? ", estimator tracking" : "") + ") within 60 s");
    }
    say("ready (odometry " + r.odometry_source + "), flying " + mission_path);
    MissionTransferArgs a;
    a.vehicle = so.vehicle;
    a.file = mission_path;
    a.json = true;
    a.wait = true;
    a.timeout_s = o.experiment_timeout_s;
    std::ostringstream out, err;
    const int code = run_mission_run(a, out, err);
    if (code != 0) {
      std::string last;
      std::istringstream lines(out.str());
      for (std::string l; std::getline(lines, l);) last = l;
      throw std::runtime_error("mission run exited " + std::to_string(code) + ": " + last + " " + err.str());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last samples in flight
    stop_recording();
  } catch (const std::exception& e) {
    r.error = e.what();
    r.error += " (logs: " + runner.run_dir() + ")";
  }
  stop_recording();
  // The children's logs beside the flight log.
  for (const char* name : {"kestrel-sim", "kestreld"}) {
    std::error_code ec;
    const std::string from = runner.run_dir() + "/" + name + ".log";
    fs::copy_file(from, o.out_dir + "/" + base + "." + name + ".log", fs::copy_options::overwrite_existing, ec);
  }
  runner.stop();
  if (r.error.empty()) {
    try {
      evaluate_flight_log(r, s.window_from_s, s.window_to_s);
    } catch (const std::exception& e) {
      r.error = std::string("evaluation: ") + e.what();
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (r.error.empty()) {
    char line[256];
    std::snprintf(line, sizeof line, "done in %.1f s wall: control pose %.4f m, estimation pose %.4f m",
                  r.wall_s, r.control.pose_m, r.estimation.pose_m);
    say(line);
  } else {
    say("FAILED: " + r.error);
  }
  return r;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Rounded so that the figures compare equal as printed (0.1 um, 1e-7 deg).
double rounded(double v) { return std::isfinite(v) ? std::round(v * 1e7) / 1e7 : v; }

nlohmann::json axes_json(const review::RmsTable& t, bool attitude) {
  return {{"pose", num(rounded(t.pose_m))},
          {"x", num(rounded(t.x_m))},
          {"y", num(rounded(t.y_m))},
          {"z", num(rounded(t.z_m))},
          {"roll", num(attitude ? rounded(t.roll_deg) : NAN)},
          {"pitch", num(attitude ? rounded(t.pitch_deg) : NAN)},
          {"yaw", num(rounded(t.yaw_deg))}};
}

nlohmann::json paper_json(const PaperTable& p) {
  nlohmann::json j;
  for (const auto& [task, conds] : p) {
    for (const auto& [cond, v] : conds) {
      for (int a = 0; a < 7; ++a) j[task][cond][kAxes[a]] = num(v[a]);
    }
  }
  return j;
}

}  // namespace

std::optional<std::string> FlightCampaignOptions::validate() const {
  if (odometry != "sim-truth" && odometry != "vio") return "odometry must be sim-truth or vio, not '" + odometry + "'";
  if (jobs < 1 || jobs > 8) return "jobs must be 1..8";
  if (sim_nice < 0 || sim_nice > 19) return "sim nice must be 0..19";
  if (out_dir.empty()) return "an output folder is needed";
  if (!fs::is_directory(root_dir + "/missions/examples")) return "no missions/examples in '" + root_dir + "'";
  if (!(experiment_timeout_s > 0)) return "the experiment timeout must be > 0 s";
  for (const std::string& name : only) {
    const bool known = name == "square" || [&] {
      for (const char* task : kTasks) {
        for (const char* cond : kConditions) {
          if (name == std::string(task) + "/" + cond) return true;
        }
      }
      return false;
    }();
    if (!known) {
      return "--only: no experiment '" + name + "' (TASK/CONDITION with TASK hover, step, trajectory and "
             "CONDITION indoor, indoor_wind, outdoor; or square)";
    }
  }
  return std::nullopt;
}

bool FlightCampaignResult::ok() const {
  if (experiments.empty()) return false;
  for (const ExperimentResult& e : experiments) {
    if (!e.error.empty()) return false;
  }
  return true;
}

void evaluate_flight_log(ExperimentResult& r, double window_from_s, double window_to_s) {
  const review::FlightReview fr = review::review_log(r.log);
  if (fr.vehicles.size() != 1) throw std::runtime_error(r.log + ": expected one vehicle");
  const review::VehicleReview& v = fr.vehicles.front();
  if (!v.ground_truth.present()) throw std::runtime_error(r.log + ": no ground truth (sim/ground_truth)");
  if (!v.reference.present()) throw std::runtime_error(r.log + ": no reference (control/reference)");
  const LogExtras extras = read_extras(r.log, v.vehicle);
  const auto& states = extras.states;
  const auto running = first_state(states, {kestrel_msgs_msg_dds__MissionProgress_Constants_STATE_RUNNING});
  const auto taking_off = first_state(states, {kestrel_msgs_msg_dds__MissionProgress_Constants_STATE_TAKING_OFF});
  const auto landed = first_state(states, {kestrel_msgs_msg_dds__MissionProgress_Constants_STATE_DONE});
  const auto landing = first_state(states, {kestrel_msgs_msg_dds__MissionProgress_Constants_STATE_LANDING,
                                            kestrel_msgs_msg_dds__MissionProgress_Constants_STATE_DONE});
  if (!running || !taking_off || !landed) throw std::runtime_error(r.log + ": the mission's states are not all in the log");
  const std::int64_t from = *running + static_cast<std::int64_t>(std::llround(window_from_s * 1e9));
  std::int64_t to = *running + static_cast<std::int64_t>(std::llround(window_to_s * 1e9));
  if (landing) to = std::min(to, *landing);
  r.window_s = static_cast<double>(to - from) * 1e-9;
  r.mission_s = static_cast<double>(*landed - *taking_off) * 1e-9;
  r.control = review::compare(v.reference, v.ground_truth, from, to);
  r.air_force_true_N = mean_horizontal_N(extras.air_force_N, from, to);
  r.air_force_observer_N = mean_horizontal_N(extras.observer_force_N, from, to);
  {
    // Median of the status windows' p50, largest of their p99 (NaN-safe: fmax).
    std::vector<double> p50, share50;
    for (const auto& [t, a, b, c, d] : extras.image_latency_ms) {
      if (t < from || t > to) continue;
      p50.push_back(a);
      r.image_latency_p99_ms = std::fmax(r.image_latency_p99_ms, b);
      if (std::isfinite(c)) share50.push_back(c);
      r.image_arrival_latency_p99_ms = std::fmax(r.image_arrival_latency_p99_ms, d);
    }
    const auto median = [](std::vector<double>& v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    if (!p50.empty()) r.image_latency_p50_ms = median(p50);
    if (!share50.empty()) r.image_arrival_latency_p50_ms = median(share50);
  }
  if (v.estimate.present()) r.estimation = review::compare(v.estimate, v.ground_truth, from, to);
  // Path and drift over the whole mission (take-off to landed).
  double length = 0;
  const review::PoseSample* prev = nullptr;
  for (const review::PoseSample& p : v.ground_truth.samples) {
    if (p.t_ns < *taking_off || p.t_ns > *landed) continue;
    if (prev) length += (p.p_w_b_m - prev->p_w_b_m).norm();
    prev = &p;
  }
  r.path_length_m = length;
  if (v.estimate.present()) {
    const review::PoseSample* e0 = nearest(v.estimate, *taking_off);
    const review::PoseSample* e1 = nearest(v.estimate, *landed);
    const review::PoseSample* g0 = nearest(v.ground_truth, *taking_off);
    const review::PoseSample* g1 = nearest(v.ground_truth, *landed);
    if (e0 && e1 && g0 && g1) {
      r.drift_m = ((e1->p_w_b_m - e0->p_w_b_m) - (g1->p_w_b_m - g0->p_w_b_m)).norm();
      if (length > 0) r.drift_percent = 100.0 * r.drift_m / length;
    }
  }
}

FlightCampaignResult run_flight_campaign(const FlightCampaignOptions& options, std::ostream* progress) {
  FlightCampaignOptions o = options;
  if (o.bin_dir.empty()) o.bin_dir = executable_dir();
  if (auto e = o.validate()) throw std::runtime_error(*e);
  fs::create_directories(o.out_dir + "/missions");
  const std::vector<Spec> specs = experiments(o);
  FlightCampaignResult result;
  result.odometry = o.odometry;
  result.quick = o.quick;
  result.seed = o.seed;
  result.out_dir = o.out_dir;
  result.experiments.resize(specs.size());
  const auto wall0 = std::chrono::steady_clock::now();
  std::mutex progress_mutex;
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < specs.size(); i = next++) {
      if (interrupted()) {
        result.experiments[i].name = specs[i].name;
        result.experiments[i].error = "interrupted";
        continue;
      }
      try {
        result.experiments[i] = fly(o, specs[i], static_cast<int>(i), progress, progress_mutex);
      } catch (const std::exception& e) {
        result.experiments[i].name = specs[i].name;
        result.experiments[i].task = specs[i].task;
        result.experiments[i].condition = specs[i].condition;
        result.experiments[i].error = e.what();
      }
    }
  };
  std::vector<std::thread> workers;
  for (int j = 0; j < std::min<int>(o.jobs, static_cast<int>(specs.size())); ++j) workers.emplace_back(worker);
  for (std::thread& t : workers) t.join();
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  for (const ExperimentResult& e : result.experiments) {
    if (e.task == "square") result.drift_percent = e.drift_percent;
  }
  std::ofstream(o.out_dir + "/campaign.json") << to_json(result).dump(2) << "\n";
  return result;
}

nlohmann::json to_json(const FlightCampaignResult& r) {
  nlohmann::json control = nlohmann::json::object(), estimation = nlohmann::json::object(),
                 flights = nlohmann::json::array();
  for (const ExperimentResult& e : r.experiments) {
    if (e.error.empty() && e.task != "square") {
      const bool attitude = e.task != "step";  // as the paper: no attitude figures for steps
      control[e.task][e.condition] = axes_json(e.control, attitude);
      estimation[e.task][e.condition] = axes_json(e.estimation, attitude);
    }
    flights.push_back({{"name", e.name},
                       {"seed", e.seed},
                       {"log", e.log},
                       {"error", e.error},
                       {"odometry_source", e.odometry_source},
                       {"window_s", rounded(e.window_s)},
                       {"mission_s", rounded(e.mission_s)},
                       {"path_length_m", num(rounded(e.path_length_m))},
                       {"drift_m", num(rounded(e.drift_m))},
                       {"air_force_N", {{"simulated", num(rounded(e.air_force_true_N))},
                                        {"observer", num(rounded(e.air_force_observer_N))}}},
                       {"image_latency_ms", {{"p50", num(rounded(e.image_latency_p50_ms))},
                                             {"p99", num(rounded(e.image_latency_p99_ms))},
                                             {"daemon_p50", num(rounded(e.image_arrival_latency_p50_ms))},
                                             {"daemon_p99", num(rounded(e.image_arrival_latency_p99_ms))}}},
                       {"reference_samples", e.control.samples},
                       {"estimate_samples", e.estimation.samples},
                       {"messages", e.messages}});
  }
  return {{"control", control},
          {"estimation", estimation},
          {"drift_percent", num(rounded(r.drift_percent))},
          {"paper_control", paper_json(paper_control())},
          {"paper_estimation", paper_json(paper_estimation())},
          {"paper_drift_percent", kPaperDrift_percent},
          {"odometry", r.odometry},
          {"quick", r.quick},
          {"seed", r.seed},
          {"experiments", flights}};
}

std::string format_flight_campaign(const FlightCampaignResult& r) {
  std::string out;
  char line[512];
  const bool truth = r.odometry == "sim-truth";
  std::snprintf(line, sizeof line,
                "Flight campaign (%s, seed %llu): kestrel-sim + kestreld in lockstep, missions over DDS, "
                "tables from the recorded logs (%s)\nODOMETRY: %s\n",
                r.quick ? "quick" : "full", static_cast<unsigned long long>(r.seed), r.out_dir.c_str(),
                truth ? "sim-truth = THE SIMULATOR'S GROUND TRUTH (no VIO, no fusion: the estimation "
                        "table is zero by construction)"
                      : "vio = VIO + fusion in the loop (the full stack)");
  out += line;
  std::map<std::string, std::map<std::string, const ExperimentResult*>> by;
  for (const ExperimentResult& e : r.experiments) by[e.task][e.condition] = &e;
  auto table = [&](const char* title, bool control, const PaperTable& paper) {
    out += "\n";
    out += title;
    out += " (ours / paper)\n";
    std::snprintf(line, sizeof line, "%-6s", "");
    out += line;
    for (const char* task : kTasks) {
      for (const char* c : kConditions) {
        std::snprintf(line, sizeof line, " %-17s", (std::string(task).substr(0, 4) + "/" + c).c_str());
        out += line;
      }
    }
    out += " unit\n";
    for (int a = 0; a < 7; ++a) {
      std::snprintf(line, sizeof line, "%-6s", kAxes[a]);
      out += line;
      for (const char* task : kTasks) {
        for (const char* c : kConditions) {
          const ExperimentResult* e = by.count(task) && by[task].count(c) ? by[task][c] : nullptr;
          char cell[64];
          if (!e) {
            std::snprintf(cell, sizeof cell, "(not flown)");  // --only
          } else if (!e->error.empty()) {
            std::snprintf(cell, sizeof cell, "FAILED");
          } else {
            const review::RmsTable& t = control ? e->control : e->estimation;
            double ours[] = {t.pose_m, t.x_m, t.y_m, t.z_m, t.roll_deg, t.pitch_deg, t.yaw_deg};
            if (std::string(task) == "step" && (a == 4 || a == 5)) ours[a] = NAN;
            const double p = paper.at(task).at(c)[a];
            if (!std::isfinite(ours[a])) std::snprintf(cell, sizeof cell, "---");
            else if (std::isfinite(p)) std::snprintf(cell, sizeof cell, "%.4f/%.3f", ours[a], p);
            else std::snprintf(cell, sizeof cell, "%.4f/---", ours[a]);
          }
          std::snprintf(line, sizeof line, " %-17s", cell);
          out += line;
        }
      }
      out += a < 4 ? " m\n" : " deg\n";
    }
    std::snprintf(line, sizeof line, "%-6s", "win s");
    out += line;
    for (const char* task : kTasks) {
      for (const char* c : kConditions) {
        const ExperimentResult* e = by.count(task) && by[task].count(c) ? by[task][c] : nullptr;
        std::snprintf(line, sizeof line, " %-17.1f", e ? e->window_s : 0.0);
        out += line;
      }
    }
    out += "\n";
  };
  table("Control performance, RMS of reference vs ground truth", true, paper_control());
  table("State estimation performance, RMS of estimate vs ground truth", false, paper_estimation());
  for (const ExperimentResult& e : r.experiments) {
    if (e.name != "hover/indoor_wind" || !e.error.empty()) continue;
    std::snprintf(line, sizeof line,
                  "\nDisturbance observer, hover in the fan: mean horizontal force %.3f N estimated vs %.3f N "
                  "simulated (%+.1f %%)\n",
                  e.air_force_observer_N, e.air_force_true_N,
                  100.0 * (e.air_force_observer_N - e.air_force_true_N) / e.air_force_true_N);
    out += line;
  }
  {
    // kestreld's exposure -> setpoint latency (its status, over each flight's window).
    std::vector<double> p50, share50;
    double p99 = NAN, share99 = NAN;
    for (const ExperimentResult& e : r.experiments) {
      if (!e.error.empty() || std::isnan(e.image_latency_p50_ms)) continue;
      p50.push_back(e.image_latency_p50_ms);
      p99 = std::fmax(p99, e.image_latency_p99_ms);
      if (std::isfinite(e.image_arrival_latency_p50_ms)) share50.push_back(e.image_arrival_latency_p50_ms);
      share99 = std::fmax(share99, e.image_arrival_latency_p99_ms);
    }
    if (!p50.empty()) {
      std::sort(p50.begin(), p50.end());
      std::sort(share50.begin(), share50.end());
      std::snprintf(line, sizeof line,
                    "\nImage exposure -> setpoint written (kestreld, every flight): p50 %.1f ms (median of the "
                    "flights, range %.1f-%.1f), p99 %.1f ms (worst flight); the daemon's share (frame read -> "
                    "setpoint written): p50 %.1f ms, p99 %.1f ms\n",
                    p50[p50.size() / 2], p50.front(), p50.back(), p99,
                    share50.empty() ? NAN : share50[share50.size() / 2], share99);
      out += line;
    }
  }
  for (const ExperimentResult& e : r.experiments) {
    if (e.task != "square") continue;
    if (e.error.empty()) {
      std::snprintf(line, sizeof line,
                    "\nLong flight (square, outdoor): %.1f m flown in %.1f s, drift %.3f m = %.3f %% of the "
                    "distance (paper: %.2f %%)\n",
                    e.path_length_m, e.mission_s, e.drift_m, e.drift_percent, kPaperDrift_percent);
    } else {
      std::snprintf(line, sizeof line, "\nLong flight (square): FAILED\n");
    }
    out += line;
  }
  for (const ExperimentResult& e : r.experiments) {
    if (!e.error.empty()) out += "FAILED " + e.name + ": " + e.error + "\n";
  }
  std::snprintf(line, sizeof line, "\n%zu flights in %.1f s wall\n", r.experiments.size(), r.wall_s);
  out += line;
  return out;
}

int run_flight_campaign_command(FlightCampaignOptions o, bool json, std::ostream& out, std::ostream& err) {
  if (o.out_dir.empty()) o.out_dir = "campaign-" + o.odometry + (o.quick ? "-quick" : "");
  if (auto e = o.validate()) {
    err << "kestrel demo: " << *e << "\n";
    return 2;
  }
  if (!json) {
    err << "kestrel demo: flight campaign (" << (o.quick ? "quick" : "full") << "), odometry " << o.odometry
        << (o.odometry == "sim-truth" ? " (THE SIMULATOR'S GROUND TRUTH)" : " (VIO + fusion)") << ", seed "
        << o.seed << ", " << o.jobs << " at a time, logs in " << o.out_dir << "\n";
  }
  FlightCampaignResult r;
  try {
    r = run_flight_campaign(o, json ? nullptr : &err);
  } catch (const std::exception& e) {
    err << "kestrel demo: " << e.what() << "\n";
    return 1;
  }
  if (json) {
    out << to_json(r).dump() << std::endl;
  } else {
    out << format_flight_campaign(r) << std::flush;
  }
  return r.ok() ? 0 : 1;
}

}  // namespace kestrel::gcs
