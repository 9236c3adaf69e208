// The estimator in the loop, end to end: kestrel-sim (M100 + N1 over a pty, the ZR300 on its
// socket, the ground-truth page) and kestreld --odometry vio (VI driver -> VIO -> fusion with the
// N1 IMU -> NMPC) in lockstep as fast as possible, commanded over DDS like a ground station. The
// truth is only read by the test (and published by the daemon on ground_truth for review).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/dds/sample.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"
#include "common/time/clock.h"
#include "gcs/client/command.h"
#include "gcs/client/sim_runner.h"
#include "sim/truth/truth_page.h"
#include "tests/support/sim_flight.h"

namespace kestrel {
namespace {

using time::kNsPerMs;
using time::kNsPerS;

// Bounds: measured on this scenario and seed (2026-12-15: hover estimate vs truth RMS 0.0287 m,
// truth vs reference 0.0329 m; goto estimate vs truth RMS 0.1155 m, end 0.1213 m off), with margin.
constexpr double kHoverEstimateRms_m = 0.05;
constexpr double kHoverControlRms_m = 0.06;
constexpr double kGotoEstimateRms_m = 0.20;
constexpr double kGotoFinalError_m = 0.25;
// The landmarks lie on the simulated ground (z = 0): the median |z| of the last cloud's points
// (2026-12-24: 0.034 m over 25 points; a new landmark's depth is uncertain, max 0.88 m).
constexpr double kLandmarkGroundMedian_m = 0.10;

std::string source_path(const std::string& rel) { return std::string(KESTREL_SOURCE_DIR) + "/" + rel; }

struct Stats {
  double sum_sq = 0.0, max = 0.0;
  int n = 0;
  void add(double e) {
    sum_sq += e * e;
    max = std::max(max, e);
    ++n;
  }
  double rms() const { return n ? std::sqrt(sum_sq / n) : NAN; }
};

class EstimationLoop : public ::testing::Test {
 protected:
  void SetUp() override {
    gcs::SimOptions o;
    o.vehicle = "est_" + std::to_string(getpid());
    o.scenario = source_path("sim/scenarios/hover_indoor_vio.yaml");
    o.seed = 11;
    o.lockstep = true;
    o.lockstep_max_speed = 0;
    o.bin_dir = KESTREL_BIN_DIR;
    o.log_to_files = true;
    o.daemon_args = test::vio_stack_args();
    vehicle_ = o.vehicle;
    runner_ = std::make_unique<gcs::SimRunner>(o);
    runner_->start();
    participant_ = std::make_unique<dds::Participant>();
    status_ = std::make_unique<dds::Reader<msgs::VehicleStatus>>(
        *participant_, dds::topic_name(vehicle_, msgs::topics::kStatus), msgs::QosProfile::kLatched);
    health_ = std::make_unique<dds::Reader<msgs::EstimatorHealth>>(
        *participant_, dds::topic_name(vehicle_, msgs::topics::kEstimatorHealth),
        msgs::QosProfile::kLatched);
    odometry_ = std::make_unique<dds::Reader<msgs::Odometry>>(
        *participant_, dds::topic_name(vehicle_, msgs::topics::kOdometry), msgs::QosProfile::kSensorData);
    truth_topic_ = std::make_unique<dds::Reader<msgs::Odometry>>(
        *participant_, dds::topic_name(vehicle_, msgs::topics::kGroundTruth),
        msgs::QosProfile::kSensorData);
    vio_ = std::make_unique<dds::Reader<msgs::Odometry>>(
        *participant_, dds::topic_name(vehicle_, msgs::topics::kVioOdometry),
        msgs::QosProfile::kSensorData);
    landmarks_ = std::make_unique<dds::Reader<msgs::PointCloud2>>(
        *participant_, dds::topic_name(vehicle_, msgs::topics::kVioLandmarks),
        msgs::QosProfile::kSensorData);
    commands_ = std::make_unique<gcs::CommandClient>(*participant_, vehicle_);
    truth_ = std::make_unique<sim::TruthReader>(sim::default_truth_path(vehicle_));
  }
  void TearDown() override {
    truth_.reset();
    commands_.reset();
    vio_.reset();
    landmarks_.reset();
    truth_topic_.reset();
    odometry_.reset();
    health_.reset();
    status_.reset();
    participant_.reset();
    if (runner_) runner_->stop();
  }

  template <class P>
  std::optional<dds::Sample<msgs::VehicleStatus>> wait_status(P&& pred, int64_t timeout_ns) {
    std::optional<dds::Sample<msgs::VehicleStatus>> last;
    const int64_t give_up = time::monotonic_ns() + timeout_ns;
    while (time::monotonic_ns() < give_up) {
      auto s = status_->take(100 * kNsPerMs);
      if (!s) continue;
      const bool ok = pred(**s);
      last = std::move(s);
      if (ok) return last;
    }
    return last;
  }

