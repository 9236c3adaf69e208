// The guided calibration procedures and the identification flight end to end: kestrel-sim
// (scenarios with non-default hidden trim, dead zones and vehicle parameters) and kestreld
// --odometry sim-truth in lockstep, driven by the `kestrel` program over DDS.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/sysid/excitation.h"
#include "calib/sysid/sysid.h"
#include "common/dds/participant.h"
#include "daemon/calibration/vehicle_params.h"
#include "daemon/flight/actuator_calibration.h"
#include "gcs/calib_cli/sysid_cli.h"
#include "gcs/client/flight_campaign.h"
#include "gcs/client/process.h"
#include "gcs/client/sim_runner.h"
#include "common/recorder/recorder.h"
#include "sim/truth/truth_page.h"
#include "tests/support/kestrel_cli.h"
#include "sim/vehicle/scenario.h"

namespace kestrel {
namespace {

namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / M_PI;

std::string source_path(const std::string& rel) { return std::string(KESTREL_SOURCE_DIR) + "/" + rel; }
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

using test::run_shell;

class CalibProcedures : public ::testing::Test {
 protected:
  void start(const std::string& scenario, bool with_calibration, double max_speed = 0) {
    dir_ = fs::temp_directory_path() / ("kestrel_calib_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    cal_path_ = (dir_ / "m100.yaml").string();
    fs::copy_file(source_path("config/calibration/m100_sim.yaml"), cal_path_,
                  fs::copy_options::overwrite_existing);
    if (!calibration_text_.empty()) std::ofstream(cal_path_, std::ios::trunc) << calibration_text_;
    gcs::SimOptions o;
    o.vehicle = "cp_" + std::to_string(getpid());
    o.scenario = source_path("sim/scenarios/" + scenario);
    o.lockstep = true;
    o.lockstep_max_speed = max_speed;
    o.bin_dir = KESTREL_BIN_DIR;
    o.log_to_files = true;
    o.daemon_args = {"--odometry",        "sim-truth",
                     "--n1-config",       source_path("config/n1_driver.yaml"),
                     "--nmpc-config",     source_path("config/nmpc.yaml"),
                     "--observer-config", source_path("config/disturbance_observer.yaml"),
                     "--flight-config",   source_path("config/flight.yaml")};
    if (with_calibration) {
      o.daemon_args.push_back("--calibration");
      o.daemon_args.push_back(cal_path_);
    }
    vehicle_ = o.vehicle;
    runner_ = std::make_unique<gcs::SimRunner>(o);
    runner_->start();
    scenario_ = sim::load_scenario(o.scenario);
  }
  void TearDown() override {
    if (runner_) runner_->stop();
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }
  std::string kestrel(const std::string& args) const {
    return std::string(KESTREL_BIN_DIR) + "/kestrel " + args + " --vehicle " + vehicle_;
  }
  std::string logs() const { return runner_ ? runner_->run_dir() : ""; }
  void interrupt_and_check(const std::vector<std::string>& args, int after_ms);

  fs::path dir_;
  std::string cal_path_;
  std::string calibration_text_;  // the calibration file's text if set before start()
  std::string vehicle_;
  sim::Scenario scenario_;
  std::unique_ptr<gcs::SimRunner> runner_;
};

// GIVEN kestreld flying on an actuator calibration written by `calib trim` 200 days ago
//       (prearm.max_calibration_age_days 90)
// WHEN `kestrel preflight` and `kestrel takeoff` run
// THEN preflight exits 1 and names the stale calibration, its age and what to redo; take-off is
//      refused with the same reason; AND with a calibration written today preflight passes (0)
TEST_F(CalibProcedures, PreflightRefusesAStaleCalibrationAndSaysWhich) {
  const flight::ActuatorCalibration shipped =
      flight::load_actuator_calibration(source_path("config/calibration/m100_sim.yaml"));
  const std::time_t old_s = std::time(nullptr) - 200 * 86400;
  char old_date[32];
  std::strftime(old_date, sizeof old_date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&old_s));
  calibration_text_ = flight::versioned_calibration_text(shipped, shipped, "trim (kestrel calib trim)", old_date);
  start("hover_indoor.yaml", true);
  auto [out, code] = run_shell(kestrel("preflight --json --timeout 20") + " 2>&1");
  EXPECT_EQ(code, 1) << out << " logs: " << logs();
  const nlohmann::json j = nlohmann::json::parse(out.substr(out.find('{')), nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << out;
  EXPECT_FALSE(j["ready"].get<bool>());
  bool named = false;
  for (const nlohmann::json& f : j["failures"]) {
    const std::string r = f["reason"];
    if (f["category"] == "calibration" && r.find(cal_path_) != std::string::npos &&
        r.find("200.0 days old") != std::string::npos && r.find("redo kestrel calib trim") != std::string::npos) {
      named = true;
    }
  }
  EXPECT_TRUE(named) << j.dump(2);
  auto [text, text_code] = run_shell(kestrel("preflight") + " 2>&1");
  EXPECT_EQ(text_code, 1);
  EXPECT_NE(text.find("NOT ready for autonomous flight"), std::string::npos) << text;
  EXPECT_NE(text.find("calibration: stale calibration: actuator calibration"), std::string::npos) << text;
  auto [t_out, t_code] = run_shell(kestrel("takeoff --wait --json --timeout 20") + " 2>&1");
  EXPECT_EQ(t_code, 4) << t_out;
  EXPECT_NE(t_out.find("stale calibration"), std::string::npos) << t_out;
  runner_->stop();
  runner_.reset();

  // Written today: current.
  const std::time_t now_s = std::time(nullptr);
  char today[32];
  std::strftime(today, sizeof today, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now_s));
  calibration_text_ = flight::versioned_calibration_text(shipped, shipped, "trim (kestrel calib trim)", today);
  start("hover_indoor.yaml", true);
  auto [ok_out, ok_code] = run_shell(kestrel("preflight --timeout 20") + " 2>&1");
  EXPECT_EQ(ok_code, 0) << ok_out << " logs: " << logs();
  EXPECT_NE(ok_out.find("ready for autonomous flight"), std::string::npos) << ok_out;
}

// GIVEN the simulator with a hidden trim of roll -1.237, pitch 2.887 command-deg (not the file's
//       1.546 / 2.062) and kestreld flying on the file
// WHEN `kestrel calib trim --yes --json` runs
// THEN it finds the trim within 10 %, verifies it, writes version 1 with the old values under
//      history, and the controller's own roll/pitch command (what the trim error cost) is near 0
TEST_F(CalibProcedures, TrimFindsTheHiddenOffsetAndWritesItVersioned) {
  start("calib_hidden.yaml", true);
  const std::string before = read_text(cal_path_);
  const double k = scenario_.quirks.trim_tilt_per_cog_offset_deg_per_m;
  const double true_pitch = k * scenario_.quirks.cog_offset_b_m.x() / scenario_.vehicle.attitude_gain;
  const double true_roll = -k * scenario_.quirks.cog_offset_b_m.y() / scenario_.vehicle.attitude_gain;
  auto [out, code] = run_shell(kestrel("calib trim --yes --json --hover-s 8 --settle-s 3") + " 2>&1");
  ASSERT_EQ(code, 0) << out << " logs: " << logs();
  const nlohmann::json j = nlohmann::json::parse(out.substr(out.find('{')));
  const double roll = j["first_hover"]["trim_roll_deg"], pitch = j["first_hover"]["trim_pitch_deg"];
  std::printf("trim: found roll %.4f (truth %.4f, +- %.4f), pitch %.4f (truth %.4f, +- %.4f) deg; "
              "errors %.2f %% / %.2f %%\n",
              roll, true_roll, j["first_hover"]["trim_roll_std_deg"].get<double>(), pitch, true_pitch,
              j["first_hover"]["trim_pitch_std_deg"].get<double>(),
              100.0 * std::abs(roll - true_roll) / std::abs(true_roll),
              100.0 * std::abs(pitch - true_pitch) / std::abs(true_pitch));
  std::printf("trim: controller's own command before roll %.3f pitch %.3f deg, after roll %.3f pitch "
              "%.3f deg; horizontal position error before %.4f m, after %.4f m\n",
              j["first_hover"]["desired_roll_deg"].get<double>(), j["first_hover"]["desired_pitch_deg"].get<double>(),
              j["second_hover"]["desired_roll_deg"].get<double>(), j["second_hover"]["desired_pitch_deg"].get<double>(),
              j["first_hover"]["horizontal_position_error_m"].get<double>(),
              j["second_hover"]["horizontal_position_error_m"].get<double>());
  EXPECT_NEAR(roll, true_roll, 0.10 * std::abs(true_roll));
  EXPECT_NEAR(pitch, true_pitch, 0.10 * std::abs(true_pitch));
  EXPECT_TRUE(j["verified"].get<bool>());
  EXPECT_LT(std::abs(j["second_hover"]["desired_roll_deg"].get<double>()), 0.2);
  EXPECT_LT(std::abs(j["second_hover"]["desired_pitch_deg"].get<double>()), 0.2);

  const flight::ActuatorCalibration written = flight::load_actuator_calibration(cal_path_);
  EXPECT_EQ(written.version, 1);
  EXPECT_NE(written.procedure.find("trim"), std::string::npos);
  EXPECT_FALSE(written.date.empty());
  EXPECT_NEAR(written.trim_roll_deg, roll, 1e-9);
  ASSERT_EQ(written.history.size(), 1u);
  const flight::ActuatorCalibration old = flight::parse_actuator_calibration(before);
  EXPECT_EQ(written.history[0].trim_roll_deg, old.trim_roll_deg);
  EXPECT_EQ(written.history[0].trim_pitch_deg, old.trim_pitch_deg);
  EXPECT_EQ(written.dead_zone_thrust_pct, old.dead_zone_thrust_pct);  // untouched by trim
}

// GIVEN the simulator with hidden dead zones roll/pitch 1.25 deg, yaw rate 6.5 deg/s, thrust 3 %
// WHEN `kestrel calib deadzone --yes --json` sweeps roll, yaw rate and thrust
// THEN each range is found within 5 % and written (version 1)
TEST_F(CalibProcedures, DeadzoneFindsTheHiddenRanges) {
  start("calib_hidden.yaml", true);
  auto [out, code] = run_shell(
      kestrel("calib deadzone --yes --json --axes roll,yaw_rate,thrust") + " 2>&1");
  ASSERT_EQ(code, 0) << out << " logs: " << logs();
  const nlohmann::json j = nlohmann::json::parse(out.substr(out.find('{')));
  const sim::QuirkParams& q = scenario_.quirks;
  const std::array<std::pair<const char*, double>, 3> truth = {
      std::pair{"roll", q.dead_zone_roll_pitch_deg}, {"yaw_rate", q.dead_zone_yaw_rate_degps},
      {"thrust", q.dead_zone_thrust_pct}};
  for (const auto& [axis, value] : truth) {
    const double found = j["axes"][axis]["half_width"];
    std::printf("dead zone %s: found %.4f +- %.4f (truth %.4f): error %.2f %%\n", axis, found,
                j["axes"][axis]["resolution"].get<double>(), value, 100.0 * std::abs(found - value) / value);
    EXPECT_NEAR(found, value, 0.05 * value) << axis;
  }
  const flight::ActuatorCalibration written = flight::load_actuator_calibration(cal_path_);
  EXPECT_EQ(written.version, 1);
  EXPECT_NEAR(written.dead_zone_thrust_pct, j["axes"]["thrust"]["half_width"].get<double>(), 1e-9);
  ASSERT_EQ(written.history.size(), 1u);
  EXPECT_EQ(written.history[0].dead_zone_thrust_pct, 2.25);
}

// Runs `kestrel calib ARGS --yes --json`, SIGINTs it after `after_ms` (wall, in the middle of
// the procedure at 20x real time), and checks: exit 130, outcome "interrupted" with the
// compensation reverted, the calibration file byte-identical, and the vehicle hovering (holding,
// slow) a few simulated seconds later.
void CalibProcedures::interrupt_and_check(const std::vector<std::string>& args, int after_ms) {
  const std::string before = read_text(cal_path_);
  const fs::path out_path = dir_ / "procedure.json";
  std::vector<std::string> argv = {std::string(KESTREL_BIN_DIR) + "/kestrel", "calib"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--yes", "--json", "--vehicle", vehicle_});
  gcs::ChildProcess child("kestrel", argv, out_path.string());
  std::this_thread::sleep_for(std::chrono::milliseconds(after_ms));
  ASSERT_TRUE(child.running()) << read_text(out_path.string());
  ::kill(child.pid(), SIGINT);
  for (int i = 0; i < 200 && child.running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_FALSE(child.running());
  EXPECT_NE(child.exit_description().find("130"), std::string::npos) << child.exit_description();
  const std::string text = read_text(out_path.string());
  ASSERT_NE(text.find('{'), std::string::npos) << text;
  const nlohmann::json j = nlohmann::json::parse(text.substr(text.find('{')));
  EXPECT_EQ(j["outcome"], "interrupted") << text;
  EXPECT_EQ(j["revert"], "done") << text;
  EXPECT_EQ(read_text(cal_path_), before);
  // Hovering: a few simulated seconds later the vehicle holds still near where it was.
  sim::TruthReader truth(sim::default_truth_path(vehicle_));
  const auto t0 = truth.read();
  ASSERT_TRUE(t0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t1 = truth.read();
  ASSERT_TRUE(t1);
  std::printf("%s interrupted: %.2f s later, moved %.4f m, speed %.4f m/s, height %.3f m\n",
              args.front().c_str(), static_cast<double>(t1->t_ns - t0->t_ns) * 1e-9,
              (t1->p_w_b_m - t0->p_w_b_m).norm(), t1->v_w_b_mps.norm(), t1->p_w_b_m.z());
  EXPECT_GT(t1->t_ns, t0->t_ns);
  EXPECT_LT(t1->v_w_b_mps.norm(), 0.2);
  EXPECT_GT(t1->p_w_b_m.z(), 1.0);
  EXPECT_LT((t1->p_w_b_m - t0->p_w_b_m).norm(), 0.3);
}

// GIVEN a trim procedure under way
// WHEN the kestrel process gets SIGINT mid-procedure
// THEN it exits 130, the calibration file is byte-identical and the vehicle hovers (holding, slow)
TEST_F(CalibProcedures, InterruptLeavesTheFileAndTheVehicleHovering) {
  start("calib_hidden.yaml", true, 20.0);  // 20x real time: the interrupt lands mid-procedure
  interrupt_and_check({"trim", "--hover-s", "30", "--settle-s", "2"}, 2500);  // in the first hovers
}

// The same for the dead-zone sweep (in its doublets) and the excitation flights (in their chirps).
TEST_F(CalibProcedures, InterruptingTheDeadzoneSweepLeavesTheFileAndTheVehicleHovering) {
  start("calib_hidden.yaml", true, 20.0);
  interrupt_and_check({"deadzone"}, 2500);
}

TEST_F(CalibProcedures, InterruptingTheExcitationLeavesTheFileAndTheVehicleHovering) {
  start("calib_hidden.yaml", true, 20.0);
  interrupt_and_check({"excite", "--chirp-s", "30"}, 2500);
}

// And for the manual-style flight on the sticks (the simulated pilot stops, sticks centred, the
// switch back to F; kestreld takes control again and holds).
TEST_F(CalibProcedures, InterruptingTheRemoteExcitationLeavesTheFileAndTheVehicleHovering) {
  start("calib_hidden.yaml", true, 20.0);
  interrupt_and_check({"excite", "--remote", "--sim-pilot", "--chirp-s", "30"}, 2500);
}

// GIVEN the simulator with hidden attitude (wn 7.1, damping 0.55, gain 0.95), yaw-rate (0.30 s,
//       0.97) and thrust-map (10.2 % + 0.70 %/N, 3.3 kg) parameters
// WHEN `kestrel calib excite` flies the manoeuvres while a Recorder writes the MCAP log, and
//      `kestrel calib sysid LOG.mcap` identifies from it
// THEN second order within 10 %, yaw rate within 5 %, thrust map slope and hover throttle within
//      3 % (offset 5 %), and the first order (tau 10 %, k 5 %) against the first order that best fits
//      the true second order on the same commands
// AND WHEN `kestrel calib excite --remote --sim-pilot` then has the simulated pilot fly the
//      excitation on the remote's sticks in A (hidden stick scale 27.5 deg, 90 deg/s) into a
//      second log, identified together with the first
// THEN the stick scale within 5 % on roll, pitch and yaw (the stick log alone: times the gain)
TEST_F(CalibProcedures, SysidFromARecordedLogRecoversTheHiddenParameters) {
  start("sysid_hidden.yaml", false, 8.0);  // the recorder keeps up (sensor-data QoS drops)
  const fs::path mcap = dir_ / "excite.mcap";
  std::atomic<bool> stop{false};
  dds::Participant participant;
  log::RecorderOptions ro;
  ro.vehicle = vehicle_;
  ro.keep_all = true;  // nothing lost while the recorder is descheduled (a loaded machine)
  log::Recorder rec(participant, ro);
  rec.open(mcap);
  std::thread spin([&] {
    while (!stop) rec.spin_once(20'000'000);
  });
  auto [out, code] = run_shell(
      kestrel("calib excite --yes --json --chirp-s 6 --roll-pitch-deg 4 --yaw-rate-degps 25 "
              "--thrust-pct 5") + " 2>&1");
  stop = true;
  spin.join();
  const log::RecordingSummary summary = rec.close();
  ASSERT_EQ(code, 0) << out << " logs: " << logs();
  std::printf("recorded %llu messages\n", static_cast<unsigned long long>(summary.messages));

  gcs::SysidArgs a;
  a.logs = {mcap.string()};
  a.mass_kg = scenario_.vehicle.mass_kg;
  a.json = true;
  a.out_path = (dir_ / "params.yaml").string();
  a.report_dir = (dir_ / "report").string();
  std::ostringstream so, se;
  ASSERT_EQ(gcs::run_sysid(a, so, se), 0) << se.str();
  const nlohmann::json j = nlohmann::json::parse(so.str());
  const sim::VehicleParams& p = scenario_.vehicle;
  for (const char* axis : {"roll", "pitch"}) {
    const nlohmann::json& s2 = j["axes"][axis]["second_order"];
    const double wn = s2["natural_frequency_radps"], zeta = s2["damping"], k = s2["gain"];
    std::printf("%s second order: wn %.4f (truth %.2f), damping %.4f (%.2f), gain %.4f (%.2f); VAF %.2f %%\n",
                axis, wn, p.attitude_natural_frequency_radps, zeta, p.attitude_damping, k,
                p.attitude_gain, s2["quality"]["vaf_pct"].get<double>());
    EXPECT_NEAR(wn, p.attitude_natural_frequency_radps, 0.10 * p.attitude_natural_frequency_radps) << axis;
    EXPECT_NEAR(zeta, p.attitude_damping, 0.10 * p.attitude_damping) << axis;
    EXPECT_NEAR(k, p.attitude_gain, 0.05 * p.attitude_gain) << axis;
  }
  const nlohmann::json& y = j["axes"]["yaw_rate"];
  std::printf("yaw rate: tau %.4f (truth %.3f), gain %.4f (%.3f)\n", y["time_constant_s"].get<double>(),
              p.yaw_rate_time_constant_s, y["gain"].get<double>(), p.yaw_rate_gain);
  EXPECT_NEAR(y["time_constant_s"].get<double>(), p.yaw_rate_time_constant_s, 0.05 * p.yaw_rate_time_constant_s);
  EXPECT_NEAR(y["gain"].get<double>(), p.yaw_rate_gain, 0.05 * p.yaw_rate_gain);
  const nlohmann::json& t = j["thrust_map"];
  std::printf("thrust map: offset %.4f (truth %.2f) %%, slope %.5f (%.3f) %%/N, hover %.3f %%\n",
              t["offset_pct"].get<double>(), p.thrust_map_offset_pct, t["slope_pct_per_N"].get<double>(),
              p.thrust_map_slope_pct_per_N, t["hover_throttle_pct"].get<double>());
  // Measured with 5 % thrust excitation: offset -0.75 %, slope +0.33 %, hover within 0.01 %; with
  // 3 % the offset (correlated with the slope: offset = hover - slope m g) was -3.6 %: 5 % here.
  const double hover = p.thrust_map_offset_pct + p.thrust_map_slope_pct_per_N * p.mass_kg * p.gravity_mps2;
  EXPECT_NEAR(t["hover_throttle_pct"].get<double>(), hover, 0.03 * hover);
  EXPECT_NEAR(t["slope_pct_per_N"].get<double>(), p.thrust_map_slope_pct_per_N, 0.03 * p.thrust_map_slope_pct_per_N);
  EXPECT_NEAR(t["offset_pct"].get<double>(), p.thrust_map_offset_pct, 0.05 * p.thrust_map_offset_pct);

  // First order: against the first order fitted to the true second order driven by the logged
  // roll/pitch commands (what a perfect log would give).
  const gcs::SysidTable tab = gcs::read_sysid_mcap(mcap.string());
  for (const auto& [axis, cmd] : {std::pair{"roll", "roll_cmd_rad"}, {"pitch", "pitch_cmd_rad"}}) {
    calib::sysid::SecondOrderFit truth;
    truth.natural_frequency_radps = p.attitude_natural_frequency_radps;
    truth.damping = p.attitude_damping;
    truth.gain = p.attitude_gain;
    calib::sysid::Series s;
    s.dt_s = tab.dt_s;
    s.u = tab.columns.at(cmd);
    s.y = calib::sysid::simulate_second_order(truth, s.u, s.dt_s, s.u[0] * p.attitude_gain, 0.0);
    calib::sysid::FitOptions fo;
    fo.fit_dead_time = true;
    const calib::sysid::FirstOrderFit ref = calib::sysid::fit_first_order(s, fo);
    const nlohmann::json& f1 = j["axes"][axis]["first_order"];
    std::printf("%s first order: tau %.4f (reference %.4f), k %.4f (%.4f); VAF %.2f %%\n", axis,
                f1["time_constant_s"].get<double>(), ref.time_constant_s, f1["gain"].get<double>(), ref.gain,
                f1["quality"]["vaf_pct"].get<double>());
    // Measured: within 0.2 % (one run with many recording gaps: 7 %; the gaps restart the
    // measured fit, not the reference).
    EXPECT_NEAR(f1["time_constant_s"].get<double>(), ref.time_constant_s, 0.10 * ref.time_constant_s) << axis;
    EXPECT_NEAR(f1["gain"].get<double>(), ref.gain, 0.05 * ref.gain) << axis;
  }
  EXPECT_TRUE(fs::exists(dir_ / "report" / "roll_second_order.dat"));
  // The parameter file is what kestreld --vehicle-params loads: the identified values in it.
  const calibration::VehicleParams vp = calibration::load_vehicle_params((dir_ / "params.yaml").string());
  ASSERT_TRUE(vp.first_order && vp.roll_second && vp.yaw_rate && vp.thrust_map);
  EXPECT_NEAR(vp.first_order->roll_time_constant_s, j["axes"]["roll"]["first_order"]["time_constant_s"].get<double>(), 1e-4);
  EXPECT_NEAR(vp.roll_second->natural_frequency_radps,
              j["axes"]["roll"]["second_order"]["natural_frequency_radps"].get<double>(), 1e-3);
  EXPECT_NEAR(vp.thrust_map->hover_throttle_pct, t["hover_throttle_pct"].get<double>(), 1e-3);

  // The manual-style flight: the simulated pilot flies the excitation on the remote's sticks in A
  // (`calib excite --remote --sim-pilot`: kestrel-sim's control socket), recorded as a normal log; identified together with the log
  // above (the attitude model in known units), the stick scale (hidden: 27.5 deg and 90 deg/s at
  // full stick, not the nominal 30 / 100).
  const fs::path sticks = dir_ / "sticks.mcap";
  {
    log::Recorder rec2(participant, ro);
    rec2.open(sticks);
    std::atomic<bool> stop2{false};
    std::thread spin2([&] {
      while (!stop2) rec2.spin_once(20'000'000);
    });
    auto [rout, rcode] = run_shell(kestrel("calib excite --remote --sim-pilot --yes --json --chirp-s 6") + " 2>&1");
    stop2 = true;
    spin2.join();
    rec2.close();
    ASSERT_EQ(rcode, 0) << rout << " logs: " << logs();
    const nlohmann::json rj = nlohmann::json::parse(rout.substr(rout.find('{')), nullptr, false);
    ASSERT_FALSE(rj.is_discarded()) << rout;
    EXPECT_EQ(rj["outcome"], "flown");
    EXPECT_EQ(rj["remote_mode_after"], "F");
    EXPECT_EQ(rj["pilot"]["phase"], "done");
  }
  const double full_deg = scenario_.n1.stick_full_attitude_deg;
  const double full_yaw_degps = scenario_.n1.stick_full_yaw_rate_degps;
  gcs::SysidArgs b;
  b.logs = {sticks.string(), mcap.string()};
  b.json = true;
  std::ostringstream so2, se2;
  ASSERT_EQ(gcs::run_sysid(b, so2, se2), 0) << se2.str();
  const nlohmann::json j2 = nlohmann::json::parse(so2.str());
  for (const char* axis : {"roll", "pitch"}) {
    const nlohmann::json& st = j2["axes"][axis]["stick"];
    std::printf("%s stick: full stick %.3f deg (truth %.1f), VAF %.2f %%\n", axis, st["full_stick_deg"].get<double>(),
                full_deg, st["quality"]["vaf_pct"].get<double>());
    EXPECT_FALSE(st["includes_attitude_gain"].get<bool>());
    EXPECT_NEAR(st["full_stick_deg"].get<double>(), full_deg, 0.05 * full_deg) << axis;
  }
  const nlohmann::json& ys = j2["axes"]["yaw_rate"]["stick"];
  std::printf("yaw stick: full stick %.2f deg/s (truth %.1f), VAF %.2f %%\n", ys["full_stick_degps"].get<double>(),
              full_yaw_degps, ys["quality"]["vaf_pct"].get<double>());
  EXPECT_NEAR(ys["full_stick_degps"].get<double>(), full_yaw_degps, 0.05 * full_yaw_degps);
  // The stick log alone: the attitude per full stick times the N1's attitude gain.
  gcs::SysidArgs c;
  c.logs = {sticks.string()};
  c.json = true;
  std::ostringstream so3, se3;
  ASSERT_EQ(gcs::run_sysid(c, so3, se3), 0) << se3.str();
  const nlohmann::json j3 = nlohmann::json::parse(so3.str());
  EXPECT_TRUE(j3["axes"]["roll"]["stick"]["includes_attitude_gain"].get<bool>());
  EXPECT_NEAR(j3["axes"]["roll"]["stick"]["full_stick_deg"].get<double>(), full_deg * p.attitude_gain,
              0.05 * full_deg * p.attitude_gain);
}

// GIVEN the campaign's vehicle (hover_indoor.yaml: attitude wn 6.4, damping 0.62, gain 0.97,
//       3.62 kg, thrust map 8.945 % + 0.7389 %/N; the configs assume other values)
// WHEN an excitation flight is recorded and identified (`kestrel calib sysid -o params.yaml`), and
//      the campaign's hover/indoor and trajectory/indoor (quick) are flown by kestreld
//      --vehicle-params, once with the identified file and once with the true parameters (the
//      first order that best fits the true second order on the same commands)
// THEN the position RMS vs ground truth with the identified parameters is no worse than with the
//      true ones by more than 10 %
TEST_F(CalibProcedures, IdentifiedParametersFlyTheCampaignAsWellAsTheTrueOnes) {
  start("sysid_campaign.yaml", true, 8.0);
  const fs::path mcap = dir_ / "excite.mcap";
  {
    std::atomic<bool> stop{false};
    dds::Participant participant;
    log::RecorderOptions ro;
    ro.vehicle = vehicle_;
    ro.keep_all = true;  // nothing lost while the recorder is descheduled (a loaded machine)
    log::Recorder rec(participant, ro);
    rec.open(mcap);
    std::thread spin([&] {
      while (!stop) rec.spin_once(20'000'000);
    });
    auto [out, code] = run_shell(
        kestrel("calib excite --yes --json --chirp-s 6 --roll-pitch-deg 4 --yaw-rate-degps 25 "
                "--thrust-pct 5") + " 2>&1");
    stop = true;
    spin.join();
    rec.close();
    ASSERT_EQ(code, 0) << out << " logs: " << logs();
  }
  runner_->stop();
  runner_.reset();
  gcs::SysidArgs a;
  a.logs = {mcap.string()};
  a.mass_kg = scenario_.vehicle.mass_kg;
  a.json = true;
  a.out_path = (dir_ / "identified.yaml").string();
  std::ostringstream so, se;
  ASSERT_EQ(gcs::run_sysid(a, so, se), 0) << se.str();

  // The true parameters in the same file format.
  const sim::VehicleParams& p = scenario_.vehicle;
  calib::sysid::Identification truth;
  truth.roll_second.natural_frequency_radps = truth.pitch_second.natural_frequency_radps =
      p.attitude_natural_frequency_radps;
  truth.roll_second.damping = truth.pitch_second.damping = p.attitude_damping;
  truth.roll_second.gain = truth.pitch_second.gain = p.attitude_gain;
  const gcs::SysidTable tab = gcs::read_sysid_mcap(mcap.string());
  for (const auto& [f1, cmd] : {std::pair{&truth.roll_first, "roll_cmd_rad"}, {&truth.pitch_first, "pitch_cmd_rad"}}) {
    calib::sysid::Series s;
    s.dt_s = tab.dt_s;
    s.u = tab.columns.at(cmd);
    s.y = calib::sysid::simulate_second_order(truth.roll_second, s.u, s.dt_s, s.u[0] * p.attitude_gain, 0.0);
    calib::sysid::FitOptions fo;
    fo.fit_dead_time = true;
    *f1 = calib::sysid::fit_first_order(s, fo);
  }
  truth.yaw_rate.time_constant_s = p.yaw_rate_time_constant_s;
  truth.yaw_rate.gain = p.yaw_rate_gain;
  truth.has_thrust = true;
  truth.thrust.mass_kg = p.mass_kg;
  truth.thrust.offset_pct = p.thrust_map_offset_pct;
  truth.thrust.slope_pct_per_N = p.thrust_map_slope_pct_per_N;
  truth.thrust.slope_pct_per_mps2 = p.thrust_map_slope_pct_per_N * p.mass_kg;
  truth.thrust.hover_throttle_pct = p.thrust_map_offset_pct + truth.thrust.slope_pct_per_mps2 * p.gravity_mps2;
  truth.thrust.hover_thrust_per_mass_mps2 = p.gravity_mps2;
  {
    std::ofstream f(dir_ / "true.yaml");
    f << calib::sysid::parameters_yaml(truth);
  }
  std::printf("identified:\n%s\ntrue:\n%s\n", read_text(a.out_path).c_str(),
              read_text((dir_ / "true.yaml").string()).c_str());

  auto fly = [&](const std::string& params, const std::string& name) {
    gcs::FlightCampaignOptions o;
    o.odometry = "sim-truth";  // the controller with each parameter set, not the estimator
    o.root_dir = KESTREL_SOURCE_DIR;
    o.bin_dir = KESTREL_BIN_DIR;
    o.out_dir = (dir_ / name).string();
    o.quick = true;
    o.seed = 5;
    o.jobs = 2;
    o.only = {"hover/indoor", "trajectory/indoor"};
    o.vehicle_params = params;
    return gcs::run_flight_campaign(o, nullptr);
  };
  const gcs::FlightCampaignResult with_true = fly((dir_ / "true.yaml").string(), "true");
  const gcs::FlightCampaignResult with_id = fly(a.out_path, "identified");
  ASSERT_EQ(with_true.experiments.size(), 2u);
  ASSERT_EQ(with_id.experiments.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const gcs::ExperimentResult& t = with_true.experiments[i];
    const gcs::ExperimentResult& d = with_id.experiments[i];
    ASSERT_EQ(t.error, "") << t.name;
    ASSERT_EQ(d.error, "") << d.name;
    ASSERT_TRUE(t.control.has && d.control.has) << t.name;
    std::printf("%s: position RMS %.4f m identified vs %.4f m true (%+.1f %%)\n", t.name.c_str(),
                d.control.pose_m, t.control.pose_m, 100.0 * (d.control.pose_m / t.control.pose_m - 1.0));
    EXPECT_LE(d.control.pose_m, 1.10 * t.control.pose_m) << t.name;
  }
}

}  // namespace
}  // namespace kestrel
