// Minimum-snap trajectories: exact waypoints, continuity, optimality, time allocation, yaw,
// feasibility, and the paper's aggressive trajectory.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <set>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "missions/trajectory/feasibility.h"
#include "missions/trajectory/min_derivative.h"
#include "missions/trajectory/planner.h"
#include "missions/trajectory/polynomial.h"

namespace kestrel::missions {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

std::vector<Waypoint> zigzag_waypoints() {
  std::vector<Waypoint> w(5);
  w[0].p_w_m = {0.0, 0.0, 1.0};
  w[1].p_w_m = {2.0, 1.0, 1.5};
  w[2].p_w_m = {4.0, -1.0, 1.2};
  w[3].p_w_m = {5.0, 2.0, 2.0};
  w[4].p_w_m = {1.0, 3.0, 1.0};
  return w;
}

PlannerOptions gentle_options() {
  PlannerOptions o;
  o.limits.max_speed_mps = 1.0;
  o.limits.max_accel_mps2 = 1.0;
  o.limits.max_yaw_rate_radps = 1.0;
  return o;
}

TEST(PolynomialTest, EvaluateMatchesBasisRowAndCostMatchesQuadrature) {
  Eigen::VectorXd c(10);
  c << 0.3, -1.0, 0.5, 0.2, -0.1, 0.05, 0.01, -0.002, 0.0003, -0.00002;
  const Polynomial p(c);
  for (int d = 0; d <= 5; ++d) {
    for (double t : {0.0, 0.7, 2.3}) {
      EXPECT_NEAR(p.evaluate(t, d), derivative_basis_row(10, d, t).dot(c), 1e-12);
    }
  }
  // Simpson quadrature of the squared snap over [0, 2.5].
  const double duration = 2.5;
  const int n = 2000;
  double integral = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double t = duration * k / n;
    const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    integral += w * std::pow(p.evaluate(t, 4), 2);
  }
  integral *= duration / n / 3.0;
  EXPECT_NEAR(p.derivative_cost(4, duration), integral, 1e-9 * std::abs(integral));
}

TEST(PlannerTest, PassesWaypointsExactlyAndStartsAndEndsAtRest) {
  const auto waypoints = zigzag_waypoints();
  const PlanResult plan = plan_trajectory(waypoints, gentle_options());
  const Trajectory& traj = plan.trajectory;
  ASSERT_EQ(traj.segments().size(), waypoints.size() - 1);
  for (size_t i = 0; i < traj.segments().size(); ++i) {
    const TrajectorySample start = traj.sample(traj.segment_start_s(static_cast<int>(i)));
    EXPECT_LT((start.p_w_m - waypoints[i].p_w_m).norm(), 1e-9) << "waypoint " << i;
  }
  const TrajectorySample end = traj.sample(traj.duration_s());
  EXPECT_LT((end.p_w_m - waypoints.back().p_w_m).norm(), 1e-9);
  const TrajectorySample begin = traj.sample(0.0);
  for (const auto* s : {&begin, &end}) {
    EXPECT_LT(s->v_w_mps.norm(), 1e-9);
    EXPECT_LT(s->a_w_mps2.norm(), 1e-9);
    EXPECT_LT(s->j_w_mps3.norm(), 1e-9);
    EXPECT_LT(s->s_w_mps4.norm(), 1e-9);
    EXPECT_NEAR(s->yaw_rate_radps, 0.0, 1e-9);
  }
}

TEST(PlannerTest, DerivativesUpToSnapAreContinuousAtInteriorWaypoints) {
  const PlanResult plan = plan_trajectory(zigzag_waypoints(), gentle_options());
  const Trajectory& traj = plan.trajectory;
  const auto& segs = traj.segments();
  for (size_t i = 1; i < segs.size(); ++i) {
    const double t_v = traj.segment_start_s(static_cast<int>(i));
    for (int axis = 0; axis < 3; ++axis) {
      for (int d = 0; d <= 4; ++d) {
        const double left = segs[i - 1].position[axis].evaluate(segs[i - 1].duration_s, d);
        const double right = segs[i].position[axis].evaluate(0.0, d);
        EXPECT_NEAR(left, right, 1e-7 * (1.0 + std::abs(left)))
            << "vertex " << i << " axis " << axis << " derivative " << d;
      }
    }
    // Numeric check through the sampler: one-sided values just before/after the vertex agree, and
    // a central difference of the snap-level sample is finite (no jump of order 1/h).
    const double h = 1e-6;
    const TrajectorySample before = traj.sample(t_v - h);
    const TrajectorySample after = traj.sample(t_v + h);
    EXPECT_LT((before.p_w_m - after.p_w_m).norm(), 1e-5);
    EXPECT_LT((before.v_w_mps - after.v_w_mps).norm(), 1e-5);
    EXPECT_LT((before.a_w_mps2 - after.a_w_mps2).norm(), 1e-5);
    EXPECT_LT((before.j_w_mps3 - after.j_w_mps3).norm(), 1e-4);
    EXPECT_LT((before.s_w_mps4 - after.s_w_mps4).norm(), 1e-3);
    // Finite differences of a lower derivative reproduce the next one across the vertex.
    const TrajectorySample at = traj.sample(t_v);
    const Eigen::Vector3d snap_fd = (after.j_w_mps3 - before.j_w_mps3) / (2.0 * h);
    EXPECT_LT((snap_fd - at.s_w_mps4).norm(), 1e-3 * (1.0 + at.s_w_mps4.norm()));
  }
}

