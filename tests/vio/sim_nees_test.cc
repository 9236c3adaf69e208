// Filter consistency on seeded simulated flights (the "must show": NEES within its 95 %
// bounds over the run): the gentle trajectory (missions/examples/trajectory_gentle.yaml, 12 s:
// 2 s at rest, then the path at up to 0.5 m/s) exported with kestrel-sim --export-euroc for
// kSeeds seeds (different IMU noise, turn-on biases, image noise; the ctest fixtures), each run
// through ReplaySource and VioFilter with the indoor parameter set; the Monte-Carlo average NEES of
// the observable state (robocentric velocity and tilt, 5 dof) per frame against its chi^2 bounds.
// Definitions: sim_flight.h.
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "daemon/vio/state.h"
#include "daemon/vio/vio_options.h"
#include "tests/vio/sim_flight.h"

namespace kestrel::vio {
namespace {

constexpr int kSeeds = 4;
// A consistent filter has 95 % of the frames inside in expectation; the frames are correlated, so
// the test allows 10 points below that.
constexpr double kMinInside = 0.85;

// The NEES's error convention is the filter's: errors drawn from P through the filter's own
// boxplus (true = estimate (+) delta) give a mean NEES of 5; with the velocity error's sign
// flipped (estimate - truth, as before session 9) a velocity-tilt correlation inflates it.
TEST(VioSimNees, ObservableErrorFollowsTheFiltersErrorConvention) {
  // GIVEN an estimate away from level and a covariance whose velocity is strongly correlated
  // with the attitude (as the IMU's prediction correlates them)
  State x;
  x.q_o_v = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX());
  x.v_v_mps = Eigen::Vector3d(0.8, -0.2, 0.1);
  const int n = StateIndex::dim(0);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M(i, j) = normal(rng);
  }
  for (int k = 0; k < 3; ++k) {  // the velocity follows the attitude, plus a fifth of its own
    M.row(StateIndex::kVel + k) =
        M.row(StateIndex::kAtt + (k + 1) % 3) + 0.2 * M.row(StateIndex::kVel + k);
  }
  Eigen::VectorXd scale = Eigen::VectorXd::Constant(n, 0.01);
  scale.segment<3>(StateIndex::kVel).setConstant(0.05);
  const Eigen::MatrixXd S = scale.asDiagonal();
  const Eigen::MatrixXd P = S * M * M.transpose() * S / n;
  const Eigen::MatrixXd C = P.llt().matrixL();
  // WHEN the truth is drawn as estimate (+) delta, delta ~ N(0, P), many times
  constexpr int kDraws = 4000;
  double mean = 0.0, mean_flipped = 0.0;
  for (int d = 0; d < kDraws; ++d) {
    Eigen::VectorXd xi(n);
    for (int i = 0; i < n; ++i) xi[i] = normal(rng);
    const State t = boxplus(x, C * xi);
    mean += test::observable_error(x, P, t.v_v_mps, t.q_o_v.toRotationMatrix()).nees / kDraws;
    const Eigen::Vector3d v_flipped = 2.0 * x.v_v_mps - t.v_v_mps;  // estimate - truth
    mean_flipped +=
        test::observable_error(x, P, v_flipped, t.q_o_v.toRotationMatrix()).nees / kDraws;
  }
  std::printf("mean NEES %.3f (5 dof), with the velocity error's sign flipped %.3f\n", mean,
              mean_flipped);
  // THEN the mean NEES is chi^2(5)'s (its standard error here 0.05), the flipped one is not
  EXPECT_NEAR(mean, 5.0, 0.25);
  EXPECT_GT(mean_flipped, 7.0);
}

TEST(VioSimNees, MonteCarloNeesWithinItsBounds) {
  std::vector<std::string> dirs;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    dirs.push_back(test::sim_dir(KESTREL_VIO_SIM_DIR, "gentle_seed" + std::to_string(seed)));
    if (!test::exported(dirs.back())) {
      GTEST_SKIP() << dirs.back() << " not exported (ctest runs the export fixture)";
    }
  }
  // GIVEN kSeeds seeded exports of the same flight and the indoor parameter set
  const VioOptions options = test::sim_options(KESTREL_SOURCE_DIR "/config/vio_indoor.yaml");
  // WHEN the filter runs over each
  const test::MonteCarloNees mc = test::run_monte_carlo(dirs, options);
  // THEN the average NEES lies within its 95 % bounds over the run
  EXPECT_GE(mc.frames, 300);
  EXPECT_GE(mc.inside_fraction, kMinInside);
  EXPECT_GE(mc.mean_anees, mc.lower);
  EXPECT_LE(mc.mean_anees, mc.upper);
}

// The detection's FAST pre-pass (detection.fast_prepass_threshold) only saves time: over a whole
// flight, with features leaving the image and detections among the remaining ones, the estimate
// is bit for bit that of one pass at fast_threshold.
TEST(VioSimDetection, PrepassLeavesTheFlightBitForBitUnchanged) {
  const std::string dir = test::sim_dir(KESTREL_VIO_SIM_DIR, "gentle_seed1");
  if (!test::exported(dir)) GTEST_SKIP() << dir << " not exported (ctest runs the export fixture)";
  VioOptions options = test::sim_options(KESTREL_SOURCE_DIR "/config/vio_indoor.yaml");
  ASSERT_GT(options.fast_prepass_threshold, options.fast_threshold);
  const test::FlightResult two_pass = test::run_flight(dir, options);
  options.fast_prepass_threshold = options.fast_threshold;
  const test::FlightResult one_pass = test::run_flight(dir, options);
  ASSERT_EQ(two_pass.samples.size(), one_pass.samples.size());
  ASSERT_GE(one_pass.detection_frames, 3);  // the first frame and later ones among features
  EXPECT_EQ(two_pass.detection_frames, one_pass.detection_frames);
  EXPECT_EQ(two_pass.features_added, one_pass.features_added);
  for (size_t k = 0; k < one_pass.samples.size(); ++k) {
    ASSERT_EQ(two_pass.samples[k].p_w_v_est, one_pass.samples[k].p_w_v_est) << "frame " << k;
    ASSERT_EQ(two_pass.samples[k].nees, one_pass.samples[k].nees) << "frame " << k;
  }
  std::printf("gentle_seed1: %d frames, %d detections adding %d features: identical\n",
              one_pass.frames, one_pass.detection_frames, one_pass.features_added);
}

}  // namespace
}  // namespace kestrel::vio
