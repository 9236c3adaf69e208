// Property and edge-case tests of common/math/so3.h, with numeric checks of every Jacobian.
#include "common/math/so3.h"

#include <gtest/gtest.h>

#include "common/math/numeric_jacobian.h"
#include "tests/common/math_test_util.h"

namespace kestrel::math {
namespace {

using testing::edge_angles_rad;
using testing::kRandomCount;
using testing::kSeed;
using testing::random_quat;
using testing::random_rotation_vector;
using testing::random_unit;

// Rotation vectors: seeded random ones plus every edge angle along a few axes.
std::vector<Vec3> sample_rotation_vectors(double max_angle_rad = kPi) {
  std::mt19937_64 rng(kSeed);
  std::vector<Vec3> ws;
  for (int i = 0; i < kRandomCount; ++i) ws.push_back(random_rotation_vector(rng, max_angle_rad));
  const std::vector<Vec3> axes = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(),
                                  Vec3(1, -2, 3).normalized(), random_unit(rng)};
  for (double t : edge_angles_rad()) {
    if (t >= max_angle_rad) continue;
    for (const Vec3& a : axes) {
      ws.push_back(t * a);
      ws.push_back(-t * a);
    }
  }
  return ws;
}

std::vector<Quat> sample_quats() {
  std::mt19937_64 rng(kSeed + 1);
  std::vector<Quat> qs;
  for (int i = 0; i < kRandomCount; ++i) qs.push_back(random_quat(rng));
  for (const Vec3& w : sample_rotation_vectors()) {
    qs.push_back(exp_quat(w));
    qs.push_back(Quat(-exp_quat(w).coeffs()));  // near -1 for small w
  }
  qs.push_back(Quat(-1, 0, 0, 0));
  qs.push_back(Quat(0, 1, 0, 0));   // pi about x
  qs.push_back(Quat(0, 0, 0, -1));  // pi about -z
  return qs;
}

TEST(So3, HatVee) {
  std::mt19937_64 rng(kSeed);
  for (int i = 0; i < 100; ++i) {
    const Vec3 w = random_rotation_vector(rng, 10.0);
    const Vec3 v = random_rotation_vector(rng, 10.0);
    EXPECT_TRUE(vee(hat(w)).isApprox(w));
    EXPECT_LT((hat(w) * v - w.cross(v)).norm(), 1e-12);
    EXPECT_EQ((hat(w) + hat(w).transpose()).norm(), 0.0);
  }
}

TEST(So3, ExpKnownValues) {
  const Quat q = exp_quat(Vec3(0, 0, kPi / 2));
  EXPECT_LT((q.toRotationMatrix() * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-15);
  EXPECT_NEAR(q.w(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q.z(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(exp_quat(Vec3::Zero()).coeffs(), Quat::Identity().coeffs());
  EXPECT_TRUE(exp_mat(Vec3(kPi, 0, 0))
                  .isApprox(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-15));
}

TEST(So3, ExpMatrixMatchesQuaternion) {
  for (const Vec3& w : sample_rotation_vectors()) {
    EXPECT_LT((exp_mat(w) - exp_quat(w).toRotationMatrix()).norm(), 1e-14) << w.transpose();
    EXPECT_NEAR(exp_quat(w).norm(), 1.0, 1e-15);
  }
}

TEST(So3, LogOfExpIsIdentityBelowPi) {
  // Relative accuracy of a few eps at every angle, including 1e-9 and pi - 1e-9.
  for (const Vec3& w : sample_rotation_vectors()) {
    const double tol = 1.5e-15 * w.norm();
    EXPECT_LE((log(exp_quat(w)) - w).norm(), tol)
        << "w = " << w.transpose() << " |w| = " << w.norm();
    EXPECT_LE((log(exp_mat(w)) - w).norm(), tol) << "matrix, w = " << w.transpose();
  }
}

TEST(So3, LogOfTinyAnglesIsExact) {
  for (double t : {1e-5, 1e-9, 1e-12, 1e-300}) {
    const Vec3 w = t * Vec3(0.6, 0.0, -0.8);
    EXPECT_LT((log(exp_quat(w)) - w).norm(), 1e-16 * t) << t;
    EXPECT_LT((log(exp_mat(w)) - w).norm(), 1e-15 * t + 1e-300) << t;
  }
}

TEST(So3, ExpOfLogIsIdentity) {
  for (const Quat& q : sample_quats()) {
    const Vec3 w = log(q);
    EXPECT_LE(w.norm(), kPi + 1e-15);
    EXPECT_TRUE(same_rotation(exp_quat(w), q, 1e-14)) << q.coeffs().transpose();
    const Mat3 R = q.toRotationMatrix();
    EXPECT_LT((exp_mat(log(R)) - R).norm(), 1e-14) << q.coeffs().transpose();
  }
}

TEST(So3, LogAtPiHasAnglePi) {
  for (const Vec3& axis :
       {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3(1, 1, 1).normalized())}) {
    const Quat q(Eigen::AngleAxisd(kPi, axis));
    const Vec3 w = log(q);
    EXPECT_NEAR(w.norm(), kPi, 1e-15);
    EXPECT_NEAR(std::abs(w.normalized().dot(axis)), 1.0, 1e-15);
    const Vec3 w_mat = log(q.toRotationMatrix());
    EXPECT_NEAR(w_mat.norm(), kPi, 1e-14);
    EXPECT_NEAR(std::abs(w_mat.normalized().dot(axis)), 1.0, 1e-14);
  }
}

TEST(So3, LogOfQuaternionNearMinusOneIsSmall) {
  for (double t : {0.0, 1e-12, 1e-9, 1e-5, 1e-3}) {
    const Vec3 w = t * Vec3(0, 0.6, 0.8);
    const Quat minus_q(-exp_quat(w).coeffs());
    EXPECT_LT((log(minus_q) - w).norm(), 1e-16 + 1e-15 * t) << t;
  }
}

TEST(So3, LogIgnoresScale) {
  const Quat q = exp_quat(Vec3(0.3, -0.2, 0.1));
  EXPECT_LT((log(Quat(2.5 * q.coeffs())) - Vec3(0.3, -0.2, 0.1)).norm(), 1e-15);
}

TEST(So3, JacobianInversesAndSymmetries) {
  for (const Vec3& w : sample_rotation_vectors()) {
    const Mat3 I = Mat3::Identity();
    EXPECT_LT((right_jacobian(w) * right_jacobian_inv(w) - I).norm(), 1e-12) << w.transpose();
    EXPECT_LT((left_jacobian(w) * left_jacobian_inv(w) - I).norm(), 1e-12) << w.transpose();
    EXPECT_LT((left_jacobian(w) - right_jacobian(-w)).norm(), 1e-15);
    EXPECT_LT((left_jacobian(w) - right_jacobian(w).transpose()).norm(), 1e-15);
    EXPECT_LT((left_jacobian_inv(w) - right_jacobian_inv(-w)).norm(), 1e-15);
    // Jl(w) = R(w) Jr(w).
    EXPECT_LT((left_jacobian(w) - exp_mat(w) * right_jacobian(w)).norm(), 1e-14) << w.transpose();
  }
}

// Closed forms in long double (cancellation ~1e-19 / t^2) as the reference for the series.
Mat3 right_jacobian_reference(const Vec3& w, bool inverse) {
  const long double t = w.norm();
  const Mat3 W = hat(w);
  if (inverse) {
    const long double c = 1.0L / (t * t) - std::cos(t / 2) / (2.0L * t * std::sin(t / 2));
    return Mat3::Identity() + 0.5 * W + static_cast<double>(c) * W * W;
  }
  const long double b = (1.0L - std::cos(t)) / (t * t);
  const long double c = (t - std::sin(t)) / (t * t * t);
  return Mat3::Identity() - static_cast<double>(b) * W + static_cast<double>(c) * W * W;
}

TEST(So3, SeriesMatchClosedFormsAtThresholds) {
  const Vec3 axis = Vec3(0.48, 0.6, 0.64);
  // Exp switches at kSmallAngle_rad; its closed form is stable there.
  for (double t : {kSmallAngle_rad * (1 - 1e-9), kSmallAngle_rad * 0.5}) {
    const Mat3 reference = Eigen::AngleAxisd(t, axis).toRotationMatrix();
    EXPECT_LT((exp_mat(t * axis) - reference).norm(), 5e-16) << t;
    EXPECT_LT((exp_quat(t * axis).toRotationMatrix() - reference).norm(), 5e-16) << t;
  }
  // The Jacobian coefficients switch at 0.1.
  for (double t : {0.1 * (1 - 1e-9), 0.05, 0.1 * (1 + 1e-9), 0.2}) {
    EXPECT_LT((right_jacobian(t * axis) - right_jacobian_reference(t * axis, false)).norm(), 5e-16)
        << t;
    EXPECT_LT((right_jacobian_inv(t * axis) - right_jacobian_reference(t * axis, true)).norm(),
              5e-16)
        << t;
  }
}

TEST(So3, JacobianInverseAtPi) {
  // Coefficient of [w]x^2 at t = pi is exactly 1/pi^2.
  const Vec3 w(kPi, 0, 0);
  const Mat3 W = hat(w);
  const Mat3 expected = Mat3::Identity() + 0.5 * W + W * W / (kPi * kPi);
  EXPECT_LT((right_jacobian_inv(w) - expected).norm(), 1e-15);
}

TEST(So3, ExpJacobianNumeric) {
  for (const Vec3& w : sample_rotation_vectors()) {
    Mat3 J_q, J_R;
    exp_quat(w, &J_q);
    exp_mat(w, &J_R);
    const auto num = numeric_jacobian_manifold<3>([](const Vec3& v) { return exp_quat(v); }, w,
                                                  euclidean_plus, so3_minus);
    auto c = check_jacobian(J_q, num, 1e-7);
    EXPECT_TRUE(c.ok) << "w = " << w.transpose() << "\n" << c.message;
    c = check_jacobian(J_R, num, 1e-7);
    EXPECT_TRUE(c.ok) << "w = " << w.transpose() << "\n" << c.message;
  }
}

TEST(So3, LeftJacobianNumeric) {
  // Exp(w + dw) = Exp(Jl(w) dw) Exp(w): left perturbation of the result.
  for (const Vec3& w : sample_rotation_vectors()) {
    const Quat q0 = exp_quat(w);
    const auto num =
        numeric_jacobian([&](const Vec3& v) { return log(exp_quat(v) * q0.conjugate()); }, w);
    const auto c = check_jacobian(left_jacobian(w), num, 1e-7);
    EXPECT_TRUE(c.ok) << "w = " << w.transpose() << "\n" << c.message;
  }
}

TEST(So3, LogJacobianNumeric) {
  // Log is discontinuous at pi: keep the step away from it.
  for (const Vec3& w : sample_rotation_vectors(kPi - 1e-3)) {
    const Quat q = exp_quat(w);
    Mat3 J_q, J_R;
    log(q, &J_q);
    log(q.toRotationMatrix(), &J_R);
    const auto num = numeric_jacobian_manifold<3>([](const Quat& x) { return log(x); }, q, so3_plus,
                                                  euclidean_minus);
    auto c = check_jacobian(J_q, num, 1e-6);
    EXPECT_TRUE(c.ok) << "w = " << w.transpose() << "\n" << c.message;
    c = check_jacobian(J_R, num, 1e-6);
    EXPECT_TRUE(c.ok) << "w = " << w.transpose() << "\n" << c.message;
    EXPECT_LT((J_q - right_jacobian_inv(log(q))).norm(), 1e-12);
  }
}

TEST(So3, BoxplusBoxminusJacobiansNumeric) {
  std::mt19937_64 rng(kSeed + 2);
  for (int i = 0; i < kRandomCount; ++i) {
    const Quat q = random_quat(rng);
    // Small and large increments, below pi so that the results stay away from the cut.
    const Vec3 d = random_rotation_vector(rng, i % 2 == 0 ? 1e-3 : 3.0);
    Mat3 Jq, Jd;
    const Quat r = boxplus(q, d, &Jq, &Jd);
    EXPECT_TRUE(same_rotation(r, q * exp_quat(d), 1e-14));
    auto num = numeric_jacobian_manifold<3>([&](const Quat& x) { return boxplus(x, d); }, q,
                                            so3_plus, so3_minus);
    auto c = check_jacobian(Jq, num, 1e-7);
    EXPECT_TRUE(c.ok) << c.message;
    const auto num_d = numeric_jacobian_manifold<3>([&](const Vec3& x) { return boxplus(q, x); }, d,
                                                    euclidean_plus, so3_minus);
    c = check_jacobian(Jd, num_d, 1e-7);
    EXPECT_TRUE(c.ok) << c.message;

    // a (-) b with a = b Exp(d): derivative in a and in b.
    const Quat a = r;
    const Quat& b = q;
    Mat3 Ja, Jb;
    const Vec3 m = boxminus(a, b, &Ja, &Jb);
    EXPECT_LT((m - d).norm(), 1e-12);
    num = numeric_jacobian_manifold<3>([&](const Quat& x) { return boxminus(x, b); }, a, so3_plus,
                                       euclidean_minus);
    c = check_jacobian(Ja, num, 1e-6);
    EXPECT_TRUE(c.ok) << c.message;
    num = numeric_jacobian_manifold<3>([&](const Quat& x) { return boxminus(a, x); }, b, so3_plus,
                                       euclidean_minus);
    c = check_jacobian(Jb, num, 1e-6);
    EXPECT_TRUE(c.ok) << c.message;
  }
}

TEST(So3, BoxplusOfBoxminusRecovers) {
  std::mt19937_64 rng(kSeed + 3);
  for (int i = 0; i < kRandomCount; ++i) {
    const Quat a = random_quat(rng);
    const Quat b = random_quat(rng);
    EXPECT_TRUE(same_rotation(boxplus(b, boxminus(a, b)), a, 1e-13));
    EXPECT_LE(boxminus(a, b).norm(), kPi + 1e-15);
  }
}

TEST(So3, RotateJacobiansNumeric) {
  std::mt19937_64 rng(kSeed + 4);
  for (int i = 0; i < kRandomCount; ++i) {
    const Quat q = random_quat(rng);
    const Vec3 v = random_rotation_vector(rng, 5.0);
    Mat3 JR, Jv;
    EXPECT_LT((rotate(q, v, &JR, &Jv) - q.normalized() * v).norm(), 1e-14);
    auto c =
        check_jacobian(JR, numeric_jacobian_manifold<3>([&](const Quat& x) { return rotate(x, v); },
                                                        q, so3_plus, euclidean_minus));
    EXPECT_TRUE(c.ok) << c.message;
    c = check_jacobian(Jv, numeric_jacobian([&](const Vec3& x) { return rotate(q, x); }, v));
    EXPECT_TRUE(c.ok) << c.message;

    EXPECT_LT((rotate_inverse(q, v, &JR, &Jv) - q.conjugate() * v).norm(), 1e-14);
    c = check_jacobian(
        JR, numeric_jacobian_manifold<3>([&](const Quat& x) { return rotate_inverse(x, v); }, q,
                                         so3_plus, euclidean_minus));
    EXPECT_TRUE(c.ok) << c.message;
    c = check_jacobian(Jv,
                       numeric_jacobian([&](const Vec3& x) { return rotate_inverse(q, x); }, v));
    EXPECT_TRUE(c.ok) << c.message;
  }
}

TEST(So3, Canonical) {
  for (const Quat& q : sample_quats()) {
    const Quat c = canonical(q);
    EXPECT_GE(c.w(), 0.0);
    EXPECT_NEAR(c.norm(), 1.0, 1e-15);
    EXPECT_TRUE(same_rotation(c, q, 1e-15));
  }
  EXPECT_EQ(canonical(Quat(0, -1, 0, 0)).coeffs(), Quat(0, 1, 0, 0).coeffs());
  EXPECT_EQ(canonical(Quat(0, 0, -1, 2)).coeffs(), Quat(0, 0, 1, -2).normalized().coeffs());
  EXPECT_EQ(canonical(Quat(-2, 0, 0, 0)).coeffs(), Quat::Identity().coeffs());
}

TEST(So3, WxyzOrderAtBoundaries) {
  const Quat q = quat_from_wxyz({0.5, -0.5, 0.5, -0.5});
  EXPECT_EQ(q.w(), 0.5);
  EXPECT_EQ(q.x(), -0.5);
  EXPECT_EQ(q.z(), -0.5);
  const auto a = quat_to_wxyz(Quat(1, 2, 3, 4));
  EXPECT_EQ(a, (std::array<double, 4>{1, 2, 3, 4}));
}

TEST(So3, EulerKnownValues) {
  const EulerZyx e{0.1, -0.2, 0.3};
  const Mat3 expected =
      (Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(-0.2, Vec3::UnitY()) *
       Eigen::AngleAxisd(0.1, Vec3::UnitX()))
          .toRotationMatrix();
  EXPECT_LT((mat_from_euler(e) - expected).norm(), 1e-15);
  const EulerZyx yaw_only = euler_from_quat(exp_quat(Vec3(0, 0, 2.0)));
  EXPECT_NEAR(yaw_only.yaw_rad, 2.0, 1e-15);
  EXPECT_NEAR(yaw_only.roll_rad, 0.0, 1e-15);
  EXPECT_NEAR(yaw_only.pitch_rad, 0.0, 1e-15);
}

TEST(So3, EulerRoundTrip) {
  std::mt19937_64 rng(kSeed + 5);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> pitch(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (int i = 0; i < kRandomCount; ++i) {
    const EulerZyx e{angle(rng), pitch(rng), angle(rng)};
    const EulerZyx r = euler_from_quat(quat_from_euler(e));
    EXPECT_NEAR(r.roll_rad, e.roll_rad, 1e-12);
    EXPECT_NEAR(r.pitch_rad, e.pitch_rad, 1e-12);
    EXPECT_NEAR(r.yaw_rad, e.yaw_rad, 1e-12);
    // And rotation -> euler -> rotation for arbitrary rotations.
    const Quat q = random_quat(rng);
    EXPECT_TRUE(same_rotation(quat_from_euler(euler_from_quat(q)), q, 1e-13));
    const EulerZyx eq = euler_from_mat(q.toRotationMatrix());
    EXPECT_LE(std::abs(eq.pitch_rad), kPi / 2);
  }
}

TEST(So3, EulerGimbalLock) {
  for (double p : {kPi / 2, -kPi / 2}) {
    for (double roll : {0.0, 0.4, -1.3}) {
      const EulerZyx e{roll, p, 0.7};
      const Quat q = quat_from_euler(e);
      const EulerZyx r = euler_from_quat(q);
      EXPECT_EQ(r.roll_rad, 0.0) << "gimbal lock puts the heading into yaw";
      EXPECT_NEAR(r.pitch_rad, p, 1e-15);
      // pitch +pi/2: only yaw - roll is defined; pitch -pi/2: yaw + roll.
      const double expected_yaw = wrap_pi(p > 0 ? 0.7 - roll : 0.7 + roll);
      EXPECT_NEAR(wrap_pi(r.yaw_rad - expected_yaw), 0.0, 1e-7);
      EXPECT_TRUE(same_rotation(quat_from_euler(r), q, 1e-7));
    }
  }
}

TEST(So3, NearGimbalLockStillRoundTrips) {
  for (double dp : {1e-3, 1e-6, 1e-8}) {
    const EulerZyx e{0.4, kPi / 2 - dp, -0.9};
    const Quat q = quat_from_euler(e);
    const EulerZyx r = euler_from_quat(q);
    EXPECT_TRUE(same_rotation(quat_from_euler(r), q, 1e-8)) << dp;
    EXPECT_NEAR(r.roll_rad, e.roll_rad, 1e-15 / dp) << dp;
  }
}

TEST(Angles, UnitsAndWrap) {
  EXPECT_DOUBLE_EQ(deg_from_rad(kPi), 180.0);
  EXPECT_DOUBLE_EQ(rad_from_deg(90.0), kPi / 2);
  EXPECT_NEAR(wrap_pi(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(wrap_pi(-3 * kPi / 2), kPi / 2, 1e-15);
  EXPECT_NEAR(wrap_pi(kPi), -kPi, 1e-15);
  EXPECT_NEAR(wrap_pi(0.3 + 20 * kPi), 0.3, 1e-13);
}

}  // namespace
}  // namespace kestrel::math