// The solved coefficients satisfy the constraints, and every perturbation in the null space of the
// constraints (seeded) raises the cost: the closed form is the constrained minimum.
TEST(MinDerivativeTest, CostIsMinimalAmongCoefficientsSatisfyingTheConstraints) {
  const std::vector<double> times{1.3, 0.9, 1.7, 1.1};
  const std::vector<double> positions{0.0, 1.0, -0.5, 2.0, 1.5};
  const int m = static_cast<int>(times.size());
  const int n = 10;
  const int k = 5;
  MinDerivativeProblem problem;
  problem.segment_durations_s = times;
  problem.fixed.setConstant(m + 1, k, false);
  problem.values.setZero((m + 1) * k, 1);
  for (int v = 0; v <= m; ++v) {
    problem.fixed(v, 0) = true;
    problem.values(v * k, 0) = positions[v];
  }
  for (int j = 1; j < k; ++j) problem.fixed(0, j) = problem.fixed(m, j) = true;
  const MinDerivativeSolution sol = solve_min_derivative(problem);

  Eigen::VectorXd c(m * n);
  for (int i = 0; i < m; ++i) c.segment(i * n, n) = sol.segments[0][i].coefficients();

  // Equality constraints A c = b in physical coefficients.
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  auto add = [&](int seg, int d, double t, double value, int seg2 = -1, double t2 = 0.0) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(m * n);
    row.segment(seg * n, n) = derivative_basis_row(n, d, t);
    if (seg2 >= 0) row.segment(seg2 * n, n) -= derivative_basis_row(n, d, t2);
    rows.push_back(row);
    rhs.push_back(value);
  };
  for (int d = 0; d < k; ++d) {
    add(0, d, 0.0, d == 0 ? positions[0] : 0.0);
    add(m - 1, d, times[m - 1], d == 0 ? positions[m] : 0.0);
  }
  for (int v = 1; v < m; ++v) {
    add(v - 1, 0, times[v - 1], positions[v]);
    add(v, 0, 0.0, positions[v]);
    for (int d = 1; d < k; ++d) add(v - 1, d, times[v - 1], 0.0, v, 0.0);
  }
  Eigen::MatrixXd a(rows.size(), m * n);
  Eigen::VectorXd b(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    a.row(r) = rows[r];
    b(r) = rhs[r];
  }
  EXPECT_LT((a * c - b).cwiseAbs().maxCoeff(), 1e-8);

  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(m * n, m * n);
  for (int i = 0; i < m; ++i) q.block(i * n, i * n, n, n) = derivative_cost_hessian(n, 4, times[i]);
  auto cost = [&](const Eigen::VectorXd& x) { return x.dot(q * x); };
  const double j0 = cost(c);
  EXPECT_NEAR(j0, sol.cost(0), 1e-7 * j0);

  const Eigen::MatrixXd null_space = a.fullPivLu().kernel();
  ASSERT_EQ(null_space.cols(), m * n - static_cast<int>(rows.size()));
  // First-order optimality: the gradient has no component along the null space.
  const Eigen::VectorXd grad_null = null_space.transpose() * (2.0 * q * c);
  EXPECT_LT(grad_null.norm(), 1e-6 * (1.0 + j0));

  std::mt19937 rng(20130605);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd z(null_space.cols());
    for (int i = 0; i < z.size(); ++i) z(i) = normal(rng);
    for (double scale : {1e-3, 1e-1, 1.0}) {
      Eigen::VectorXd dir = null_space * z;
      dir *= scale * c.norm() / dir.norm();
      const Eigen::VectorXd perturbed = c + dir;
      EXPECT_LT((a * perturbed - b).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + scale * c.norm()));
      EXPECT_GT(cost(perturbed), j0) << "trial " << trial << " scale " << scale;
    }
  }
}

