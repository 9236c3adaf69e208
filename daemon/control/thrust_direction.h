// The body z-axis (thrust direction) in the world frame as a function of ZYX Euler angles, with
// its partial derivatives. Shared by the NMPC model and the disturbance observer.
//
// Frames (paper Sec. III-C): world W z-up (ENU-like, the odometry frame), body B x forward,
// y left, z up. R_w_b = Rz(yaw) * Ry(pitch) * Rx(roll) (ROS convention), and
//   z_w_b = R_w_b * e3 = [ cos(yaw) sin(pitch) cos(roll) + sin(yaw) sin(roll),
//                          sin(yaw) sin(pitch) cos(roll) - cos(yaw) sin(roll),
//                          cos(pitch) cos(roll) ].
// A positive pitch tilts the thrust towards +x of the yaw frame, a positive roll towards -y.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace kestrel::control {

struct ThrustDirection {
  Eigen::Vector3d z_w;        // R_w_b e3 (unit)
  Eigen::Vector3d dz_droll;   // d z_w / d roll
  Eigen::Vector3d dz_dpitch;  // d z_w / d pitch
  Eigen::Vector3d dz_dyaw;    // d z_w / d yaw
};

// z_w_b and (when with_partials) its partials at the given angles [rad].
inline ThrustDirection thrust_direction(double roll_rad, double pitch_rad, double yaw_rad,
                                        bool with_partials = true) {
  const double sr = std::sin(roll_rad), cr = std::cos(roll_rad);
  const double sp = std::sin(pitch_rad), cp = std::cos(pitch_rad);
  const double sy = std::sin(yaw_rad), cy = std::cos(yaw_rad);
  ThrustDirection t;
  t.z_w = Eigen::Vector3d(cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr);
  if (with_partials) {
    t.dz_droll = Eigen::Vector3d(-cy * sp * sr + sy * cr, -sy * sp * sr - cy * cr, -cp * sr);
    t.dz_dpitch = Eigen::Vector3d(cy * cp * cr, sy * cp * cr, -sp * cr);
    t.dz_dyaw = Eigen::Vector3d(-sy * sp * cr + cy * sr, cy * sp * cr + sy * sr, 0.0);
  } else {
    t.dz_droll.setZero();
    t.dz_dpitch.setZero();
    t.dz_dyaw.setZero();
  }
  return t;
}

}  // namespace kestrel::control
