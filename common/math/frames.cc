// Frame conversions; the conventions are documented in frames.h.
#include "common/math/frames.h"

#include "common/math/angles.h"

namespace kestrel::math {
namespace {
// Rx(pi) = diag(1, -1, -1) as a quaternion: cos(pi/2) + sin(pi/2) x = (0, 1, 0, 0).
const Quat kRxPi(0.0, 1.0, 0.0, 0.0);
Vec3 flip_yz(const Vec3& v) { return Vec3(v.x(), -v.y(), -v.z()); }
}  // namespace

Mat3 R_b_d() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }
Quat q_b_d() { return kRxPi; }
Mat3 R_w_n() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }
Quat q_w_n() { return kRxPi; }

Vec3 body_from_frd(const Vec3& v_d) { return flip_yz(v_d); }
Vec3 frd_from_body(const Vec3& v_b) { return flip_yz(v_b); }
Vec3 world_from_ned(const Vec3& v_n) { return flip_yz(v_n); }
Vec3 ned_from_world(const Vec3& v_w) { return flip_yz(v_w); }

// q_w_b = Rx(pi) q_n_d Rx(pi): with q = (w, x, y, z) this is exactly (w, x, -y, -z).
Quat q_w_b_from_q_n_d(const Quat& q_n_d) {
  return canonical(q_w_n() * q_n_d * q_b_d().conjugate());
}
Quat q_n_d_from_q_w_b(const Quat& q_w_b) {
  return canonical(q_w_n().conjugate() * q_w_b * q_b_d());
}

EulerZyx euler_w_b_from_euler_n_d(const EulerZyx& e_n_d) {
  return {e_n_d.roll_rad, -e_n_d.pitch_rad, -e_n_d.yaw_rad};
}
EulerZyx euler_n_d_from_euler_w_b(const EulerZyx& e_w_b) {
  return {e_w_b.roll_rad, -e_w_b.pitch_rad, -e_w_b.yaw_rad};
}

N1AttitudeSetpoint n1_setpoint_from_body(double roll_rad, double pitch_rad, double yawrate_radps) {
  return {deg_from_rad(roll_rad), -deg_from_rad(pitch_rad), -deg_from_rad(yawrate_radps)};
}

Vec3 body_from_n1_setpoint(const N1AttitudeSetpoint& sp) {
  return Vec3(rad_from_deg(sp.roll_deg), -rad_from_deg(sp.pitch_deg),
              -rad_from_deg(sp.yawrate_dps));
}

}  // namespace kestrel::math
