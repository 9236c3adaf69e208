// Real-time factor of the simulated vehicle: simulated seconds per wall-clock second, as the
// counter "real_time_factor" (a rate counter over the simulated seconds).
//  - BM_VehicleStep: the vehicle alone (dynamics, N1 model, wind, battery, telemetry) at 400 Hz.
//  - BM_LockstepVehicle: the same in lockstep with a consumer thread on LockstepClock that, like
//    kestreld's 50 Hz loop, sleeps to each next 20 ms deadline.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <string>
#include <thread>

#include "common/time/lockstep.h"
#include "sim/vehicle/vehicle.h"

namespace {

using kestrel::sim::Scenario;
using kestrel::sim::SimVehicle;
constexpr int kStepsPerIteration = 400;  // one simulated second
constexpr int64_t kConsumerPeriodNs = 20'000'000;

Scenario hover_scenario() {
  Scenario s;
  s.initial.position_w_m = Eigen::Vector3d(0.0, 0.0, 1.2);
  s.wind = kestrel::sim::wind_preset("outdoor");
  return s;
}

void BM_VehicleStep(benchmark::State& state) {
  SimVehicle vehicle(hover_scenario());
  double sim_s = 0.0;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) vehicle.step();
    sim_s += kStepsPerIteration * SimVehicle::kStepS;
    benchmark::DoNotOptimize(vehicle.telemetry());
  }
  state.counters["real_time_factor"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VehicleStep)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LockstepVehicle(benchmark::State& state) {
  const std::string path = "/dev/shm/kestrel-bench-" + std::to_string(getpid()) + ".lockstep";
  constexpr int64_t kStartNs = 1'000'000'000;
  kestrel::time::LockstepServer server(path, kStartNs);
  std::thread consumer([&] {
    kestrel::time::LockstepClock clock(path);
    int64_t t = clock.now_ns();
    while (clock.sleep_until_ns(t + kConsumerPeriodNs)) t += kConsumerPeriodNs;
  });
  server.wait_for_attach(5 * kestrel::time::kNsPerS);
  SimVehicle vehicle(hover_scenario(), kStartNs);
  uint64_t tx[kestrel::time::LockstepBlock::kStreams] = {};
  double sim_s = 0.0;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) {
      vehicle.step();
      server.publish(vehicle.now_ns(), tx);
      server.wait_for_consumer(vehicle.now_ns(), kestrel::time::kNsPerS);
    }
    sim_s += kStepsPerIteration * SimVehicle::kStepS;
  }
  server.stop();
  consumer.join();
  state.counters["real_time_factor"] = benchmark::Counter(sim_s, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LockstepVehicle)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
