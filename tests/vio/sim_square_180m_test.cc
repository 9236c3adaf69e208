// The VIO on the seeded simulated 15 m square flown 3 times (~180 m; the "must show":
// end-point drift), through the same input path as kestreld --replay (see
// sim_hover_60s_test.cc and sim_flight.h).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "daemon/vio/vio_options.h"
#include "tests/vio/sim_flight.h"

namespace kestrel::vio {
namespace {

TEST(VioSimFlight, Square180mEndPointDrift) {
  const std::string dir = test::sim_dir(KESTREL_VIO_SIM_DIR, "square_180m");
  if (!test::exported(dir)) GTEST_SKIP() << dir << " not exported (ctest runs the export fixture)";
  // GIVEN the 15 m square flown 3 times at 1.288 m (seed 1) and the outdoor parameter set
  const VioOptions options = test::sim_options(KESTREL_SOURCE_DIR "/config/vio_outdoor.yaml");
  // WHEN the filter runs over it
  const test::FlightResult r = test::run_flight(dir, options, /*verbose=*/true);
  test::print("square_180m", r);
  // THEN the end-point drift is within 0.8 % of the distance flown
  EXPECT_GE(r.distance_m, 170.0);
  EXPECT_LE(r.final_error_m, 0.008 * r.distance_m);
  EXPECT_GE(r.min_tracked, 15);
}

// Filter consistency on the square (the "must show": NEES within its 95 % bounds over the
// run), as on the gentle flights (sim_nees_test.cc): kSquareSeeds seeded exports of the same
// square (different IMU noise, turn-on biases, image noise), the Monte-Carlo average NEES of the
// observable state (robocentric velocity and tilt, 5 dof) per frame against its chi^2 bounds.
constexpr int kSquareSeeds = 3;
constexpr double kMinInside = 0.85;  // as sim_nees_test.cc: 95 % expected, frames correlated

TEST(VioSimFlight, Square180mMonteCarloNeesWithinItsBounds) {
  std::vector<std::string> dirs;
  for (int seed = 1; seed <= kSquareSeeds; ++seed) {
    const std::string folder = seed == 1 ? "square_180m" : "square_180m_seed" + std::to_string(seed);
    dirs.push_back(test::sim_dir(KESTREL_VIO_SIM_DIR, folder));
    if (!test::exported(dirs.back())) {
      GTEST_SKIP() << dirs.back() << " not exported (ctest runs the export fixture)";
    }
  }
  // GIVEN kSquareSeeds seeded exports of the square and the outdoor parameter set
  const VioOptions options = test::sim_options(KESTREL_SOURCE_DIR "/config/vio_outdoor.yaml");
  // WHEN the filter runs over each
  std::vector<test::FlightResult> runs;
  const test::MonteCarloNees mc = test::run_monte_carlo(dirs, options, &runs);
  // THEN the average NEES lies within its 95 % bounds over the run, and every run keeps the drift
  EXPECT_GE(mc.frames, 13000);
  EXPECT_GE(mc.inside_fraction, kMinInside);
  EXPECT_GE(mc.mean_anees, mc.lower);
  EXPECT_LE(mc.mean_anees, mc.upper);
  for (const test::FlightResult& r : runs) EXPECT_LE(r.final_error_m, 0.008 * r.distance_m);
}

}  // namespace
}  // namespace kestrel::vio
