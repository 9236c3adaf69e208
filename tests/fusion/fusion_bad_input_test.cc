// Bad input: NaN and malformed measurements, out-of-order, too old and too early poses, IMU
// faults and gaps, outliers. Each is a clear rejection with its counter; the state never
// becomes NaN and the filter never crashes.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "daemon/fusion/fusion.h"
#include "tests/fusion/fusion_sim.h"

namespace kestrel::fusion {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int64_t kMs = 1'000'000;

sim::Scenario scenario() {
  sim::Scenario s;
  s.duration_s = 12.0;
  s.T_b_v = FusionOptions().T_b_v.value;
  return s;
}

// Feeds the run's events with arrival time <= until_ns; returns the index of the next one.
std::size_t feed_until(const sim::Run& run, Fusion& f, std::size_t from, int64_t until_ns) {
  std::size_t i = from;
  for (; i < run.events.size() && run.events[i].arrival_ns <= until_ns; ++i) {
    const sim::Event& e = run.events[i];
    if (e.kind == sim::Event::Kind::kImu) {
      f.add_imu(e.imu);
    } else {
      f.add_pose(e.pose);
    }
  }
  return i;
}

void expect_finite(const Fusion& f) {
  const FusionOutput out = f.output();
  if (!out.valid) return;
  EXPECT_TRUE(out.state.all_finite());
  EXPECT_TRUE(out.covariance.allFinite());
  EXPECT_TRUE(out.pose_covariance.allFinite());
  EXPECT_TRUE(out.twist_covariance.allFinite());
}

// A valid pose at the newest IMU time (the truth there, no noise).
PoseMeasurement pose_at_newest(const Fusion& f, const sim::Scenario& s) {
  const int64_t t_ns = f.output().t_ns;
  const double t = 1e-9 * static_cast<double>(t_ns - 1'000'000'000);
  PoseMeasurement m;
  m.t_ns = t_ns;
  m.T_o_v = s.T_w_o.inverse() * Transform(sim::attitude(t), sim::position(t)) * s.T_b_v;
  return m;
}

TEST(FusionBadInput, NothingBeforeImuAndNoOutputBeforeInitialisation) {
  Fusion f(sim::matching_options(scenario()));
  EXPECT_FALSE(f.output().valid);
  PoseMeasurement m;
  m.t_ns = 1'000'000'000;
  EXPECT_EQ(f.add_pose(m), PoseStatus::kRejectedNoImu);
  EXPECT_EQ(f.health().poses_rejected_no_imu, 1u);
  EXPECT_FALSE(f.initialised());
  ImuSample u;
  u.t_ns = 1'000'000'000;
  u.accel_b_mps2 = Vec3(0, 0, 9.81);
  EXPECT_EQ(f.add_imu(u), ImuStatus::kStored);
  EXPECT_EQ(f.add_pose(m), PoseStatus::kInitialised);
  EXPECT_TRUE(f.output().valid);
}

TEST(FusionBadInput, InvalidPosesAreRejectedAndCounted) {
  const sim::Scenario s = scenario();
  const sim::Run run = sim::make_run(s, 5u);
  Fusion f(sim::matching_options(s));
  feed_until(run, f, 0, 3'000 * kMs);
  ASSERT_TRUE(f.initialised());
  const State before = f.output().state;

  PoseMeasurement nan_position = pose_at_newest(f, s);
  nan_position.T_o_v = Transform(nan_position.T_o_v.rotation(), Vec3(kNaN, 0.0, 0.0));
  EXPECT_EQ(f.add_pose(nan_position), PoseStatus::kRejectedInvalid);
  PoseMeasurement nan_rotation = pose_at_newest(f, s);
  nan_rotation.T_o_v = Transform(Quat(kNaN, 0, 0, 0), Vec3::Zero());
  EXPECT_EQ(f.add_pose(nan_rotation), PoseStatus::kRejectedInvalid);
  PoseMeasurement zero_quaternion = pose_at_newest(f, s);
  zero_quaternion.T_o_v = Transform(Quat(0, 0, 0, 0), Vec3::Zero());
  EXPECT_EQ(f.add_pose(zero_quaternion), PoseStatus::kRejectedInvalid);
  EXPECT_EQ(f.health().poses_rejected_invalid, 3u);
  // Nothing changed.
  EXPECT_EQ((f.output().state.p_w_b_m - before.p_w_b_m).norm(), 0.0);
  expect_finite(f);

  // With the measurement's own covariance: NaN, asymmetric or indefinite ones are invalid.
  FusionOptions o = sim::matching_options(s);
  o.use_measurement_covariance = true;
  Fusion g(o);
  feed_until(run, g, 0, 3'000 * kMs);  // the run's poses carry the identity covariance
  PoseMeasurement bad = pose_at_newest(g, s);
  bad.covariance(2, 2) = kNaN;
  EXPECT_EQ(g.add_pose(bad), PoseStatus::kRejectedInvalid);
  bad.covariance = Mat6::Identity();
  bad.covariance(0, 1) = 0.5;
  EXPECT_EQ(g.add_pose(bad), PoseStatus::kRejectedInvalid);
  bad.covariance = -Mat6::Identity();
  EXPECT_EQ(g.add_pose(bad), PoseStatus::kRejectedInvalid);
  EXPECT_EQ(g.health().poses_rejected_invalid, 3u);
  bad.covariance = 1e-4 * Mat6::Identity();
  EXPECT_EQ(g.add_pose(bad), PoseStatus::kApplied);
  expect_finite(g);
}

TEST(FusionBadInput, OutOfOrderTooOldAndTooEarlyPoses) {
  const sim::Scenario s = scenario();
  const sim::Run run = sim::make_run(s, 6u);
  FusionOptions o = sim::matching_options(s);
  o.max_measurement_age_s = 0.3;
  o.max_measurement_ahead_s = 0.05;
  Fusion f(o);
  feed_until(run, f, 0, 3'000 * kMs);
  ASSERT_TRUE(f.initialised());
  const uint64_t applied = f.health().poses_applied;

  PoseMeasurement m = pose_at_newest(f, s);
  EXPECT_EQ(f.add_pose(m), PoseStatus::kApplied);
  // The same time again, then an older one: out of order.
  EXPECT_EQ(f.add_pose(m), PoseStatus::kRejectedOutOfOrder);
  PoseMeasurement older = m;
  older.t_ns -= 10 * kMs;
  EXPECT_EQ(f.add_pose(older), PoseStatus::kRejectedOutOfOrder);
  EXPECT_EQ(f.health().poses_rejected_out_of_order, 2u);
  // Far ahead of the IMU: rejected; slightly ahead: pending, applied when the IMU gets there.
  PoseMeasurement ahead = m;
  ahead.t_ns += 500 * kMs;
  EXPECT_EQ(f.add_pose(ahead), PoseStatus::kRejectedAhead);
  EXPECT_EQ(f.health().poses_rejected_ahead, 1u);
  PoseMeasurement soon = m;
  soon.t_ns += 30 * kMs;
  EXPECT_EQ(f.add_pose(soon), PoseStatus::kPending);
  EXPECT_EQ(f.pending_measurements(), 1u);
  EXPECT_EQ(f.health().poses_applied, applied + 1);
  ImuSample u;
  u.t_ns = m.t_ns + 40 * kMs;
  u.accel_b_mps2 = f.output().state.q_w_b.conjugate() * Vec3(0, 0, 9.81);
  EXPECT_EQ(f.add_imu(u), ImuStatus::kPropagated);
  EXPECT_EQ(f.pending_measurements(), 0u);
  EXPECT_EQ(f.health().poses_applied, applied + 2);
  // Older than max_age_s (but after the previous pose in time: after a long IMU stretch).
  for (int k = 1; k <= 25; ++k) {
    u.t_ns += 20 * kMs;
    f.add_imu(u);
  }
  PoseMeasurement stale = soon;
  stale.t_ns = u.t_ns - 400 * kMs;
  EXPECT_EQ(f.add_pose(stale), PoseStatus::kRejectedTooOld);
  EXPECT_EQ(f.health().poses_rejected_too_old, 1u);
  expect_finite(f);
}

TEST(FusionBadInput, ImuFaultsAndGaps) {
  const sim::Scenario s = scenario();
  const sim::Run run = sim::make_run(s, 8u);
  Fusion f(sim::matching_options(s));
  std::size_t next = feed_until(run, f, 0, 3'000 * kMs);
  ASSERT_TRUE(f.initialised());
  const FusionOutput before = f.output();

  ImuSample bad = run.events[next].imu;
  for (std::size_t i = next; run.events[i].kind != sim::Event::Kind::kImu; ++i) {
    bad = run.events[i + 1].imu;
  }
  ImuSample nan_sample = bad;
  nan_sample.gyro_b_radps.x() = kNaN;
  EXPECT_EQ(f.add_imu(nan_sample), ImuStatus::kRejectedInvalid);
  ImuSample inf_sample = bad;
  inf_sample.accel_b_mps2.z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(f.add_imu(inf_sample), ImuStatus::kRejectedInvalid);
  ImuSample huge = bad;
  huge.accel_b_mps2.z() = 1e4;
  EXPECT_EQ(f.add_imu(huge), ImuStatus::kRejectedInvalid);
  EXPECT_EQ(f.health().imu_rejected_invalid, 3u);
  ImuSample old_sample = bad;
  old_sample.t_ns = before.t_ns;  // duplicate time
  EXPECT_EQ(f.add_imu(old_sample), ImuStatus::kRejectedOutOfOrder);
  old_sample.t_ns = before.t_ns - 100 * kMs;
  EXPECT_EQ(f.add_imu(old_sample), ImuStatus::kRejectedOutOfOrder);
  EXPECT_EQ(f.health().imu_rejected_out_of_order, 2u);
  EXPECT_EQ(f.output().t_ns, before.t_ns);  // nothing propagated
  expect_finite(f);

  // A gap of 0.5 s (> max_imu_gap_s): the filter resets and re-initialises from the next pose.
  ImuSample after_gap = bad;
  after_gap.t_ns = before.t_ns + 500 * kMs;
  EXPECT_EQ(f.add_imu(after_gap), ImuStatus::kGapReset);
  EXPECT_EQ(f.health().imu_gap_resets, 1u);
  EXPECT_FALSE(f.initialised());
  EXPECT_FALSE(f.output().valid);
  // Skip the run past the gap, then continue: it initialises again and tracks.
  while (next < run.events.size() && run.events[next].arrival_ns <= after_gap.t_ns) ++next;
  feed_until(run, f, next, 10'000 * kMs);
  EXPECT_TRUE(f.initialised());
  EXPECT_EQ(f.health().initialisations, 2u);
  const double t = 1e-9 * static_cast<double>(f.output().t_ns - 1'000'000'000);
  EXPECT_LT((f.output().state.p_w_b_m - sim::position(t)).norm(), 0.2);
  expect_finite(f);
}

TEST(FusionBadInput, OutliersAreGatedAndAPersistentJumpReinitialises) {
  const sim::Scenario s = scenario();
  const sim::Run run = sim::make_run(s, 9u);
  FusionOptions o = sim::matching_options(s);
  o.max_consecutive_rejections = 5;
  Fusion f(o);
  std::size_t next = feed_until(run, f, 0, 3'000 * kMs);
  ASSERT_TRUE(f.initialised());
  // A single 1 m outlier: gated, counted, no effect.
  PoseMeasurement outlier = pose_at_newest(f, s);
  const Vec3 p_before = f.output().state.p_w_b_m;
  outlier.T_o_v = Transform(outlier.T_o_v.rotation(), outlier.T_o_v.translation() + Vec3(1, 0, 0));
  EXPECT_EQ(f.add_pose(outlier), PoseStatus::kRejectedGate);
  EXPECT_EQ(f.health().poses_rejected_gate, 1u);
  EXPECT_EQ(f.health().consecutive_rejections, 1);
  EXPECT_GT(f.health().last_nis, o.gate_nis);
  EXPECT_EQ((f.output().state.p_w_b_m - p_before).norm(), 0.0);
  // The VIO jumps by 2 m and stays there: after 5 gated poses the filter re-initialises on the
  // new track.
  const Vec3 jump(2.0, 0.0, 0.0);
  int gated = 0;
  for (; next < run.events.size() && run.events[next].arrival_ns <= 6'000 * kMs; ++next) {
    const sim::Event& e = run.events[next];
    if (e.kind == sim::Event::Kind::kImu) {
      f.add_imu(e.imu);
    } else {
      PoseMeasurement m = e.pose;
      m.T_o_v = Transform(m.T_o_v.rotation(), m.T_o_v.translation() + jump);
      if (f.add_pose(m) == PoseStatus::kRejectedGate) ++gated;
    }
  }
  EXPECT_EQ(gated, 4);  // the first of the 5 was the 1 m outlier above
  EXPECT_EQ(f.health().rejection_resets, 1u);
  EXPECT_EQ(f.health().initialisations, 2u);
  ASSERT_TRUE(f.initialised());
  const double t = 1e-9 * static_cast<double>(f.output().t_ns - 1'000'000'000);
  const Vec3 expected = sim::position(t) + s.T_w_o.rotation() * jump;
  EXPECT_LT((f.output().state.p_w_b_m - expected).norm(), 0.3);
  expect_finite(f);
}

TEST(FusionBadInput, AWaitingOutlierThatResetsTheFilterIsHandled) {
  // GIVEN two poses waiting for the IMU, the first an outlier, and a reset after one gated pose
  // WHEN the IMU reaches them THEN the outlier resets the filter, the queue is dropped cleanly
  // and the next pose initialises again.
  const sim::Scenario s = scenario();
  const sim::Run run = sim::make_run(s, 12u);
  FusionOptions o = sim::matching_options(s);
  o.max_consecutive_rejections = 1;
  Fusion f(o);
  feed_until(run, f, 0, 3'000 * kMs);
  ASSERT_TRUE(f.initialised());
  PoseMeasurement outlier = pose_at_newest(f, s);
  outlier.t_ns += 5 * kMs;
  outlier.T_o_v = Transform(outlier.T_o_v.rotation(), outlier.T_o_v.translation() + Vec3(0, 3, 0));
  PoseMeasurement good = pose_at_newest(f, s);
  good.t_ns += 10 * kMs;
  EXPECT_EQ(f.add_pose(outlier), PoseStatus::kPending);
  EXPECT_EQ(f.add_pose(good), PoseStatus::kPending);
  EXPECT_EQ(f.newest_pending_pose_t_ns(), good.t_ns);
  ImuSample u;
  u.t_ns = good.t_ns + 10 * kMs;
  u.accel_b_mps2 = f.output().state.q_w_b.conjugate() * Vec3(0, 0, 9.81);
  EXPECT_EQ(f.add_imu(u), ImuStatus::kStored);  // propagated, then the outlier reset the filter
  EXPECT_EQ(f.health().rejection_resets, 1u);
  EXPECT_FALSE(f.initialised());
  EXPECT_EQ(f.pending_measurements(), 0u);
  EXPECT_EQ(f.newest_pending_pose_t_ns(), -1);  // dropped, never applied
  EXPECT_LT(f.health().last_applied_pose_t_ns, outlier.t_ns);
  u.t_ns += 20 * kMs;
  f.add_imu(u);
  good.t_ns = u.t_ns;
  EXPECT_EQ(f.add_pose(good), PoseStatus::kInitialised);
  expect_finite(f);
}

TEST(FusionBadInput, GatingCanBeSwitchedOff) {
  const sim::Scenario s = scenario();
  const sim::Run run = sim::make_run(s, 10u);
  FusionOptions o = sim::matching_options(s);
  o.gating_enabled = false;
  Fusion f(o);
  feed_until(run, f, 0, 3'000 * kMs);
  PoseMeasurement outlier = pose_at_newest(f, s);
  outlier.T_o_v = Transform(outlier.T_o_v.rotation(), outlier.T_o_v.translation() + Vec3(1, 0, 0));
  EXPECT_EQ(f.add_pose(outlier), PoseStatus::kApplied);
  EXPECT_EQ(f.health().poses_rejected_gate, 0u);
  expect_finite(f);
}

}  // namespace
}  // namespace kestrel::fusion
