// The VIO on the seeded simulated 15 m square flown 3 times (~180 m; the "must show":
// end-point drift), through the same input path as kestreld --replay (see
// sim_hover_60s_test.cc and sim_flight.h).
#include <string>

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

}  // namespace
}  // namespace kestrel::vio