// dJ/dT_i by the envelope theorem against central differences of the re-solved cost.
TEST(MinDerivativeTest, CostGradientWithRespectToDurationsMatchesNumericDifferentiation) {
  for (int degree : {9, 5}) {
    const int k = (degree + 1) / 2;
    const std::vector<double> times{1.3, 0.9, 1.7, 1.1};
    const int m = static_cast<int>(times.size());
    MinDerivativeProblem problem;
    problem.degree = degree;
    problem.minimised_derivative = degree == 9 ? 4 : 3;
    problem.segment_durations_s = times;
    problem.fixed.setConstant(m + 1, k, false);
    problem.values.setZero((m + 1) * k, 2);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (int v = 0; v <= m; ++v) {
      problem.fixed(v, 0) = true;
      problem.values(v * k, 0) = u(rng);
      problem.values(v * k, 1) = u(rng);
    }
    for (int j = 1; j < k; ++j) problem.fixed(0, j) = problem.fixed(m, j) = true;
    problem.fixed(2, 1) = true;  // a fixed velocity at an interior vertex
    problem.values(2 * k + 1, 0) = 0.4;
    std::vector<double> gradient;
    min_derivative_cost(problem, &gradient);
    ASSERT_EQ(gradient.size(), times.size());
    for (int i = 0; i < m; ++i) {
      const double h = 1e-6;
      MinDerivativeProblem plus = problem, minus = problem;
      plus.segment_durations_s[i] += h;
      minus.segment_durations_s[i] -= h;
      const double numeric = (min_derivative_cost(plus) - min_derivative_cost(minus)) / (2.0 * h);
      EXPECT_NEAR(gradient[i], numeric, 1e-5 * (1.0 + std::abs(numeric)))
          << "degree " << degree << " segment " << i;
    }
  }
}

TEST(PlannerTest, TimeAllocationRespectsLimitsAndReachesOne) {
  for (double v_max : {0.5, 1.0, 2.5}) {
    for (double a_max : {0.5, 2.0, 5.0}) {
      PlannerOptions o = gentle_options();
      o.limits.max_speed_mps = v_max;
      o.limits.max_accel_mps2 = a_max;
      o.yaw_mode = YawMode::kFaceTravel;
      const PlanResult plan = plan_trajectory(zigzag_waypoints(), o);
      EXPECT_TRUE(plan.within_limits);
      const double v = plan.trajectory.max_speed_mps(1e-3);
      const double a = plan.trajectory.max_accel_mps2(1e-3);
      const double yr = plan.trajectory.max_yaw_rate_radps(1e-3);
      EXPECT_LE(v, v_max * 1.003) << v_max << " " << a_max;
      EXPECT_LE(a, a_max * 1.003) << v_max << " " << a_max;
      EXPECT_LE(yr, o.limits.max_yaw_rate_radps * 1.003);
      // Tight: at least one limit is (nearly) reached.
      const double ratio = std::max({v / v_max, a / a_max, yr / o.limits.max_yaw_rate_radps});
      EXPECT_GT(ratio, 0.99);
    }
  }
}

TEST(PlannerTest, FixedVelocityAtAWaypointIsMet) {
  auto w = zigzag_waypoints();
  w[2].v_w_mps = Eigen::Vector3d(0.3, 0.2, 0.0);
  const PlanResult plan = plan_trajectory(w, gentle_options());
  EXPECT_TRUE(plan.within_limits);
  const auto& traj = plan.trajectory;
  const TrajectorySample s = traj.sample(traj.segment_start_s(2));
  EXPECT_LT((s.v_w_mps - *w[2].v_w_mps).norm(), 1e-9);
  EXPECT_LE(traj.max_speed_mps(1e-3), 1.003);
}

TEST(PlannerTest, TimeRefinementLowersTheCostAtTheSameTotalTime) {
  PlannerOptions o = gentle_options();
  o.refine_times = true;
  const PlanResult plan = plan_trajectory(zigzag_waypoints(), o);
  EXPECT_LT(plan.refined_snap_cost, plan.initial_snap_cost);
  EXPECT_TRUE(plan.within_limits);
  std::printf("snap cost before/after time refinement (same total time): %.4g / %.4g\n",
              plan.initial_snap_cost, plan.refined_snap_cost);
}

