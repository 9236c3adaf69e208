// Filter consistency on seeded simulated flights (the "must show": NEES within its 95 %
// bounds over the run): the gentle trajectory (missions/examples/trajectory_gentle.yaml, 12 s:
// 2 s at rest, then the path at up to 0.5 m/s) exported with kestrel-sim --export-euroc for
// kSeeds seeds (different IMU noise, turn-on biases, image noise; the ctest fixtures), each run
// through ReplaySource and VioFilter with the indoor parameter set; the Monte-Carlo average NEES of
// the observable state (robocentric velocity and tilt, 5 dof) per frame against its chi^2 bounds.
// Definitions: sim_flight.h.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "daemon/vio/vio_options.h"
#include "tests/vio/sim_flight.h"

namespace kestrel::vio {
namespace {

constexpr int kSeeds = 4;
// A consistent filter has 95 % of the frames inside in expectation; the frames are correlated, so
// the test allows 10 points below that.
constexpr double kMinInside = 0.85;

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
  std::vector<test::FlightResult> runs;
  for (const std::string& dir : dirs) {
    runs.push_back(test::run_flight(dir, options));
    test::print(dir.c_str(), runs.back());
  }
  const test::MonteCarloNees mc = test::monte_carlo_nees(runs);
  test::print(mc);
  // THEN the average NEES lies within its 95 % bounds over the run
  EXPECT_GE(mc.frames, 300);
  EXPECT_GE(mc.inside_fraction, kMinInside);
  EXPECT_GE(mc.mean_anees, mc.lower);
  EXPECT_LE(mc.mean_anees, mc.upper);
}

}  // namespace
}  // namespace kestrel::vio
