// Several vehicles on one DDS domain: `kestrel sim --vehicles 3` (three kestrel-sim + kestreld
// pairs in lockstep), then `kestrel status` lists all three, `kestrel watch --once --json` shows
// the fleet, and a command with --vehicle reaches only its vehicle (ground truth of each).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "gcs/client/process.h"
#include "gcs/client/sim_fleet.h"
#include "sim/truth/truth_page.h"
#include "tests/support/kestrel_cli.h"
#include "tests/support/sim_flight.h"

namespace kestrel {
namespace {

namespace fs = std::filesystem;

using test::slurp_file;
using test::source_path;

// `kestrel args...` (output files under the system's temporary folder): stdout and exit code.
std::pair<std::string, int> kestrel(std::vector<std::string> args) {
  const test::KestrelOutput r =
      test::run_kestrel(std::move(args), fs::temp_directory_path() / "kestrel-fleet-test-runs");
  return {r.out, r.code};
}

TEST(FleetNames, OneKeepsTheNameSeveralAreNumbered) {
  EXPECT_EQ(gcs::fleet_vehicle_names("m100", 1), std::vector<std::string>{"m100"});
  EXPECT_EQ(gcs::fleet_vehicle_names("m100", 3),
            (std::vector<std::string>{"m100_1", "m100_2", "m100_3"}));
  EXPECT_THROW(gcs::fleet_vehicle_names("m100", 0), std::invalid_argument);
}

// GIVEN `kestrel sim --vehicles 3 --lockstep --json` with the position controller
// WHEN `kestrel status --json`, `kestrel watch --once --json` run, and vehicle 2 alone takes off
// THEN status lists the three vehicles, watch shows them, vehicle 2 is in the air and 1 and 3 are
//      on the ground; Ctrl-C (SIGINT) stops the fleet cleanly (exit 0)
TEST(Fleet, ThreeVehiclesOnOneDomain) {
  const std::string base = test::unique_vehicle_name("fl");
  const fs::path out = fs::temp_directory_path() / (base + "_sim.jsonl");
  std::vector<std::string> argv = {std::string(KESTREL_BIN_DIR) + "/kestrel", "sim", "--vehicles", "3",
                                   "--vehicle", base, "--lockstep", "--json", "--seed", "4",
                                   "--scenario", source_path("sim/scenarios/hover_indoor.yaml")};
  std::vector<std::string> daemon_args = test::sim_truth_stack_args();
  daemon_args.push_back("--no-log");
  for (const std::string& a : daemon_args) argv.push_back("--daemon-arg=" + a);
  gcs::ChildProcess sim("kestrel sim", argv, out.string());
  const auto names = gcs::fleet_vehicle_names(base, 3);
  // Running once the "running" event is out.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (slurp_file(out).find("\"event\":\"running\"") == std::string::npos) {
    ASSERT_TRUE(sim.running()) << slurp_file(out);
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << slurp_file(out);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  {
    std::set<std::string> seen;
    // Discovery of the third daemon can trail the launcher's "running" event on a loaded 2-core
    // machine (three simulators and three daemons start at once): ask again until all are seen.
    const auto seen_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    // Other tests' vehicles may share the domain: wait for these three, not for any three.
    auto all_seen = [&] {
      return std::all_of(names.begin(), names.end(), [&](const std::string& v) { return seen.count(v) > 0; });
    };
    while (!all_seen() && std::chrono::steady_clock::now() < seen_deadline) {
      if (!seen.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
      auto [text, code] = kestrel({"status", "--json", "--timeout", "10"});
      std::istringstream in(text);
      std::string line;
      while (std::getline(in, line)) {
        auto j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_object() && j.contains("vehicle")) seen.insert(j["vehicle"].get<std::string>());
      }
    }
    for (const std::string& v : names) EXPECT_TRUE(seen.count(v)) << v << " missing from kestrel status";
  }
  {
    auto [text, code] = kestrel({"watch", "--once", "--json", "--timeout", "10"});
    EXPECT_EQ(code, 0) << text;
    for (const std::string& v : names) EXPECT_NE(text.find("\"" + v + "\""), std::string::npos) << v << ": " << text;
  }
  {
    auto [text, code] =
        kestrel({"takeoff", "--wait", "--json", "--timeout", "60", "--vehicle", names[1]});
    EXPECT_EQ(code, 0) << text;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    sim::TruthReader truth(sim::default_truth_path(names[i]));
    auto t = truth.read();
    ASSERT_TRUE(t) << names[i];
    std::printf("%s: z = %.3f m\n", names[i].c_str(), t->p_w_b_m.z());
    if (i == 1) {
      EXPECT_GT(t->p_w_b_m.z(), 0.5) << names[i] << " took off";
    } else {
      EXPECT_LT(t->p_w_b_m.z(), 0.1) << names[i] << " stayed on the ground";
    }
  }
  EXPECT_TRUE(sim.stop(20'000'000'000));
  EXPECT_TRUE(sim.exited_cleanly()) << sim.exit_description() << "\n" << slurp_file(out);
  const std::string events = slurp_file(out);
  EXPECT_NE(events.find("\"event\":\"stopped\""), std::string::npos) << events;
  EXPECT_NE(events.find("cleanly"), std::string::npos) << events;
  // Every vehicle of the fleet ran under its own name, in its own run folder.
  for (const std::string& v : names) EXPECT_NE(events.find("\"vehicle\":\"" + v + "\""), std::string::npos) << v;
  fs::remove(out);
}

}  // namespace
}  // namespace kestrel