TEST(PlannerTest, HoldsAreStationaryAndYawIsHeldOrGiven) {
  auto w = zigzag_waypoints();
  w[2].hold_s = 3.0;
  w[2].yaw_rad = 90.0 * kDegToRad;
  const PlanResult plan = plan_trajectory(w, gentle_options());
  const auto& traj = plan.trajectory;
  int holds = 0;
  for (size_t i = 0; i < traj.segments().size(); ++i) {
    const auto& seg = traj.segments()[i];
    if (!seg.is_hold) continue;
    ++holds;
    EXPECT_EQ(seg.end_waypoint, 2);
    EXPECT_DOUBLE_EQ(seg.duration_s, 3.0);
    const double t0 = traj.segment_start_s(static_cast<int>(i));
    for (double f : {0.0, 0.5, 1.0}) {
      const TrajectorySample s = traj.sample(t0 + f * seg.duration_s);
      EXPECT_LT((s.p_w_m - w[2].p_w_m).norm(), 1e-9);
      EXPECT_LT(s.v_w_mps.norm(), 1e-9);
      EXPECT_NEAR(s.yaw_rad, 90.0 * kDegToRad, 1e-9);
    }
  }
  EXPECT_EQ(holds, 1);
  // kGiven: waypoints without yaw keep the previous yaw (0 before the given one, 90 deg after).
  EXPECT_NEAR(traj.sample(traj.segment_start_s(1)).yaw_rad, 0.0, 1e-9);
  EXPECT_NEAR(traj.sample(traj.duration_s()).yaw_rad, 90.0 * kDegToRad, 1e-9);
}

TEST(PlannerTest, FaceTravelYawFollowsTheDirectionOfStraightSegments) {
  std::vector<Waypoint> w(3);
  w[0].p_w_m = {0.0, 0.0, 1.0};
  w[1].p_w_m = {0.0, 4.0, 1.0};  // north: +90 deg
  w[1].hold_s = 1.0;
  w[2].p_w_m = {-4.0, 4.0, 1.0};  // west: 180 deg
  PlannerOptions o = gentle_options();
  o.yaw_mode = YawMode::kFaceTravel;
  const PlanResult plan = plan_trajectory(w, o);
  const auto& traj = plan.trajectory;
  EXPECT_NEAR(traj.sample(0.0).yaw_rad, 90.0 * kDegToRad, 1e-9);
  EXPECT_NEAR(traj.sample(traj.segment_start_s(0) + 0.5 * traj.segments()[0].duration_s).yaw_rad,
              90.0 * kDegToRad, 1e-9);
  EXPECT_NEAR(std::abs(traj.sample(traj.duration_s()).yaw_rad), std::numbers::pi, 1e-9);
}

TEST(PlannerTest, YawIsUnwrappedAndTurnsTheShortWay) {
  std::vector<Waypoint> w(3);
  w[0].p_w_m = {0.0, 0.0, 1.0};
  w[0].yaw_rad = 170.0 * kDegToRad;
  w[1].p_w_m = {1.0, 0.0, 1.0};
  w[1].yaw_rad = -170.0 * kDegToRad;  // 20 deg further, across +-180
  w[2].p_w_m = {2.0, 0.0, 1.0};
  w[2].yaw_rad = 175.0 * kDegToRad;
  const PlanResult plan = plan_trajectory(w, gentle_options());
  const auto samples = plan.trajectory.sample_uniform(0.01);
  double min_u = 1e9, max_u = -1e9;
  for (const auto& s : samples) {
    min_u = std::min(min_u, s.yaw_unwrapped_rad);
    max_u = std::max(max_u, s.yaw_unwrapped_rad);
    EXPECT_GE(s.yaw_rad, -std::numbers::pi);
    EXPECT_LT(s.yaw_rad, std::numbers::pi);
  }
  EXPECT_NEAR(plan.trajectory.sample(plan.trajectory.segment_start_s(1)).yaw_unwrapped_rad,
              190.0 * kDegToRad, 1e-9);
  EXPECT_LT(max_u - min_u, 25.0 * kDegToRad);  // never the long way (340 deg)
}

