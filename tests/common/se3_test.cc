// Tests of common/math/se3.h: composition, inverse, action, Exp/Log, Jacobians.
#include "common/math/se3.h"

#include <gtest/gtest.h>

#include "common/math/numeric_jacobian.h"
#include "tests/common/math_test_util.h"

namespace kestrel::math {
namespace {

using testing::kRandomCount;
using testing::kSeed;
using testing::random_quat;
using testing::random_rotation_vector;

Transform random_transform(std::mt19937_64& rng) {
  return Transform(random_quat(rng), random_rotation_vector(rng, 10.0));
}

TEST(Se3, ComposeMatchesMatrices) {
  std::mt19937_64 rng(kSeed);
  for (int i = 0; i < kRandomCount; ++i) {
    const Transform T_a_b = random_transform(rng);
    const Transform T_b_c = random_transform(rng);
    const Transform T_c_d = random_transform(rng);
    const Transform T_a_c = T_a_b * T_b_c;
    EXPECT_LT((T_a_c.matrix() - T_a_b.matrix() * T_b_c.matrix()).norm(), 1e-12);
    EXPECT_LT((((T_a_b * T_b_c) * T_c_d).matrix() - (T_a_b * (T_b_c * T_c_d)).matrix()).norm(),
              1e-12);
    const Vec3 p_c = random_rotation_vector(rng, 5.0);
    // p_a = T_a_c p_c = T_a_b (T_b_c p_c).
    EXPECT_LT((T_a_c * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-12);
  }
}

TEST(Se3, InverseAndIdentity) {
  std::mt19937_64 rng(kSeed + 1);
  for (int i = 0; i < kRandomCount; ++i) {
    const Transform T_a_b = random_transform(rng);
    const Transform T_b_a = T_a_b.inverse();
    EXPECT_LT(((T_a_b * T_b_a).matrix() - Mat4::Identity()).norm(), 1e-13);
    EXPECT_LT((T_b_a.matrix() - T_a_b.matrix().inverse()).norm(), 1e-12);
    // p_a_b is b's origin in a: T_a_b * 0 = p_a_b.
    EXPECT_EQ(T_a_b * Vec3::Zero(), T_a_b.translation());
    const Transform M = Transform::from_matrix(T_a_b.matrix());
    EXPECT_TRUE(same_rotation(M.rotation(), T_a_b.rotation(), 1e-14));
    EXPECT_LT((M.translation() - T_a_b.translation()).norm(), 1e-15);
  }
  EXPECT_EQ(Transform::identity().matrix(), Mat4::Identity());
}

TEST(Se3, KnownExample) {
  // b is a = turned 90 deg about z and moved to (1, 2, 3): b's x-axis is a's y-axis.
  const Transform T_a_b(Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ())), Vec3(1, 2, 3));
  EXPECT_LT((T_a_b * Vec3(1, 0, 0) - Vec3(1, 3, 3)).norm(), 1e-15);
  EXPECT_LT((T_a_b.inverse() * Vec3(1, 3, 3) - Vec3(1, 0, 0)).norm(), 1e-15);
}

TEST(Se3, ExpLogRoundTrip) {
  std::mt19937_64 rng(kSeed + 2);
  for (int i = 0; i < kRandomCount; ++i) {
    Vec6 xi;
    xi.head<3>() = random_rotation_vector(rng, 10.0);
    xi.tail<3>() = random_rotation_vector(rng, i % 10 == 0 ? 1e-6 : kPi - 1e-3);
    EXPECT_LT((Transform::exp(xi).log() - xi).norm(), 1e-11) << xi.transpose();
    const Transform T = random_transform(rng);
    const Transform back = Transform::exp(T.log());
    EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-12);
    const Transform U = random_transform(rng);
    EXPECT_LT((boxplus(U, boxminus(T, U)).matrix() - T.matrix()).norm(), 1e-11);
  }
  // Pure translation: Exp((rho, 0)) = (I, rho).
  Vec6 xi;
  xi << 1, 2, 3, 0, 0, 0;
  EXPECT_EQ(Transform::exp(xi).translation(), Vec3(1, 2, 3));
}

TEST(Se3, ActJacobiansNumeric) {
  std::mt19937_64 rng(kSeed + 3);
  for (int i = 0; i < kRandomCount; ++i) {
    const Transform T = random_transform(rng);
    const Vec3 p = random_rotation_vector(rng, 5.0);
    Eigen::Matrix<double, 3, 6> J_T;
    Mat3 J_p;
    EXPECT_LT((T.act(p, &J_T, &J_p) - T * p).norm(), 1e-14);
    auto c =
        check_jacobian(J_T, numeric_jacobian_manifold<6>([&](const Transform& x) { return x * p; },
                                                         T, se3_plus, euclidean_minus));
    EXPECT_TRUE(c.ok) << c.message;
    c = check_jacobian(J_p, numeric_jacobian([&](const Vec3& x) { return T * x; }, p));
    EXPECT_TRUE(c.ok) << c.message;
  }
}

}  // namespace
}  // namespace kestrel::math
