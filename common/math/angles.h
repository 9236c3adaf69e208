// Angle units and wrapping.
#pragma once

#include <cmath>
#include <numbers>

namespace kestrel::math {

inline constexpr double kPi = std::numbers::pi;

constexpr double rad_from_deg(double angle_deg) { return angle_deg * (kPi / 180.0); }
constexpr double deg_from_rad(double angle_rad) { return angle_rad * (180.0 / kPi); }

// The same angle in [-pi, pi).
inline double wrap_pi(double angle_rad) {
  const double wrapped = std::remainder(angle_rad, 2.0 * kPi);  // in [-pi, pi]
  return wrapped >= kPi ? wrapped - 2.0 * kPi : wrapped;
}

}  // namespace kestrel::math
