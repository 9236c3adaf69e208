// Seeded random rotations and the edge-case angles shared by the math tests.
#pragma once

#include <random>
#include <vector>

#include "common/math/angles.h"
#include "common/math/so3.h"

namespace kestrel::math::testing {

inline constexpr std::uint64_t kSeed = 20180601;  // fixed: never std::random_device in a test
inline constexpr int kRandomCount = 500;

inline Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do {
    v = Vec3(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

// A random rotation vector with angle uniform in [0, max_angle_rad).
inline Vec3 random_rotation_vector(std::mt19937_64& rng, double max_angle_rad = kPi) {
  std::uniform_real_distribution<double> u(0.0, max_angle_rad);
  return u(rng) * random_unit(rng);
}

// A uniformly random unit quaternion (both signs occur).
inline Quat random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

// Angles where the closed forms switch to series or become singular.
inline std::vector<double> edge_angles_rad() {
  return {0.0,  1e-12,      1e-9,        1e-7,      1e-5,        0.5e-4, 1e-4 * (1 - 1e-9),
          1e-4, 1e-3,       0.1 - 1e-12, 0.1,       0.1 + 1e-12, 1.0,    kPi / 2,
          3.0,  kPi - 1e-3, kPi - 1e-6,  kPi - 1e-9};
}

}  // namespace kestrel::math::testing