  // Estimate (odometry topic) against the truth topic at equal stamps; and the truth against a
  // fixed reference point (hover), over what arrived since the last call.
  void collect(Stats* estimate_vs_truth, Stats* truth_vs_reference, const Eigen::Vector3d* reference) {
    while (auto t = truth_topic_->take()) {
      const int64_t stamp = dds::from_ros_time((*t)->header.stamp);
      const auto& p = (*t)->pose.pose.position;
      truths_.push_back({stamp, Eigen::Vector3d(p.x, p.y, p.z)});
      if (truth_vs_reference && reference) truth_vs_reference->add((truths_.back().p - *reference).norm());
    }
    while (auto o = odometry_->take()) {
      const int64_t stamp = dds::from_ros_time((*o)->header.stamp);
      const auto& p = (*o)->pose.pose.position;
      estimates_.push_back({stamp, Eigen::Vector3d(p.x, p.y, p.z)});
    }
    // Pair each estimate with the truth sample closest in time (both at 50 Hz, lockstep).
    size_t j = 0;
    std::vector<Stamped> left;
    for (const Stamped& e : estimates_) {
      while (j + 1 < truths_.size() && truths_[j + 1].t_ns <= e.t_ns) ++j;
      if (truths_.empty() || truths_.back().t_ns < e.t_ns) {
        left.push_back(e);
        continue;
      }
      const Stamped& t = truths_[j];
      if (std::llabs(t.t_ns - e.t_ns) <= 5 * kNsPerMs && estimate_vs_truth) {
        estimate_vs_truth->add((e.p - t.p).norm());
      }
    }
    estimates_ = std::move(left);
    if (truths_.size() > 50) truths_.erase(truths_.begin(), truths_.end() - 50);
  }

  // Lets `sim_s` simulated seconds pass (by the status stamps) while collecting.
  void fly_for(double sim_s, Stats* evt, Stats* tvr, const Eigen::Vector3d* reference) {
    int64_t first = -1;
    const int64_t give_up = time::monotonic_ns() + 120 * kNsPerS;
    while (time::monotonic_ns() < give_up) {
      collect(evt, tvr, reference);
      auto s = status_->take(50 * kNsPerMs);
      if (!s) continue;
      const int64_t stamp = dds::from_ros_time((*s)->header.stamp);
      if (first < 0) first = stamp;
      if (stamp - first >= time::from_s(sim_s)) break;
    }
    collect(evt, tvr, reference);
  }

