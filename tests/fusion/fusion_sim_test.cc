// Seeded simulated flights (tests/fusion/fusion_sim.h): consistency (NEES within its chi-square
// bounds over Monte Carlo runs), bias convergence, delayed updates, extrinsic calibration.
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "daemon/fusion/fusion.h"
#include "tests/fusion/fusion_sim.h"

namespace kestrel::fusion {
namespace {

constexpr double kZ975 = 1.959963985;  // standard normal 97.5 % quantile

sim::Scenario default_scenario() {
  sim::Scenario s;
  s.T_w_o = Transform(math::exp_quat(Vec3(0.0, 0.0, 0.3)), Vec3(0.5, -0.2, 0.1));
  // The flown extrinsic (MSF q_ic, p_ic), i.e. FusionOptions' default.
  s.T_b_v = FusionOptions().T_b_v.value;
  return s;
}

// Runs the filter over a run; calls on_imu(truth_index, filter) after every propagated sample.
template <class OnImu>
void replay(const sim::Run& run, Fusion& f, OnImu&& on_imu) {
  for (const sim::Event& e : run.events) {
    if (e.kind == sim::Event::Kind::kImu) {
      if (f.add_imu(e.imu) == ImuStatus::kPropagated) on_imu(e.truth_index, f);
    } else {
      f.add_pose(e.pose);
    }
  }
}

double core_nees(const State& truth, const FusionOutput& out) {
  const Eigen::Matrix<double, err::kCoreDim, 1> e =
      boxminus(truth, out.state).head<err::kCoreDim>();
  const CoreMatrix P = out.covariance.topLeftCorner<err::kCoreDim, err::kCoreDim>();
  return e.dot(P.ldlt().solve(e));
}

TEST(FusionSim, NeesWithinChiSquareBoundsOverMonteCarloRuns) {
  // GIVEN 20 seeded flights of 60 s with the filter's own noise model and 40 ms pose latency
  // WHEN each is fused THEN the average NEES of the 15-dof core (p, v, theta, b_g, b_a) over the
  // runs lies inside the two-sided 95 % chi-square bounds at (nearly) every time after 10 s.
  const sim::Scenario s = default_scenario();
  constexpr int kRuns = 20;
  const int n_imu = static_cast<int>(s.duration_s * s.imu_rate_hz);
  std::vector<double> sum_nees(static_cast<std::size_t>(n_imu), 0.0);
  std::vector<int> count(static_cast<std::size_t>(n_imu), 0);
  for (int run_i = 0; run_i < kRuns; ++run_i) {
    const sim::Run run = sim::make_run(s, 1000u + static_cast<uint32_t>(run_i));
    Fusion f(sim::matching_options(s));
    replay(run, f, [&](int k, const Fusion& fus) {
      sum_nees[static_cast<std::size_t>(k)] += core_nees(run.truth[k].x, fus.output());
      ++count[static_cast<std::size_t>(k)];
    });
    EXPECT_EQ(f.health().poses_rejected_too_old + f.health().poses_rejected_ahead +
                  f.health().poses_rejected_out_of_order,
              0u);
  }
  const double dof = kRuns * err::kCoreDim;
  const double lo = sim::chi2_quantile(dof, -kZ975) / kRuns;
  const double hi = sim::chi2_quantile(dof, kZ975) / kRuns;
  int inside = 0;
  int evaluated = 0;
  double mean_anees = 0.0;
  for (int k = static_cast<int>(10.0 * s.imu_rate_hz); k < n_imu; ++k) {
    if (count[static_cast<std::size_t>(k)] != kRuns) continue;
    const double anees = sum_nees[static_cast<std::size_t>(k)] / kRuns;
    inside += (anees >= lo && anees <= hi) ? 1 : 0;
    mean_anees += anees;
    ++evaluated;
  }
  ASSERT_GT(evaluated, 1000);
  mean_anees /= evaluated;
  const double fraction = static_cast<double>(inside) / evaluated;
  std::printf("ANEES (15 dof, %d runs): mean %.2f, 95%% bounds [%.2f, %.2f], %.1f %% inside\n",
              kRuns, mean_anees, lo, hi, 100.0 * fraction);
  EXPECT_GT(mean_anees, lo);
  EXPECT_LT(mean_anees, hi);
  EXPECT_GT(fraction, 0.85);
}

TEST(FusionSim, BiasesConvergeAndStateTracksTruth) {
  // GIVEN a 120 s flight with gyro bias (0.01, -0.015, 0.02) rad/s and accelerometer bias
  // (0.08, -0.05, 0.1) m/s^2, filter initialised with zero biases
  // WHEN fused THEN both biases are found (within 3 sigma and absolute bounds) and the
  // position error is well below the measurement noise.
  sim::Scenario s = default_scenario();
  s.duration_s = 120.0;
  const sim::Run run = sim::make_run(s, 42u);
  Fusion f(sim::matching_options(s));
  double sum_p2 = 0.0;
  double sum_v2 = 0.0;
  int n = 0;
  replay(run, f, [&](int k, const Fusion& fus) {
    if (k < static_cast<int>(20.0 * s.imu_rate_hz)) return;
    const FusionOutput out = fus.output();
    sum_p2 += (out.state.p_w_b_m - run.truth[k].x.p_w_b_m).squaredNorm();
    sum_v2 += (out.state.v_w_b_mps - run.truth[k].x.v_w_b_mps).squaredNorm();
    ++n;
  });
  const FusionOutput out = f.output();
  const State& truth = run.truth.back().x;
  const Vec3 bg_err = out.state.b_g_radps - truth.b_g_radps;
  const Vec3 ba_err = out.state.b_a_mps2 - truth.b_a_mps2;
  const double rms_p = std::sqrt(sum_p2 / n);
  const double rms_v = std::sqrt(sum_v2 / n);
  std::printf("bias error: gyro %.2e rad/s, accel %.2e m/s^2; RMS p %.4f m, v %.4f m/s\n",
              bg_err.norm(), ba_err.norm(), rms_p, rms_v);
  for (int i = 0; i < 3; ++i) {
    const double sg = std::sqrt(out.covariance(err::kBg.offset + i, err::kBg.offset + i));
    const double sa = std::sqrt(out.covariance(err::kBa.offset + i, err::kBa.offset + i));
    EXPECT_LT(std::abs(bg_err[i]), 3.0 * sg) << "axis " << i;
    EXPECT_LT(std::abs(ba_err[i]), 3.0 * sa) << "axis " << i;
  }
  EXPECT_LT(bg_err.norm(), 2e-3);
  EXPECT_LT(ba_err.norm(), 4e-2);
  EXPECT_LT(rms_p, 0.8 * s.position_noise_m);
  EXPECT_LT(rms_v, 0.15);
  EXPECT_EQ(f.health().poses_applied + f.health().poses_rejected_gate + 1,
            f.health().poses_received);
  // Consistent innovations: NIS of 6 dof.
  EXPECT_NEAR(f.health().mean_nis, 6.0, 0.6);
  EXPECT_GT(f.health().recent_nis, 2.0);
  EXPECT_LT(f.health().recent_nis, 12.0);
}

TEST(FusionSim, DelayedUpdateBeatsApplyingTheMeasurementLate) {
  // GIVEN poses arriving 80 ms after their time WHEN the filter is told their true time (state
  // buffer) or, as a naive filter would, their arrival time THEN the buffered one is better.
  sim::Scenario s = default_scenario();
  s.pose_latency_s = 0.08;
  s.position_noise_m = 0.01;
  s.attitude_noise_rad = 0.005;
  const sim::Run run = sim::make_run(s, 7u);
  const auto rms_position = [&](bool stamp_with_arrival) {
    Fusion f(sim::matching_options(s));
    double sum = 0.0;
    int n = 0;
    for (const sim::Event& e : run.events) {
      if (e.kind == sim::Event::Kind::kImu) {
        if (f.add_imu(e.imu) == ImuStatus::kPropagated && e.imu.t_ns > 5'000'000'000) {
          sum += (f.output().state.p_w_b_m - run.truth[e.truth_index].x.p_w_b_m).squaredNorm();
          ++n;
        }
      } else {
        PoseMeasurement m = e.pose;
        if (stamp_with_arrival) m.t_ns = e.arrival_ns;
        f.add_pose(m);
      }
    }
    return std::sqrt(sum / n);
  };
  const double buffered = rms_position(false);
  const double late = rms_position(true);
  std::printf("position RMS with 80 ms latency: buffered %.4f m, applied late %.4f m\n",
              buffered, late);
  EXPECT_LT(buffered, 0.7 * late);
}

TEST(FusionSim, OutputWithPendingHoldsAPoseAheadOfTheImuAtItsOwnTime) {
  // GIVEN poses handed over 5 ms after their time, mostly later than the newest 50 Hz IMU sample
  sim::Scenario s = default_scenario();
  s.duration_s = 30.0;
  s.pose_latency_s = 0.005;
  const sim::Run run = sim::make_run(s, 21u);
  const FusionOptions options = sim::matching_options(s);
  Fusion f(options);
  const auto truth_p = [](int64_t t_ns) { return sim::position(1e-9 * (t_ns - 1'000'000'000)); };
  ASSERT_LT((truth_p(run.truth[100].t_ns) - run.truth[100].x.p_w_b_m).norm(), 1e-12);
  double sq_predicted = 0.0, sq_newest = 0.0, moved = 0.0;
  int n = 0;
  for (const sim::Event& e : run.events) {
    if (e.kind == sim::Event::Kind::kImu) {
      f.add_imu(e.imu);
      continue;
    }
    const PoseStatus status = f.add_pose(e.pose);
    if (status != PoseStatus::kPending || e.pose.t_ns < 6'000'000'000) continue;
    // WHEN it waits for the IMU, the state handed out with it (and without)
    const std::size_t pending = f.pending_measurements();
    const uint64_t applied = f.health().poses_applied;
    int64_t pose_t_ns = -1;
    const FusionOutput predicted = f.output_with_pending(&pose_t_ns);
    const FusionOutput newest = f.output();
    // THEN it is at the pose's own time, and the filter itself has not moved
    ASSERT_TRUE(predicted.valid);
    EXPECT_EQ(pose_t_ns, e.pose.t_ns);
    EXPECT_EQ(predicted.t_ns, e.pose.t_ns - options.pose_delay_ns());
    EXPECT_GT(predicted.t_ns, newest.t_ns);
    EXPECT_EQ(f.pending_measurements(), pending);
    EXPECT_EQ(f.health().poses_applied, applied);
    sq_predicted += (predicted.state.p_w_b_m - truth_p(predicted.t_ns)).squaredNorm();
    sq_newest += (newest.state.p_w_b_m - truth_p(newest.t_ns)).squaredNorm();
    moved += (predicted.state.p_w_b_m - newest.state.p_w_b_m).norm();
    ++n;
  }
  const double rms_predicted = std::sqrt(sq_predicted / n), rms_newest = std::sqrt(sq_newest / n);
  std::printf("%d waiting poses: position RMS of the state with them %.4f m (at their time), "
              "without %.4f m (at the newest IMU sample); mean step %.4f m\n",
              n, rms_predicted, rms_newest, moved / n);
  // AND it is as good as the filter's own state (it holds one more pose)
  EXPECT_GT(n, 400);
  EXPECT_LT(rms_predicted, 1.05 * rms_newest);
  EXPECT_GT(moved / n, 1e-3);
  // And without waiting poses (the IMU runs on 1 s after the last pose) it is output().
  ASSERT_EQ(f.pending_measurements(), 0u);
  EXPECT_EQ(f.output_with_pending().state.p_w_b_m, f.output().state.p_w_b_m);
  EXPECT_EQ(f.output_with_pending().t_ns, f.output().t_ns);
}

TEST(FusionSim, EstimatesTheSensorExtrinsic) {
  // GIVEN T_b_v estimated in full, started 3.7 cm and 0.03 rad off WHEN fused for 90 s
  // THEN both errors shrink below half of their initial values.
  // The lever arm shows only through rotation against the doubly integrated accelerometer: with
  // the flown (very conservative) accelerometer noise it stays near its prior, so this test uses
  // an ADIS16448-class IMU (EuRoC's noise figures, rounded up).
  sim::Scenario s = default_scenario();
  s.duration_s = 90.0;
  s.noise.accel_mps2_sqrthz = 0.004;
  s.noise.gyro_radps_sqrthz = 4e-4;
  const sim::Run run = sim::make_run(s, 99u);
  FusionOptions o = sim::matching_options(s);
  o.T_b_v.mode = EstimateMode::kFull;
  o.T_b_v.position_sigma_m = 0.05;
  o.T_b_v.attitude_sigma_rad = 0.05;
  const Vec3 dp(0.03, -0.01, 0.02);
  const Vec3 dth(0.02, -0.02, 0.01);
  o.T_b_v.value = Transform(math::boxplus(s.T_b_v.rotation(), dth), s.T_b_v.translation() + dp);
  Fusion f(o);
  replay(run, f, [](int, const Fusion&) {});
  const State est = f.output().state;
  const double p_err = (est.p_b_v_m - s.T_b_v.translation()).norm();
  const double th_err = math::boxminus(est.q_b_v, s.T_b_v.rotation()).norm();
  const Covariance& P = f.output().covariance;
  std::printf("T_b_v error: %.4f m (from %.4f, sigma %.4f), %.4f rad (from %.4f, sigma %.4f)\n",
              p_err, dp.norm(), std::sqrt(P.block<3, 3>(err::kPbv.offset, err::kPbv.offset).trace()),
              th_err, dth.norm(),
              std::sqrt(P.block<3, 3>(err::kThetaBv.offset, err::kThetaBv.offset).trace()));
  EXPECT_LT(p_err, 0.5 * dp.norm());
  EXPECT_LT(th_err, 0.5 * dth.norm());
}

TEST(FusionSim, OutputsAtTheImuRateWithConsistentOdometryCovariances) {
  const sim::Scenario s = default_scenario();
  sim::Scenario shorter = s;
  shorter.duration_s = 10.0;
  const sim::Run run = sim::make_run(shorter, 3u);
  Fusion f(sim::matching_options(shorter));
  int outputs = 0;
  int64_t last_t = 0;
  replay(run, f, [&](int k, const Fusion& fus) {
    const FusionOutput out = fus.output();
    ASSERT_TRUE(out.valid);
    EXPECT_EQ(out.t_ns, run.truth[k].t_ns);
    EXPECT_GT(out.t_ns, last_t);
    last_t = out.t_ns;
    ++outputs;
    // Covariances symmetric positive definite.
    EXPECT_EQ(Eigen::LLT<Mat6>(out.pose_covariance).info(), Eigen::Success);
    EXPECT_EQ(Eigen::LLT<Mat6>(out.twist_covariance).info(), Eigen::Success);
    EXPECT_LT((out.covariance - out.covariance.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR((out.state.q_w_b.toRotationMatrix() * out.v_b_mps - out.state.v_w_b_mps).norm(),
                0.0, 1e-12);
  });
  // Every IMU sample after the first pose gives an output (50 Hz).
  EXPECT_GE(outputs, static_cast<int>(shorter.duration_s * shorter.imu_rate_hz) - 3);
}

}  // namespace
}  // namespace kestrel::fusion

namespace kestrel::fusion {
namespace {

TEST(FusionSim, PoseDelayOptionMapsStampsToImuTime) {
  // GIVEN the flown pose_delay_s (-0.0358 s: a pose stamped t belongs to IMU time t + 35.8 ms)
  // and poses stamped 35.8 ms early WHEN fused THEN the result is the same as with exact stamps
  // and no delay.
  sim::Scenario s = default_scenario();
  s.duration_s = 10.0;
  const sim::Run run = sim::make_run(s, 21u);
  FusionOptions exact = sim::matching_options(s);
  FusionOptions flown = exact;
  flown.pose_delay_s = FusionOptions().pose_delay_s;
  Fusion a(exact);
  Fusion b(flown);
  for (const sim::Event& e : run.events) {
    if (e.kind == sim::Event::Kind::kImu) {
      a.add_imu(e.imu);
      b.add_imu(e.imu);
    } else {
      a.add_pose(e.pose);
      PoseMeasurement shifted = e.pose;
      shifted.t_ns += flown.pose_delay_ns();
      b.add_pose(shifted);
    }
  }
  EXPECT_EQ(a.health().poses_applied, b.health().poses_applied);
  EXPECT_EQ((a.output().state.p_w_b_m - b.output().state.p_w_b_m).norm(), 0.0);
}

TEST(FusionSim, RingBufferInsertKeepsOrderAndDropsTheOldest) {
  RingBuffer<int> r(4);
  for (int i : {10, 20, 30}) r.push_back(i);
  EXPECT_EQ(r.insert(1, 15), 1);  // 10 15 20 30
  EXPECT_EQ(r.insert(3, 25), 2);  // full: 10 dropped -> 15 20 25 30
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0], 15);
  EXPECT_EQ(r[1], 20);
  EXPECT_EQ(r[2], 25);
  EXPECT_EQ(r[3], 30);
  EXPECT_EQ(r.insert(0, 1), -1);  // before the oldest of a full ring: nothing
  const auto key = [](int v) { return v; };
  EXPECT_EQ(r.last_at_or_before(14, key), -1);
  EXPECT_EQ(r.last_at_or_before(20, key), 1);
  EXPECT_EQ(r.last_at_or_before(99, key), 3);
  r.append() = 40;  // 20 25 30 40
  EXPECT_EQ(r.front(), 20);
  EXPECT_EQ(r.back(), 40);
}

}  // namespace
}  // namespace kestrel::fusion

namespace kestrel::fusion {
namespace {

TEST(FusionSim, GravityInitialisationTakesRollAndPitchFromTheImu) {
  // GIVEN a vehicle at rest, tilted by (0.1, -0.05) rad, and a first pose whose roll/pitch are
  // 0.05 rad off WHEN initialised from gravity THEN roll and pitch come from the accelerometer
  // and yaw from the pose; from the pose alone the tilt error stays.
  math::EulerZyx truth_e;
  truth_e.roll_rad = 0.1;
  truth_e.pitch_rad = -0.05;
  truth_e.yaw_rad = 1.2;
  const Quat q_w_b = math::quat_from_euler(truth_e);
  math::EulerZyx wrong_e = truth_e;
  wrong_e.roll_rad += 0.05;
  wrong_e.pitch_rad -= 0.05;
  FusionOptions o;
  o.pose_delay_s = 0.0;
  PoseMeasurement m;
  m.t_ns = 200'000'000;
  m.T_o_v = o.T_w_o.value.inverse() * Transform(math::quat_from_euler(wrong_e), Vec3(1, 2, 3)) *
            o.T_b_v.value;
  for (const InitAttitude mode : {InitAttitude::kGravity, InitAttitude::kPose}) {
    o.init_attitude = mode;
    Fusion f(o);
    for (int k = 0; k <= 10; ++k) {
      ImuSample u;
      u.t_ns = k * 20'000'000;
      u.accel_b_mps2 = q_w_b.conjugate() * Vec3(0, 0, o.gravity_mps2);
      f.add_imu(u);
    }
    ASSERT_EQ(f.add_pose(m), PoseStatus::kInitialised);
    const math::EulerZyx e = math::euler_from_quat(f.output().state.q_w_b);
    if (mode == InitAttitude::kGravity) {
      EXPECT_NEAR(e.roll_rad, truth_e.roll_rad, 1e-9);
      EXPECT_NEAR(e.pitch_rad, truth_e.pitch_rad, 1e-9);
      EXPECT_NEAR(e.yaw_rad, wrong_e.yaw_rad, 1e-9);
    } else {
      EXPECT_NEAR(e.roll_rad, wrong_e.roll_rad, 1e-9);
      EXPECT_NEAR(e.pitch_rad, wrong_e.pitch_rad, 1e-9);
    }
    // Initialised at the pose's own time, propagated to the newest IMU sample.
    EXPECT_EQ(f.output().t_ns, 200'000'000);
    // The sensor's position is the measured one (the body's follows through the lever arm).
    EXPECT_LT((predict_pose(f.output().state).translation() - m.T_o_v.translation()).norm(),
              1e-9);
  }
}

TEST(FusionSim, YawOnlyOdometryFrameStaysYawOnly) {
  // GIVEN T_w_o estimated as position + yaw WHEN fused THEN its roll/pitch error has exactly
  // zero covariance (and gain), q_w_o stays a rotation about z, and the state tracks as well as
  // with T_w_o fixed (with one pose sensor T_w_o is unobservable: it keeps its prior).
  sim::Scenario s = default_scenario();
  s.duration_s = 30.0;
  const sim::Run run = sim::make_run(s, 31u);
  const auto run_with = [&](EstimateMode mode) {
    FusionOptions o = sim::matching_options(s);
    o.T_w_o.mode = mode;
    Fusion f(o);
    double sum = 0.0;
    int n = 0;
    replay(run, f, [&](int k, const Fusion& fus) {
      sum += (fus.output().state.p_w_b_m - run.truth[k].x.p_w_b_m).squaredNorm();
      ++n;
    });
    return std::make_pair(f.output(), std::sqrt(sum / n));
  };
  const auto [fixed_out, fixed_rms] = run_with(EstimateMode::kFixed);
  const auto [yaw_out, yaw_rms] = run_with(EstimateMode::kPositionYaw);
  const Covariance& P = yaw_out.covariance;
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(P.row(err::kThetaWo.offset + i).cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_GT(P(err::kThetaWo.offset + 2, err::kThetaWo.offset + 2), 0.0);
  const Vec3 axis = math::boxminus(yaw_out.state.q_w_o, Quat::Identity());
  EXPECT_LT(std::hypot(axis.x(), axis.y()), 1e-12);
  EXPECT_LT(yaw_rms, 2.0 * fixed_rms + 0.01);
  const double fixed_wo_norm =
      fixed_out.covariance.block<6, 6>(err::kPwo.offset, err::kPwo.offset).norm();
  EXPECT_EQ(fixed_wo_norm, 0.0);
}

}  // namespace
}  // namespace kestrel::fusion