TEST(PlannerTest, RejectsInvalidInputWithAClearMessage) {
  auto w = zigzag_waypoints();
  w[3].p_w_m.y() = std::nan("");
  try {
    plan_trajectory(w, gentle_options());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("waypoint 3"), std::string::npos) << e.what();
  }
  w = zigzag_waypoints();
  w[0].v_w_mps = Eigen::Vector3d::UnitX();
  EXPECT_THROW(plan_trajectory(w, gentle_options()), std::invalid_argument);
  PlannerOptions bad = gentle_options();
  bad.limits.max_speed_mps = -1.0;
  EXPECT_THROW(plan_trajectory(zigzag_waypoints(), bad), std::invalid_argument);
  EXPECT_THROW(plan_trajectory({}, gentle_options()), std::invalid_argument);
}

TEST(FeasibilityTest, FlagsTheInfeasibleSegmentOnly) {
  // Segment 0 gentle (1 m/s^2), segment 1 planned with 12 m/s^2 by a separate piece (hold between).
  std::vector<Waypoint> w(3);
  w[0].p_w_m = {0.0, 0.0, 1.0};
  w[1].p_w_m = {3.0, 0.0, 1.0};
  w[1].hold_s = 1.0;
  w[2].p_w_m = {3.0, 6.0, 1.0};
  PlannerOptions gentle = gentle_options();
  PlannerOptions hard = gentle_options();
  hard.limits.max_speed_mps = 6.0;
  hard.limits.max_accel_mps2 = 12.0;
  const auto a = plan_trajectory({w[0], w[1]}, gentle).trajectory;
  const auto b = plan_trajectory({w[1], w[2]}, hard).trajectory;
  std::vector<TrajectorySegment> segs = a.segments();
  for (auto s : b.segments()) {
    s.end_waypoint += 1;
    segs.push_back(s);
  }
  const Trajectory joined(segs);
  VehicleLimits limits;
  limits.max_speed_mps = 8.0;
  limits.max_accel_mps2 = 15.0;
  limits.min_height_m = 0.3;
  limits.max_height_m = 10.0;
  const auto violations = check_feasibility(joined, limits);
  ASSERT_FALSE(violations.empty());
  bool tilt = false;
  for (const auto& v : violations) {
    std::printf("  %s\n", v.describe().c_str());
    EXPECT_EQ(v.end_waypoint, 2) << v.describe();
    EXPECT_GE(v.t_start_s, joined.segment_start_s(static_cast<int>(segs.size()) - 1) - 1e-9);
    EXPECT_LE(v.t_start_s, v.t_worst_s);
    EXPECT_LE(v.t_worst_s, v.t_end_s);
    if (v.kind == ViolationKind::kTilt) {
      tilt = true;
      EXPECT_GT(v.worst_value, limits.max_tilt_rad);
      const TrajectorySample at = joined.sample(v.t_worst_s);
      EXPECT_NEAR(v.worst_value,
                  std::atan2(at.a_w_mps2.head<2>().norm(), kGravity_mps2 + at.a_w_mps2.z()), 1e-9);
    }
  }
  EXPECT_TRUE(tilt);
  // The gentle part alone is feasible.
  EXPECT_TRUE(check_feasibility(a, limits).empty());
}

TEST(FeasibilityTest, ReportsEveryKindWithTimeAndValue) {
  std::vector<Waypoint> w(2);
  w[0].p_w_m = {0.0, 0.0, 0.5};
  w[1].p_w_m = {0.0, 0.0, 8.0};  // vertical: thrust high then low, height above 3 m
  w[1].yaw_rad = 3.0;
  PlannerOptions o;
  o.limits.max_speed_mps = 8.0;
  o.limits.max_accel_mps2 = 14.0;
  o.limits.max_yaw_rate_radps = 3.0;
  const auto traj = plan_trajectory(w, o).trajectory;
  VehicleLimits limits;
  limits.max_speed_mps = 2.0;
  limits.max_accel_mps2 = 5.0;
  limits.max_height_m = 3.0;
  const auto violations = check_feasibility(traj, limits);
  std::set<ViolationKind> kinds;
  for (const auto& v : violations) {
    kinds.insert(v.kind);
    std::printf("  %s\n", v.describe().c_str());
  }
  for (ViolationKind k : {ViolationKind::kSpeed, ViolationKind::kAcceleration,
                          ViolationKind::kThrustLow, ViolationKind::kThrustHigh,
                          ViolationKind::kYawRate, ViolationKind::kHeightHigh}) {
    EXPECT_EQ(kinds.count(k), 1u) << to_string(k);
  }
}

}  // namespace
}  // namespace kestrel::missions
