// The VIO on the seeded simulated 60 s hover (the "must show": position RMS), through
// the same input path as kestreld --replay: the `kestrel-sim --export-euroc` folder (exported once
// per test run into the build tree by the ctest fixture, tests/vio/CMakeLists.txt), ReplaySource,
// vi_input.h, VioFilter. What is measured and how the NEES bounds are computed: sim_flight.h.
#include <string>

#include <gtest/gtest.h>

#include "daemon/vio/vio_options.h"
#include "tests/vio/sim_flight.h"

namespace kestrel::vio {
namespace {

TEST(VioSimFlight, Hover60sPositionRms) {
  const std::string dir = test::sim_dir(KESTREL_VIO_SIM_DIR, "hover_60s");
  if (!test::exported(dir)) GTEST_SKIP() << dir << " not exported (ctest runs the export fixture)";
  // GIVEN the 60 s hover at 1 m (seed 1) and the indoor parameter set
  const VioOptions options = test::sim_options(KESTREL_SOURCE_DIR "/config/vio_indoor.yaml");
  // WHEN the filter runs over it
  const test::FlightResult r = test::run_flight(dir, options, /*verbose=*/true);
  test::print("hover_60s", r);
  // THEN the position RMS against the truth is within the paper's indoor hover figure, it tracks
  // its features
  EXPECT_GE(r.duration_s, 55.0);
  EXPECT_LE(r.position_rms_m, 0.013);
  EXPECT_GE(r.min_tracked, 20);
}

}  // namespace
}  // namespace kestrel::vio
