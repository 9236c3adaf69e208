// Tests of the shared numeric-differentiation helper itself (common/math/numeric_jacobian.h).
#include "common/math/numeric_jacobian.h"

#include <gtest/gtest.h>

namespace kestrel::math {
namespace {

TEST(NumericJacobian, LinearMapIsExactish) {
  Eigen::Matrix<double, 2, 3> A;
  A << 1, 2, 3, -4, 5, 0.5;
  const auto J = numeric_jacobian([&](const Vec3& x) { return (A * x).eval(); }, Vec3(1, -2, 3));
  static_assert(decltype(J)::RowsAtCompileTime == 2 && decltype(J)::ColsAtCompileTime == 3);
  EXPECT_LT((J - A).norm(), 1e-8);  // rounding: ~eps |f| / h
}

TEST(NumericJacobian, NonlinearKnownDerivative) {
  const Vec3 x(0.3, -1.2, 0.7);
  auto f = [](const Vec3& v) { return Vec3(std::sin(v[0]) * v[1], v[1] * v[1], std::exp(v[2])); };
  Mat3 J;
  J << std::cos(x[0]) * x[1], std::sin(x[0]), 0,  //
      0, 2 * x[1], 0,                             //
      0, 0, std::exp(x[2]);
  const auto check = check_jacobian(J, numeric_jacobian(f, x), 1e-8);
  EXPECT_TRUE(check.ok) << check.message;
  EXPECT_LT(check.max_error, 1e-8);
}

TEST(NumericJacobian, ScalarAndDynamicSizes) {
  Eigen::VectorXd x(4);
  x << 1, 2, 3, 4;
  const auto J = numeric_jacobian([](const Eigen::VectorXd& v) { return v.squaredNorm(); }, x);
  ASSERT_EQ(J.rows(), 1);
  ASSERT_EQ(J.cols(), 4);
  EXPECT_LT((J.transpose() - 2 * x).norm(), 1e-8);
}

TEST(NumericJacobian, ManifoldArgumentAndResult) {
  // d (q (+) d0) / d q with the right-perturbation convention = Exp(d0)^T.
  const Quat q = exp_quat(Vec3(0.4, 0.1, -2.0));
  const Vec3 d0(0.2, -0.3, 0.1);
  const auto J = numeric_jacobian_manifold<3>([&](const Quat& x) { return boxplus(x, d0); }, q,
                                              so3_plus, so3_minus);
  EXPECT_LT((J - exp_mat(d0).transpose()).norm(), 1e-9);
}

TEST(NumericJacobian, CheckReportsMismatch) {
  Mat3 a = Mat3::Identity();
  Mat3 n = Mat3::Identity();
  n(1, 2) = 1e-3;
  const auto c = check_jacobian(a, n, 1e-6);
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.row, 1);
  EXPECT_EQ(c.col, 2);
  EXPECT_NE(c.message.find("at (1, 2)"), std::string::npos) << c.message;
  EXPECT_FALSE(check_jacobian(Mat3::Identity(), Eigen::Matrix<double, 3, 2>::Zero()).ok);
  n(0, 0) = NAN;
  EXPECT_FALSE(check_jacobian(a, n, 1.0).ok);
  // Relative for large entries: 1e6 vs 1e6 + 0.1 passes at 1e-6.
  EXPECT_TRUE(
      check_jacobian(Mat3(1e6 * Mat3::Identity()), Mat3((1e6 + 0.1) * Mat3::Identity()), 1e-6).ok);
}

}  // namespace
}  // namespace kestrel::math
