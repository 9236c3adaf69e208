// The continuous-time algebraic Riccati solver.
#include "daemon/control/care.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

namespace kestrel::control {
namespace {

TEST(Care, ScalarMatchesClosedForm) {
  // 2 a P - P^2 b^2 / r + q = 0  ->  P = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  const double a = 0.7, b = 2.0, q = 3.0, r = 0.5;
  const CareResult res =
      solve_continuous_are(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                           Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r));
  const double expected = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
  EXPECT_NEAR(res.P(0, 0), expected, 1e-12);
}

TEST(Care, DoubleIntegratorMatchesClosedForm) {
  // p'' = u, Q = diag(q1, q2), R = r: P = [sqrt(q1) sqrt(q2 + 2 sqrt(q1 r)), sqrt(q1 r);
  //                                       sqrt(q1 r), sqrt(r (q2 + 2 sqrt(q1 r)))].
  const double q1 = 25.0, q2 = 7.0, r = 1.0;
  Eigen::MatrixXd A(2, 2), B(2, 1), Q(2, 2), R(1, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  Q << q1, 0, 0, q2;
  R << r;
  const CareResult res = solve_continuous_are(A, B, Q, R);
  const double s = std::sqrt(q2 + 2.0 * std::sqrt(q1 * r));
  Eigen::Matrix2d expected;
  expected << std::sqrt(q1) * s, std::sqrt(q1 * r), std::sqrt(q1 * r), std::sqrt(r) * s;
  EXPECT_LT((res.P - expected).cwiseAbs().maxCoeff(), 1e-10) << res.P;
}

TEST(Care, TranslationalModelWithRepeatedChannels) {
  // GIVEN the MAV's translational model (x and y channels identical: repeated eigenvalues)
  // THEN the residual vanishes, P is symmetric positive definite and A - G P is Hurwitz.
  const double g = 9.81, kd = 0.01;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6), B = Eigen::MatrixXd::Zero(6, 3);
  A.block(0, 3, 3, 3).setIdentity();
  A(3, 3) = A(4, 4) = -g * kd;
  B(3, 1) = g;
  B(4, 0) = -g;
  B(5, 2) = 1.0;
  Eigen::VectorXd q(6), r(3);
  q << 25, 25, 70, 7, 7, 18;
  r << 105, 105, 1;
  const Eigen::MatrixXd Q = q.asDiagonal(), R = r.asDiagonal();
  const CareResult res = solve_continuous_are(A, B, Q, R);
  EXPECT_LT(res.residual, 1e-9);
  EXPECT_LT((res.P - res.P.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(res.P);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  const Eigen::MatrixXd closed = A - B * R.inverse() * B.transpose() * res.P;
  const Eigen::EigenSolver<Eigen::MatrixXd> cl(closed);
  EXPECT_LT(cl.eigenvalues().real().maxCoeff(), 0.0);
  // x and y blocks agree (symmetry of the channels).
  EXPECT_NEAR(res.P(0, 0), res.P(1, 1), 1e-9);
  EXPECT_NEAR(res.P(0, 3), res.P(1, 4), 1e-9);
}

TEST(Care, RejectsBadInput) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2), B = Eigen::MatrixXd::Zero(2, 1);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2), R = Eigen::MatrixXd::Identity(1, 1);
  // Unstable and uncontrollable: no stabilising solution.
  EXPECT_THROW(solve_continuous_are(A, B, Q, R), std::runtime_error);
  EXPECT_THROW(solve_continuous_are(A, B, Q, Eigen::MatrixXd::Identity(2, 2)),
               std::invalid_argument);
  EXPECT_THROW(solve_continuous_are(A, Eigen::MatrixXd::Ones(2, 1), Q,
                                    Eigen::MatrixXd::Constant(1, 1, -1.0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::control