  struct Stamped {
    int64_t t_ns;
    Eigen::Vector3d p;
  };
  std::vector<Stamped> truths_, estimates_;
  std::string vehicle_;
  std::unique_ptr<gcs::SimRunner> runner_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msgs::VehicleStatus>> status_;
  std::unique_ptr<dds::Reader<msgs::EstimatorHealth>> health_;
  std::unique_ptr<dds::Reader<msgs::Odometry>> odometry_, truth_topic_, vio_;
  std::unique_ptr<dds::Reader<msgs::PointCloud2>> landmarks_;
  std::unique_ptr<gcs::CommandClient> commands_;
  std::unique_ptr<sim::TruthReader> truth_;
};

// GIVEN kestrel-sim (indoor hover, calm, ZR300 on, seed 11) and kestreld --odometry vio in lockstep
// WHEN take-off is asked before the estimator can be ready, then again once it tracks; the vehicle
//      hovers ~20 s, flies a goto of 1.5 m and lands
// THEN the first take-off is refused naming the estimator; the fused odometry stays close to the
//      simulator's truth (hover and goto) and the truth close to the reference; the daemon
//      publishes vio/odometry, ground_truth and the estimator's health, and the status carries the
//      image-exposure -> setpoint latency.
TEST_F(EstimationLoop, TakesOffOnlyWhenInitialisedHoversFliesAGotoAndLands) {
  auto ready = wait_status(
      [](const msgs::VehicleStatus& s) {
        return s.link_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP &&
               s.authority_state == kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED;
      },
      60 * kNsPerS);
  ASSERT_TRUE(ready && (**ready).authority_state ==
                           kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED)
      << "logs: " << runner_->run_dir();
  EXPECT_EQ(dds::str((**ready).odometry_source), "vio");

  // At once (the estimator needs a second of stillness, then VIO and fusion start): refused.
  gcs::CommandRequest to;
  to.kind = kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF;
  to.target_height_m = 1.2;
  const std::string first_state(dds::str((**ready).estimator_state));
  if (first_state != "tracking") {
    auto refused = commands_->run(to, /*until_done=*/false, 30 * kNsPerS);
    EXPECT_EQ(refused.outcome, gcs::CommandOutcome::kRejected) << refused.reason;
    EXPECT_NE(refused.reason.find("take-off refused"), std::string::npos) << refused.reason;
    std::printf("take-off while the estimator is '%s': %s\n", first_state.c_str(), refused.reason.c_str());
  }
  auto tracking = wait_status(
      [](const msgs::VehicleStatus& s) { return dds::str(s.estimator_state) == "tracking"; }, 60 * kNsPerS);
  ASSERT_TRUE(tracking && dds::str((**tracking).estimator_state) == "tracking") << "logs: " << runner_->run_dir();

  auto takeoff = commands_->run(to, /*until_done=*/true, 120 * kNsPerS);
  ASSERT_EQ(takeoff.outcome, gcs::CommandOutcome::kDone) << takeoff.reason << " logs: " << runner_->run_dir();

  // Hover ~20 s at the take-off point.
  gcs::CommandRequest hold;
  hold.kind = kestrel_msgs_msg_dds__Command_Constants_KIND_GOTO;
  const auto t0 = truth_->read();
  ASSERT_TRUE(t0.has_value());
  const Eigen::Vector3d hover(0.0, 0.0, 1.2);
  hold.x_w_m = hover.x();
  hold.y_w_m = hover.y();
  hold.z_w_m = hover.z();
  hold.yaw_w_rad = 0.0;
  auto settle = commands_->run(hold, /*until_done=*/true, 120 * kNsPerS);
  ASSERT_EQ(settle.outcome, gcs::CommandOutcome::kDone) << settle.reason << " logs: " << runner_->run_dir();
  collect(nullptr, nullptr, nullptr);
  Stats hover_est, hover_ctl;
  fly_for(20.0, &hover_est, &hover_ctl, &hover);

  // Goto 1.5 m away.
  gcs::CommandRequest go = hold;
  go.x_w_m = 1.5;
  Stats goto_est;
  const uint64_t id = commands_->send(go);
  auto accepted = commands_->wait(id, go.kind, /*until_done=*/false, 30 * kNsPerS);
  ASSERT_EQ(accepted.outcome, gcs::CommandOutcome::kAccepted) << accepted.reason;
  gcs::CommandResult done;
  const int64_t give_up = time::monotonic_ns() + 120 * kNsPerS;
  do {  // collect the estimate against the truth while it flies
    done = commands_->wait(id, go.kind, /*until_done=*/true, 100 * kNsPerMs);
    collect(&goto_est, nullptr, nullptr);
  } while (done.outcome == gcs::CommandOutcome::kTimeout && time::monotonic_ns() < give_up);
  ASSERT_EQ(done.outcome, gcs::CommandOutcome::kDone) << done.reason << " logs: " << runner_->run_dir();
  const auto t1 = truth_->read();
  ASSERT_TRUE(t1.has_value());
  const double goto_err = (t1->p_w_b_m - Eigen::Vector3d(1.5, 0.0, 1.2)).norm();

  std::optional<dds::Sample<msgs::EstimatorHealth>> h;
  while (auto x = health_->take()) h = std::move(*x);
  auto st = wait_status([](const msgs::VehicleStatus& s) { return s.image_latency_samples >= 100; }, 30 * kNsPerS);
  ASSERT_TRUE(st.has_value());
  int vio_samples = 0;
  while (vio_->take()) ++vio_samples;
  // The VIO's landmarks (vio/landmarks, sensor_msgs/PointCloud2 in w): the newest cloud, decoded
  // by its own field table; the simulated ground is the plane z = 0 of w.
  std::optional<dds::Sample<msgs::PointCloud2>> cloud;
  int clouds = 0;
  while (auto c = landmarks_->take()) {
    cloud = std::move(*c);
    ++clouds;
  }
  ASSERT_TRUE(cloud.has_value()) << "no vio/landmarks";
  const msgs::PointCloud2& pc = **cloud;
  EXPECT_EQ(dds::str(pc.header.frame_id), "world");
  ASSERT_EQ(pc.fields._length, 7u);
  const char* kNames[] = {"x", "y", "z", "distance_sigma_m", "id", "tracked_frames", "tracked"};
  for (uint32_t i = 0; i < 7; ++i) EXPECT_EQ(dds::str(pc.fields._buffer[i].name), kNames[i]);
  ASSERT_EQ(pc.data._length, pc.point_step * pc.width);
  std::vector<double> ground_z_m;
  std::vector<uint32_t> ids;
  int tracked_points = 0;
  for (uint32_t k = 0; k < pc.width; ++k) {
    const uint8_t* point = pc.data._buffer + k * pc.point_step;
    float xyz_sigma[4];
    uint32_t id_frames[2];
    std::memcpy(xyz_sigma, point + pc.fields._buffer[0].offset, sizeof(xyz_sigma));
    std::memcpy(id_frames, point + pc.fields._buffer[4].offset, sizeof(id_frames));
    ground_z_m.push_back(std::abs(xyz_sigma[2]));
    ids.push_back(id_frames[0]);
    tracked_points += point[pc.fields._buffer[6].offset];
  }
  std::sort(ground_z_m.begin(), ground_z_m.end());
  std::sort(ids.begin(), ids.end());
  const double median_ground_z_m = ground_z_m.empty() ? 1e9 : ground_z_m[ground_z_m.size() / 2];
  std::printf("vio/landmarks: %d clouds, the last %u points (%d tracked), |z| over the ground: median "
              "%.4f m, max %.4f m\n",
              clouds, pc.width, tracked_points, median_ground_z_m,
              ground_z_m.empty() ? 0.0 : ground_z_m.back());
  EXPECT_GE(pc.width, 20u);
  EXPECT_GE(tracked_points, 15);
  EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end()) << "landmark ids repeat";
  EXPECT_LE(median_ground_z_m, kLandmarkGroundMedian_m);

