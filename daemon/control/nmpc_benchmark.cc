// Solve time of the nonlinear MPC per control step, over closed-loop runs on the nominal model:
// a step response (1 m in x, y and z and back), a trajectory (a horizontal circle with a
// vertical oscillation and a turning yaw) and a step large enough to saturate the inputs. Reports
// the median, the 99th percentile and the maximum of the per-step solve time
// (NmpcResult::solve_time_ns, the whole solve() call, wall clock) as counters p50_us, p99_us,
// max_us; the same quantiles of the thread's CPU time per solve (cpu_p50_us, cpu_p99_us: without
// preemption by other processes); the mean QP iterations and the fraction of steps with an input at
// a bound.
//
//   build-*/bench/kestrel_nmpc_benchmark --benchmark_repetitions=1
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "daemon/control/nmpc.h"

namespace kestrel::control {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRunDuration_s = 10.0;

// CPU time of the calling thread [ns]: unlike the wall time it excludes preemption by other
// processes, which dominates the tail on a loaded 2-core machine.
int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

enum class Scenario { kStep, kTrajectory, kSaturatingStep };

ReferencePoint reference_at(Scenario scenario, double t_s) {
  ReferencePoint r;
  if (scenario == Scenario::kStep) {
    const bool away = t_s >= 1.0 && t_s < 5.5;
    r.p_w_m = away ? Eigen::Vector3d(1.0, 1.0, 2.0) : Eigen::Vector3d(0.0, 0.0, 1.0);
    return r;
  }
  if (scenario == Scenario::kSaturatingStep) {  // drives roll, pitch and thrust into the bounds
    const bool away = t_s >= 1.0 && t_s < 5.5;
    r.p_w_m = away ? Eigen::Vector3d(8.0, -6.0, 5.0) : Eigen::Vector3d(0.0, 0.0, 1.0);
    return r;
  }
  constexpr double kRadius_m = 1.5;
  constexpr double kOmega_radps = 2.0 * kPi / 6.0;
  constexpr double kHeave_m = 0.3;
  const double c = std::cos(kOmega_radps * t_s), s = std::sin(kOmega_radps * t_s);
  const double c2 = std::cos(2.0 * kOmega_radps * t_s), s2 = std::sin(2.0 * kOmega_radps * t_s);
  const double w = kOmega_radps;
  r.p_w_m = Eigen::Vector3d(kRadius_m * (c - 1.0), kRadius_m * s, 1.0 + kHeave_m * s2);
  r.v_w_mps = Eigen::Vector3d(-kRadius_m * w * s, kRadius_m * w * c, 2.0 * w * kHeave_m * c2);
  r.a_w_mps2 =
      Eigen::Vector3d(-kRadius_m * w * w * c, -kRadius_m * w * w * s, -4.0 * w * w * kHeave_m * s2);
  r.yaw_rad = 0.3 * t_s;
  r.yaw_rate_radps = 0.3;
  return r;
}

void closed_loop(benchmark::State& state, Scenario scenario) {
  const NmpcOptions options;
  NonlinearMpc mpc(options);
  const int N = options.horizon_steps;
  const double dt = options.prediction_step_s;
  const double period = options.control_period_s;
  const int steps = static_cast<int>(std::lround(kRunDuration_s / period));
  std::vector<ReferencePoint> reference(static_cast<std::size_t>(N + 1));
  std::vector<double> solve_us, solve_cpu_us;
  solve_us.reserve(static_cast<std::size_t>(steps) * 64);
  solve_cpu_us.reserve(static_cast<std::size_t>(steps) * 64);
  long qp_iterations = 0;
  long saturated_steps = 0;
  const Eigen::Vector3d external_accel_w_mps2(0.3, -0.2, 0.1);

  for (auto _ : state) {
    mpc.reset();
    StateVector x = StateVector::Zero();
    x[StateIndex::kPosition + 2] = 1.0;
    for (int i = 0; i < steps; ++i) {
      const double t = i * period;
      for (int k = 0; k <= N; ++k) reference[k] = reference_at(scenario, t + k * dt);
      const int64_t cpu0 = thread_cpu_ns();
      const NmpcResult res = mpc.solve(x, reference, external_accel_w_mps2);
      const int64_t cpu1 = thread_cpu_ns();
      benchmark::DoNotOptimize(res.command);
      solve_us.push_back(1e-3 * static_cast<double>(res.solve_time_ns));
      solve_cpu_us.push_back(1e-3 * static_cast<double>(cpu1 - cpu0));
      qp_iterations += res.qp_iterations;
      if (res.active_bounds > 0) ++saturated_steps;
      const InputVector u(res.command.roll_cmd_rad, res.command.pitch_cmd_rad,
                          res.command.thrust_mps2);
      x = discrete_step(x, u,
                        options.model_params(external_accel_w_mps2, res.command.yaw_rate_cmd_radps),
                        period);
    }
  }
  auto quantile = [](std::vector<double>& v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(std::floor(q * static_cast<double>(v.size() - 1)))];
  };
  state.counters["p50_us"] = quantile(solve_us, 0.50);
  state.counters["p99_us"] = quantile(solve_us, 0.99);
  state.counters["max_us"] = solve_us.back();
  state.counters["cpu_p50_us"] = quantile(solve_cpu_us, 0.50);
  state.counters["cpu_p99_us"] = quantile(solve_cpu_us, 0.99);
  const std::vector<double>& sorted = solve_us;
  state.counters["steps"] = static_cast<double>(sorted.size());
  state.counters["qp_iter_mean"] =
      static_cast<double>(qp_iterations) / static_cast<double>(sorted.size());
  state.counters["saturated_frac"] =
      static_cast<double>(saturated_steps) / static_cast<double>(sorted.size());
}

void BM_NmpcClosedLoopStep(benchmark::State& state) { closed_loop(state, Scenario::kStep); }
void BM_NmpcClosedLoopTrajectory(benchmark::State& state) {
  closed_loop(state, Scenario::kTrajectory);
}

void BM_NmpcClosedLoopSaturatingStep(benchmark::State& state) {
  closed_loop(state, Scenario::kSaturatingStep);
}

BENCHMARK(BM_NmpcClosedLoopStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NmpcClosedLoopSaturatingStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NmpcClosedLoopTrajectory)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace kestrel::control
