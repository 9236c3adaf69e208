// The nonlinear MPC: equilibrium, closed-loop behaviour on the nominal model (the test
// simulates the controller's own discrete model at 50 Hz), bounds, external force
// compensation, warm start, determinism, bad input.
#include "daemon/control/nmpc.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

namespace kestrel::control {
namespace {

constexpr double kBoundSlack = 1e-12;

std::vector<ReferencePoint> hold(const NonlinearMpc& mpc, const Eigen::Vector3d& p_w_m,
                                 double yaw_rad = 0.0) {
  ReferencePoint r;
  r.p_w_m = p_w_m;
  r.yaw_rad = yaw_rad;
  return std::vector<ReferencePoint>(static_cast<std::size_t>(mpc.horizon() + 1), r);
}

StateVector at(const Eigen::Vector3d& p_w_m, double yaw_rad = 0.0) {
  StateVector x = StateVector::Zero();
  x.segment<3>(StateIndex::kPosition) = p_w_m;
  x[StateIndex::kYaw] = yaw_rad;
  return x;
}

InputVector input_of(const NmpcCommand& c) {
  return InputVector(c.roll_cmd_rad, c.pitch_cmd_rad, c.thrust_mps2);
}

bool within_bounds(const NmpcOptions& o, const InputVector& u) {
  return std::abs(u[0]) <= o.roll_max_rad + kBoundSlack &&
         std::abs(u[1]) <= o.pitch_max_rad + kBoundSlack &&
         u[2] >= o.thrust_min_mps2 - kBoundSlack && u[2] <= o.thrust_max_mps2 + kBoundSlack;
}

// The plant: the controller's model integrated over one control period with the command held.
StateVector plant_step(const NmpcOptions& o, const StateVector& x, const NmpcCommand& c,
                       const Eigen::Vector3d& external_accel_w_mps2) {
  return discrete_step(x, input_of(c), o.model_params(external_accel_w_mps2, c.yaw_rate_cmd_radps),
                       o.control_period_s);
}

struct LoopRun {
  std::vector<StateVector> states;  // one per control step, before the step
  std::vector<NmpcResult> results;
  bool bounds_ok = true;
  int qp_iterations = 0;
  double true_cost_sum = 0.0;
};

// Closed loop towards a constant set point for duration_s.
LoopRun closed_loop(NonlinearMpc& mpc, StateVector x, const std::vector<ReferencePoint>& reference,
                    double duration_s, const Eigen::Vector3d& f_true = Eigen::Vector3d::Zero(),
                    const Eigen::Vector3d& f_known = Eigen::Vector3d::Zero(), bool cold = false) {
  const NmpcOptions& o = mpc.options();
  LoopRun run;
  const int steps = static_cast<int>(std::lround(duration_s / o.control_period_s));
  for (int i = 0; i < steps; ++i) {
    if (cold) mpc.reset();
    const NmpcResult res = mpc.solve(x, reference, f_known);
    run.states.push_back(x);
    run.results.push_back(res);
    run.qp_iterations += res.qp_iterations;
    run.true_cost_sum += mpc.evaluate_cost(x, res.predicted_inputs, reference, f_known);
    run.bounds_ok = run.bounds_ok && within_bounds(o, input_of(res.command));
    for (const InputVector& u : res.predicted_inputs)
      run.bounds_ok = run.bounds_ok && within_bounds(o, u);
    x = plant_step(o, x, res.command, f_true);
  }
  run.states.push_back(x);
  return run;
}

TEST(Nmpc, HoverEquilibriumGivesHoverThrustAndZeroCost) {
  // GIVEN the vehicle hovering at the reference WHEN solving THEN u = (0, 0, g), cost-to-go 0.
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const Eigen::Vector3d p(1.0, -2.0, 1.5);
  const auto ref = hold(mpc, p, 0.3);
  for (int i = 0; i < 3; ++i) {  // cold, then warm
    const NmpcResult res = mpc.solve(at(p, 0.3), ref, Eigen::Vector3d::Zero());
    ASSERT_EQ(res.status, NmpcStatus::kConverged);
    EXPECT_NEAR(res.command.roll_cmd_rad, 0.0, 1e-12);
    EXPECT_NEAR(res.command.pitch_cmd_rad, 0.0, 1e-12);
    EXPECT_NEAR(res.command.thrust_mps2, o.gravity_mps2, 1e-12);
    EXPECT_NEAR(res.command.yaw_rate_cmd_radps, 0.0, 1e-15);
    EXPECT_NEAR(res.cost_predicted, 0.0, 1e-20);
    EXPECT_NEAR(res.cost_at_warm_start, 0.0, 1e-20);
    ASSERT_EQ(res.predicted_states.size(), static_cast<std::size_t>(o.horizon_steps + 1));
    ASSERT_EQ(res.predicted_inputs.size(), static_cast<std::size_t>(o.horizon_steps));
    for (const StateVector& x : res.predicted_states) EXPECT_LT((x - at(p, 0.3)).norm(), 1e-12);
    EXPECT_GE(res.solve_time_ns, 0);
  }
}

TEST(Nmpc, TerminalWeightIsTheRiccatiCostToGo) {
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const auto& P = mpc.translational_terminal_weight();
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  using Eig6 = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>;
  EXPECT_GT(Eig6(P).eigenvalues().minCoeff(), 0.0);
  // A position error costs more than its stage weight integrated over one step.
  EXPECT_GT(P(2, 2), o.position_weight.z() * o.prediction_step_s);
}

TEST(Nmpc, OneMetreStepSettlesWithoutBoundViolations) {
  // GIVEN hover at the origin and a 1 m step in x WHEN the loop runs on the nominal model
  // THEN it settles within 3 s, overshoots < 20 % and never leaves the input bounds.
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const auto ref = hold(mpc, Eigen::Vector3d(1.0, 0.0, 1.0));
  const LoopRun run = closed_loop(mpc, at(Eigen::Vector3d(0.0, 0.0, 1.0)), ref, 6.0);
  EXPECT_TRUE(run.bounds_ok);
  double max_x = 0.0;
  for (const StateVector& x : run.states) max_x = std::max(max_x, x[0]);
  EXPECT_LT(max_x, 1.2);
  EXPECT_GT(max_x, 0.99);
  const int settle_index = static_cast<int>(std::lround(3.0 / o.control_period_s));
  for (std::size_t i = static_cast<std::size_t>(settle_index); i < run.states.size(); ++i) {
    const StateVector& x = run.states[i];
    ASSERT_LT(std::abs(x[0] - 1.0), 0.05) << "t = " << i * o.control_period_s;
    ASSERT_LT(std::abs(x[1]), 1e-9);
    ASSERT_LT(std::abs(x[2] - 1.0), 0.01);  // the tilt costs a little lift
  }
  EXPECT_LT(std::abs(run.states.back()[0] - 1.0), 1e-3);
  for (const NmpcResult& r : run.results) EXPECT_EQ(r.status, NmpcStatus::kConverged);
  // The first command pitches towards +x.
  EXPECT_GT(run.results.front().command.pitch_cmd_rad, 0.05);
}

TEST(Nmpc, HugeStepRespectsBoundsAndSaturates) {
  // GIVEN a 50 m step in x, 30 m in y and 10 m in z THEN inputs saturate but stay in bounds.
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const auto ref = hold(mpc, Eigen::Vector3d(50.0, 30.0, 11.0));
  const LoopRun run = closed_loop(mpc, at(Eigen::Vector3d(0.0, 0.0, 1.0)), ref, 4.0);
  EXPECT_TRUE(run.bounds_ok);
  int saturated_steps = 0;
  for (const NmpcResult& r : run.results) {
    EXPECT_NE(r.status, NmpcStatus::kInfeasibleClipped);
    EXPECT_NE(r.status, NmpcStatus::kInvalidInput);
    if (r.active_bounds > 0) ++saturated_steps;
  }
  EXPECT_GT(saturated_steps, 50);
  const NmpcResult& first = run.results.front();
  EXPECT_NEAR(first.command.thrust_mps2, o.thrust_max_mps2, 1e-9);
  // It moves towards the target.
  EXPECT_GT(run.states.back()[0], 5.0);
  EXPECT_GT(run.states.back()[1], 3.0);
}

TEST(Nmpc, ConstantExternalForceIsCompensated) {
  // GIVEN a constant external acceleration known to the controller (as from the observer)
  // WHEN hovering THEN the position holds and the steady tilt is atan(F / g).
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const Eigen::Vector3d p(0.0, 0.0, 1.0);
  const auto ref = hold(mpc, p);
  const Eigen::Vector3d f(1.2, 0.0, 0.0);
  const LoopRun run = closed_loop(mpc, at(p), ref, 6.0, f, f);
  EXPECT_TRUE(run.bounds_ok);
  const StateVector& x = run.states.back();
  EXPECT_LT((x.head<3>() - p).norm(), 1e-3);
  const double tilt = std::atan(f.x() / o.gravity_mps2);
  EXPECT_NEAR(x[StateIndex::kPitch], -tilt, 1e-4);
  EXPECT_NEAR(run.results.back().command.pitch_cmd_rad, -tilt / o.pitch_gain, 1e-4);
  EXPECT_NEAR(run.results.back().command.thrust_mps2, std::hypot(o.gravity_mps2, f.x()), 1e-3);

  // And along y and z: roll = +atan(Fy / g) (positive roll tilts to -y), thrust g - Fz.
  NonlinearMpc mpc_y(o);
  const Eigen::Vector3d fy(0.0, 0.8, 0.5);
  const LoopRun run_y = closed_loop(mpc_y, at(p), ref, 6.0, fy, fy);
  const StateVector& xy = run_y.states.back();
  EXPECT_LT((xy.head<3>() - p).norm(), 1e-3);
  EXPECT_NEAR(xy[StateIndex::kRoll], std::atan(fy.y() / (o.gravity_mps2 - fy.z())), 1e-4);

  // An unknown force (not given to the controller) leaves an offset: the observer is needed.
  NonlinearMpc mpc_unknown(o);
  const LoopRun run_u = closed_loop(mpc_unknown, at(p), ref, 6.0, f, Eigen::Vector3d::Zero());
  EXPECT_GT(std::abs(run_u.states.back()[0] - p.x()), 0.02);
}

TEST(Nmpc, WarmStartLowersTheLinearisationCostAndIterations) {
  // GIVEN a step transient WHEN each solve starts from the shifted previous solution (warm)
  // instead of the feed-forward inputs (cold) THEN the linearisation point is better and the
  // closed loop needs no more QP iterations.
  const NmpcOptions o;
  const auto ref_target = Eigen::Vector3d(3.0, -2.0, 2.0);
  NonlinearMpc warm(o), cold(o);
  const auto ref = hold(warm, ref_target);
  const LoopRun run_w = closed_loop(warm, at(Eigen::Vector3d(0, 0, 1)), ref, 3.0);
  const LoopRun run_c = closed_loop(cold, at(Eigen::Vector3d(0, 0, 1)), ref, 3.0,
                                    Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), true);
  EXPECT_LE(run_w.qp_iterations, run_c.qp_iterations);
  EXPECT_LT(run_w.true_cost_sum, run_c.true_cost_sum * 1.0001);
  // At the same state mid-transient, the warm linearisation is much closer to the optimum.
  NonlinearMpc probe(o);
  const StateVector x_mid = run_w.states[25];
  for (int i = 0; i < 25; ++i) probe.solve(run_w.states[i], ref, Eigen::Vector3d::Zero());
  const NmpcResult warm_res = probe.solve(x_mid, ref, Eigen::Vector3d::Zero());
  const std::vector<InputVector> warm_inputs(warm_res.predicted_inputs.begin(),
                                             warm_res.predicted_inputs.end());
  probe.reset();
  const NmpcResult cold_res = probe.solve(x_mid, ref, Eigen::Vector3d::Zero());
  EXPECT_LT(warm_res.cost_at_warm_start, 0.5 * cold_res.cost_at_warm_start);
  const double true_warm = probe.evaluate_cost(x_mid, warm_inputs, ref, Eigen::Vector3d::Zero());
  const double true_cold =
      probe.evaluate_cost(x_mid, cold_res.predicted_inputs, ref, Eigen::Vector3d::Zero());
  EXPECT_LE(true_warm, true_cold * 1.001);
}

TEST(Nmpc, TracksAMovingReference) {
  // GIVEN a circle of radius 1 m at 1 m/s with its feed-forward THEN the error stays small.
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const double R = 1.0, w = 1.0;
  std::vector<ReferencePoint> ref(static_cast<std::size_t>(o.horizon_steps + 1));
  auto point = [&](double t) {
    ReferencePoint r;
    r.p_w_m = Eigen::Vector3d(R * std::cos(w * t), R * std::sin(w * t), 1.0);
    r.v_w_mps = Eigen::Vector3d(-R * w * std::sin(w * t), R * w * std::cos(w * t), 0.0);
    r.a_w_mps2 = Eigen::Vector3d(-R * w * w * std::cos(w * t), -R * w * w * std::sin(w * t), 0.0);
    return r;
  };
  StateVector x = at(Eigen::Vector3d(R, 0.0, 1.0));
  x.segment<3>(StateIndex::kVelocity) = point(0.0).v_w_mps;
  double max_err = 0.0;
  for (int i = 0; i < 500; ++i) {
    const double t = i * o.control_period_s;
    for (int k = 0; k <= o.horizon_steps; ++k) ref[k] = point(t + k * o.prediction_step_s);
    const NmpcResult res = mpc.solve(x, ref, Eigen::Vector3d::Zero());
    ASSERT_EQ(res.status, NmpcStatus::kConverged);
    if (t > 3.0) max_err = std::max(max_err, (x.head<3>() - ref[0].p_w_m).norm());
    x = plant_step(o, x, res.command, Eigen::Vector3d::Zero());
  }
  EXPECT_LT(max_err, 0.05);
}

TEST(Nmpc, YawLoopIsProportionalAndLimited) {
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  ReferencePoint r;
  r.yaw_rad = 0.2;
  EXPECT_NEAR(mpc.yaw_rate_command(0.0, r), o.yaw_gain_per_s * 0.2, 1e-12);
  r.yaw_rad = 3.0;
  EXPECT_NEAR(mpc.yaw_rate_command(0.0, r), o.yaw_rate_limit_radps, 1e-12);
  // The error is wrapped: from 3.0 to -3.0 is +0.28 rad, not -6 rad.
  r.yaw_rad = -3.0;
  EXPECT_NEAR(mpc.yaw_rate_command(3.0, r), o.yaw_gain_per_s * (2.0 * M_PI - 6.0), 1e-12);
  // Closed loop: the predicted yaw follows the held rate.
  const auto ref = hold(mpc, Eigen::Vector3d(0, 0, 1), 0.5);
  const NmpcResult res = mpc.solve(at(Eigen::Vector3d(0, 0, 1)), ref, Eigen::Vector3d::Zero());
  const double rate = res.command.yaw_rate_cmd_radps;
  EXPECT_NEAR(rate, o.yaw_gain_per_s * 0.5, 1e-12);
  for (int k = 0; k <= o.horizon_steps; ++k) {
    EXPECT_NEAR(res.predicted_states[k][StateIndex::kYaw], rate * k * o.prediction_step_s, 1e-12);
  }
}

TEST(Nmpc, IsDeterministic) {
  const NmpcOptions o;
  NonlinearMpc a(o), b(o);
  const auto ref = hold(a, Eigen::Vector3d(2.0, 1.0, 3.0), 1.0);
  const LoopRun ra = closed_loop(a, at(Eigen::Vector3d(0, 0, 1)), ref, 2.0,
                                 Eigen::Vector3d(0.3, 0, 0), Eigen::Vector3d(0.2, 0, 0));
  const LoopRun rb = closed_loop(b, at(Eigen::Vector3d(0, 0, 1)), ref, 2.0,
                                 Eigen::Vector3d(0.3, 0, 0), Eigen::Vector3d(0.2, 0, 0));
  ASSERT_EQ(ra.states.size(), rb.states.size());
  for (std::size_t i = 0; i < ra.states.size(); ++i) EXPECT_EQ(ra.states[i], rb.states[i]);
  for (std::size_t i = 0; i < ra.results.size(); ++i) {
    EXPECT_EQ(ra.results[i].command.pitch_cmd_rad, rb.results[i].command.pitch_cmd_rad);
    EXPECT_EQ(ra.results[i].cost_predicted, rb.results[i].cost_predicted);
  }
}

TEST(Nmpc, BadInputGivesTheLastCommandAndAMessage) {
  const NmpcOptions o;
  NonlinearMpc mpc(o);
  const auto ref = hold(mpc, Eigen::Vector3d(1.0, 0.0, 1.0));
  const NmpcResult good = mpc.solve(at(Eigen::Vector3d(0, 0, 1)), ref, Eigen::Vector3d::Zero());
  ASSERT_EQ(good.status, NmpcStatus::kConverged);
  StateVector bad = at(Eigen::Vector3d(0, 0, 1));
  bad[4] = std::nan("");
  const NmpcResult r1 = mpc.solve(bad, ref, Eigen::Vector3d::Zero());
  EXPECT_EQ(r1.status, NmpcStatus::kInvalidInput);
  EXPECT_EQ(r1.message, "non-finite state");
  EXPECT_EQ(r1.command.pitch_cmd_rad, good.command.pitch_cmd_rad);
  EXPECT_TRUE(r1.predicted_states.empty());
  const std::vector<ReferencePoint> short_ref(3);
  const NmpcResult r2 = mpc.solve(at(Eigen::Vector3d(0, 0, 1)), short_ref, Eigen::Vector3d::Zero());
  EXPECT_EQ(r2.status, NmpcStatus::kInvalidInput);
  EXPECT_NE(r2.message.find("horizon_steps + 1"), std::string_view::npos);
  auto nan_ref = ref;
  nan_ref[7].a_w_mps2.x() = INFINITY;
  EXPECT_EQ(mpc.solve(at(Eigen::Vector3d(0, 0, 1)), nan_ref, Eigen::Vector3d::Zero()).status,
            NmpcStatus::kInvalidInput);
  EXPECT_EQ(mpc.solve(at(Eigen::Vector3d(0, 0, 1)), ref, Eigen::Vector3d(NAN, 0, 0)).status,
            NmpcStatus::kInvalidInput);
  // A fresh controller with bad input commands hover.
  NonlinearMpc fresh(o);
  EXPECT_EQ(fresh.solve(bad, ref, Eigen::Vector3d::Zero()).command.thrust_mps2, o.gravity_mps2);
  EXPECT_EQ(to_string(NmpcStatus::kInfeasibleClipped), "infeasible_clipped");
}

TEST(Nmpc, OtherHorizonsWork) {
  NmpcOptions o;
  o.horizon_steps = 5;
  NonlinearMpc mpc(o);
  const auto ref = hold(mpc, Eigen::Vector3d(1.0, 0.0, 1.0));
  const LoopRun run = closed_loop(mpc, at(Eigen::Vector3d(0, 0, 1)), ref, 8.0);
  EXPECT_TRUE(run.bounds_ok);
  EXPECT_LT(std::abs(run.states.back()[0] - 1.0), 0.01);
}

}  // namespace
}  // namespace kestrel::control