  std::printf("hover 20 s: estimate vs truth RMS %.4f m (max %.4f, %d samples); truth vs reference RMS "
              "%.4f m (max %.4f)\n",
              hover_est.rms(), hover_est.max, hover_est.n, hover_ctl.rms(), hover_ctl.max);
  std::printf("goto 1.5 m: estimate vs truth RMS %.4f m (max %.4f, %d samples); truth at the goal %.4f m off\n",
              goto_est.rms(), goto_est.max, goto_est.n, goto_err);
  std::printf("latency image exposure -> setpoint written: p50 %.2f ms, p99 %.2f ms (%u frames; the "
              "daemon's share, frame read -> setpoint: p50 %.2f ms, p99 %.2f ms); odometry -> setpoint p50 "
              "%.2f ms p99 %.2f ms\n",
              static_cast<double>((**st).image_latency_p50_ms), static_cast<double>((**st).image_latency_p99_ms),
              (**st).image_latency_samples, static_cast<double>((**st).image_arrival_latency_p50_ms),
              static_cast<double>((**st).image_arrival_latency_p99_ms), static_cast<double>((**st).latency_p50_ms),
              static_cast<double>((**st).latency_p99_ms));
  if (h) {
    std::printf("estimator: %s, %u/%u features, VIO CPU per frame p50 %.2f ms p99 %.2f ms, gate NIS mean "
                "%.2f max %.2f over %u, recent NIS %.1f, %llu poses applied, %llu rejected\n",
                dds::str((**h).state).data(), (**h).tracked_features, (**h).active_features,
                static_cast<double>((**h).frame_cpu_p50_ms), static_cast<double>((**h).frame_cpu_p99_ms),
                static_cast<double>((**h).vio_mean_gate_nis), static_cast<double>((**h).vio_max_gate_nis),
                (**h).gated_features, static_cast<double>((**h).recent_nis), static_cast<unsigned long long>((**h).poses_applied),
                static_cast<unsigned long long>((**h).poses_rejected));
  }
  EXPECT_GT(hover_est.n, 500);
  EXPECT_LE(hover_est.rms(), kHoverEstimateRms_m);
  EXPECT_LE(hover_ctl.rms(), kHoverControlRms_m);
  EXPECT_GT(goto_est.n, 50);
  EXPECT_LE(goto_est.rms(), kGotoEstimateRms_m);
  EXPECT_LE(goto_err, kGotoFinalError_m);
  EXPECT_GT(vio_samples, 0);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(dds::str((**h).state), "tracking");
  EXPECT_GE((**h).gated_features, (**h).tracked_features);
  EXPECT_TRUE(std::isfinite((**h).vio_mean_gate_nis));
  EXPECT_LE((**h).vio_mean_gate_nis, (**h).vio_max_gate_nis);
  EXPECT_TRUE(std::isfinite((**st).image_latency_p99_ms));
  EXPECT_TRUE(std::isfinite((**st).image_arrival_latency_p99_ms));  // every fused frame was read here

  gcs::CommandRequest land;
  land.kind = kestrel_msgs_msg_dds__Command_Constants_KIND_LAND;
  auto landed = commands_->run(land, /*until_done=*/true, 120 * kNsPerS);
  EXPECT_EQ(landed.outcome, gcs::CommandOutcome::kDone) << landed.reason;
  EXPECT_FALSE(runner_->check().has_value()) << *runner_->check();
}

}  // namespace
}  // namespace kestrel
