// The NMPC prediction model: hand-derived Jacobians against numeric differentiation, the RK4
// sensitivities, the feed-forward inversion, hover equilibrium.
#include "daemon/control/nmpc_model.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "common/math/numeric_jacobian.h"
#include "daemon/control/thrust_direction.h"

namespace kestrel::control {
namespace {

using math::check_jacobian;
using math::numeric_jacobian;

constexpr double kJacobianTolerance = 1e-7;

ModelParams test_params() {
  ModelParams p;
  p.external_accel_w_mps2 = Eigen::Vector3d(0.4, -0.3, 0.2);
  p.yaw_rate_radps = 0.7;
  p.drag_per_thrust_xy = Eigen::Vector2d(0.01, 0.02);
  return p;
}

// Seeded random states around flight conditions.
struct Sample {
  StateVector x;
  InputVector u;
};
Sample random_sample(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-5.0, 5.0), vel(-3.0, 3.0), ang(-0.6, 0.6),
      yaw(-3.1, 3.1), thrust(5.0, 20.0);
  Sample s;
  s.x << pos(rng), pos(rng), pos(rng), vel(rng), vel(rng), vel(rng), ang(rng), ang(rng), yaw(rng);
  s.u << ang(rng), ang(rng), thrust(rng);
  return s;
}

TEST(ThrustDirection, IsUnitAndPartialsMatchNumeric) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ang(-1.5, 1.5), yaw(-3.1, 3.1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d a(ang(rng), ang(rng), yaw(rng));
    const ThrustDirection t = thrust_direction(a[0], a[1], a[2]);
    EXPECT_NEAR(t.z_w.norm(), 1.0, 1e-12);
    const auto J = numeric_jacobian(
        [](const Eigen::Vector3d& v) { return thrust_direction(v[0], v[1], v[2]).z_w; }, a);
    Eigen::Matrix3d analytic;
    analytic << t.dz_droll, t.dz_dpitch, t.dz_dyaw;
    {
      const math::JacobianCheck c = check_jacobian(analytic, J, kJacobianTolerance);
      EXPECT_TRUE(c.ok) << c.message;
    }
  }
}

TEST(ThrustDirection, SignConventions) {
  // GIVEN a positive pitch at yaw 0 THEN thrust tilts to +x; a positive roll tilts it to -y.
  EXPECT_GT(thrust_direction(0.0, 0.2, 0.0).z_w.x(), 0.0);
  EXPECT_LT(thrust_direction(0.2, 0.0, 0.0).z_w.y(), 0.0);
  // At yaw 90 deg a positive pitch tilts to +y.
  EXPECT_GT(thrust_direction(0.0, 0.2, M_PI / 2).z_w.y(), 0.0);
}

TEST(NmpcModel, ContinuousJacobiansMatchNumeric) {
  std::mt19937 rng(1);
  const ModelParams p = test_params();
  for (int trial = 0; trial < 50; ++trial) {
    const Sample s = random_sample(rng);
    StateMatrix A;
    InputMatrix B;
    continuous_dynamics(s.x, s.u, p, &A, &B);
    const auto A_num =
        numeric_jacobian([&](const StateVector& x) { return continuous_dynamics(x, s.u, p); }, s.x);
    const auto B_num =
        numeric_jacobian([&](const InputVector& u) { return continuous_dynamics(s.x, u, p); }, s.u);
    {
      const math::JacobianCheck c = check_jacobian(A, A_num, kJacobianTolerance);
      EXPECT_TRUE(c.ok) << c.message;
    }
    {
      const math::JacobianCheck c = check_jacobian(B, B_num, kJacobianTolerance);
      EXPECT_TRUE(c.ok) << c.message;
    }
  }
}

