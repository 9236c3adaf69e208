// Solve time of the nonlinear MPC per control step, over closed-loop runs on the nominal model:
// a step response (1 m in x, y and z and back) and a trajectory (a horizontal circle with a
// vertical oscillation and a turning yaw). Reports the median, the 99th percentile and the
// maximum of the per-step solve time (NmpcResult::solve_time_ns, the whole solve() call) as
// counters p50_us, p99_us, max_us, plus the mean QP iterations.
//
//   build-*/bench/kestrel_nmpc_benchmark --benchmark_repetitions=1
#include <algorithm>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "daemon/control/nmpc.h"

namespace kestrel::control {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRunDuration_s = 10.0;

enum class Scenario { kStep, kTrajectory };

ReferencePoint reference_at(Scenario scenario, double t_s) {
  ReferencePoint r;
  if (scenario == Scenario::kStep) {
    const bool away = t_s >= 1.0 && t_s < 5.5;
    r.p_w_m = away ? Eigen::Vector3d(1.0, 1.0, 2.0) : Eigen::Vector3d(0.0, 0.0, 1.0);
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
  r.a_w_mps2 = Eigen::Vector3d(-kRadius_m * w * w * c, -kRadius_m * w * w * s,
                               -4.0 * w * w * kHeave_m * s2);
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
  std::vector<double> solve_us;
  solve_us.reserve(static_cast<std::size_t>(steps) * 64);
  long qp_iterations = 0;
  const Eigen::Vector3d external_accel_w_mps2(0.3, -0.2, 0.1);

  for (auto _ : state) {
    mpc.reset();
    StateVector x = StateVector::Zero();
    x[StateIndex::kPosition + 2] = 1.0;
    for (int i = 0; i < steps; ++i) {
      const double t = i * period;
      for (int k = 0; k <= N; ++k) reference[k] = reference_at(scenario, t + k * dt);
      const NmpcResult res = mpc.solve(x, reference, external_accel_w_mps2);
      benchmark::DoNotOptimize(res.command);
      solve_us.push_back(1e-3 * static_cast<double>(res.solve_time_ns));
      qp_iterations += res.qp_iterations;
      const InputVector u(res.command.roll_cmd_rad, res.command.pitch_cmd_rad,
                          res.command.thrust_mps2);
      x = discrete_step(x, u, options.model_params(external_accel_w_mps2,
                                                   res.command.yaw_rate_cmd_radps),
                        period);
    }
  }
  std::vector<double> sorted = solve_us;
  std::sort(sorted.begin(), sorted.end());
  auto quantile = [&sorted](double q) {
    const auto i = static_cast<std::size_t>(std::floor(q * static_cast<double>(sorted.size() - 1)));
    return sorted[i];
  };
  state.counters["p50_us"] = quantile(0.50);
  state.counters["p99_us"] = quantile(0.99);
  state.counters["max_us"] = sorted.back();
  state.counters["steps"] = static_cast<double>(sorted.size());
  state.counters["qp_iter_mean"] =
      static_cast<double>(qp_iterations) / static_cast<double>(sorted.size());
}

void BM_NmpcClosedLoopStep(benchmark::State& state) { closed_loop(state, Scenario::kStep); }
void BM_NmpcClosedLoopTrajectory(benchmark::State& state) {
  closed_loop(state, Scenario::kTrajectory);
}

BENCHMARK(BM_NmpcClosedLoopStep)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NmpcClosedLoopTrajectory)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace kestrel::control