TEST(NmpcModel, DiscreteSensitivitiesMatchNumeric) {
  std::mt19937 rng(2);
  const ModelParams p = test_params();
  constexpr double kDt_s = 0.1;
  for (int trial = 0; trial < 50; ++trial) {
    const Sample s = random_sample(rng);
    StateMatrix Phi;
    InputMatrix Gamma;
    const StateVector next = discrete_step(s.x, s.u, p, kDt_s, &Phi, &Gamma);
    EXPECT_TRUE(next.isApprox(discrete_step(s.x, s.u, p, kDt_s), 1e-15));
    const auto Phi_num = numeric_jacobian(
        [&](const StateVector& x) { return discrete_step(x, s.u, p, kDt_s); }, s.x);
    const auto Gamma_num = numeric_jacobian(
        [&](const InputVector& u) { return discrete_step(s.x, u, p, kDt_s); }, s.u);
    {
      const math::JacobianCheck c = check_jacobian(Phi, Phi_num, kJacobianTolerance);
      EXPECT_TRUE(c.ok) << c.message;
    }
    {
      const math::JacobianCheck c = check_jacobian(Gamma, Gamma_num, kJacobianTolerance);
      EXPECT_TRUE(c.ok) << c.message;
    }

    // The controlled-state variant is the top-left block.
    ControlledStateMatrix Phi8;
    ControlledInputMatrix Gamma8;
    const StateVector next8 = discrete_step_controlled(s.x, s.u, p, kDt_s, &Phi8, &Gamma8);
    EXPECT_EQ(next8, next);
    EXPECT_LT((Phi8 - Phi.topLeftCorner<8, 8>()).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((Gamma8 - Gamma.topRows<8>()).cwiseAbs().maxCoeff(), 1e-13);
    // Yaw is not influenced by the other states or the inputs.
    EXPECT_EQ(Phi.row(StateIndex::kYaw), StateMatrix::Identity().row(StateIndex::kYaw));
    EXPECT_TRUE(Gamma.row(StateIndex::kYaw).isZero(0.0));
  }
}

TEST(NmpcModel, Rk4IsAccurateAgainstFineIntegration) {
  // GIVEN one 0.1 s RK4 step WHEN compared with 1000 RK4 substeps THEN the error is small
  // (fourth order: ~1e-4 m/s at full thrust and tilt over 0.1 s).
  std::mt19937 rng(3);
  const ModelParams p = test_params();
  const Sample s = random_sample(rng);
  const StateVector coarse = discrete_step(s.x, s.u, p, 0.1);
  StateVector fine = s.x;
  for (int i = 0; i < 1000; ++i) fine = discrete_step(fine, s.u, p, 1e-4);
  EXPECT_LT((coarse - fine).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(NmpcModel, HoverIsAnEquilibrium) {
  ModelParams p;
  StateVector x = StateVector::Zero();
  x[StateIndex::kYaw] = 0.4;
  const InputVector u(0.0, 0.0, p.gravity_mps2);
  EXPECT_LT(continuous_dynamics(x, u, p).cwiseAbs().maxCoeff(), 1e-15);
  const FeedForward ff = feed_forward(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.4, p);
  EXPECT_NEAR(ff.u[InputIndex::kThrust], p.gravity_mps2, 1e-12);
  EXPECT_NEAR(ff.roll_rad, 0.0, 1e-15);
  EXPECT_NEAR(ff.pitch_rad, 0.0, 1e-15);
}

TEST(NmpcModel, FeedForwardReproducesTheAcceleration) {
  // GIVEN a reference acceleration, velocity, yaw and F_ext WHEN the model sits at the
  // feed-forward attitude with the feed-forward inputs THEN it accelerates as asked and the
  // attitude is steady.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> acc(-4.0, 4.0), vel(-3.0, 3.0), yaw(-3.1, 3.1);
  ModelParams p = test_params();
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d a(acc(rng), acc(rng), acc(rng));
    const Eigen::Vector3d v(vel(rng), vel(rng), vel(rng));
    const double psi = yaw(rng);
    p.external_accel_w_mps2 = Eigen::Vector3d(acc(rng), acc(rng), acc(rng)) * 0.3;
    const FeedForward ff = feed_forward(a, v, psi, p);
    StateVector x = StateVector::Zero();
    x.segment<3>(StateIndex::kVelocity) = v;
    x[StateIndex::kRoll] = ff.roll_rad;
    x[StateIndex::kPitch] = ff.pitch_rad;
    x[StateIndex::kYaw] = psi;
    const StateVector xdot = continuous_dynamics(x, ff.u, p);
    EXPECT_LT((xdot.segment<3>(StateIndex::kVelocity) - a).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_NEAR(xdot[StateIndex::kRoll], 0.0, 1e-12);
    EXPECT_NEAR(xdot[StateIndex::kPitch], 0.0, 1e-12);
  }
}

TEST(NmpcModel, FeedForwardOfFreeFallIsLevelAndZeroThrust) {
  ModelParams p;
  const FeedForward ff =
      feed_forward(Eigen::Vector3d(0, 0, -p.gravity_mps2), Eigen::Vector3d::Zero(), 0.0, p);
  EXPECT_EQ(ff.u, InputVector::Zero());
}

}  // namespace
}  // namespace kestrel::control
