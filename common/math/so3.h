// SO(3): Hamilton quaternions (Eigen), Exp/Log, Jacobians, boxplus/boxminus, Euler angles.
//
// Conventions (one for the whole project, ../shared/STYLE.md #9):
// - Hamilton quaternions, Eigen::Quaterniond. Eigen STORES (x, y, z, w) (q.coeffs()) but its
//   constructor takes (w, x, y, z). Plain arrays at boundaries say their order: use
//   quat_from_wxyz()/quat_to_wxyz() below (the N1 autopilot and Ceres' plain arrays are w, x, y,
//   z).
// - q_a_b rotates coordinates of frame b into frame a: v_a = q_a_b * v_b (see frames.h).
// - Perturbations are on the RIGHT, in the local (body) tangent space:
//       R (+) delta = R * Exp(delta),     A (-) B = Log(B^-1 * A),     B (+) (A (-) B) = A.
//   This is the update of the filters and of Ceres' EigenQuaternionManifold.
// - A Jacobian of a function with a rotation argument or result is taken in these coordinates:
//       d f / d R := d [ f(R * Exp(delta)) (-) f(R) ] / d delta  at delta = 0.
//   Jacobians are optional output pointers beside the functions (nullptr: not computed).
// - Rotation vectors w = theta * axis with theta = |w| (rad). Log returns theta in [0, pi].
//
// References: Sola, Deray, Atchuthan, "A micro Lie theory for state estimation in robotics"
// (arXiv:1812.01537), eqs. (143)-(146) for Jr, Jl and their inverses; Barfoot, "State Estimation
// for Robotics" (2017), sec. 7.1.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kestrel::math {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// Below this angle (rad) the closed forms are replaced by their Taylor series (errors < 1e-16).
inline constexpr double kSmallAngle_rad = 1e-4;

// hat(w) = [w]x, the skew-symmetric matrix with hat(w) * v = w.cross(v).
Mat3 hat(const Vec3& w);
// vee(hat(w)) = w. Reads the skew part (W(2,1), W(0,2), W(1,0)); no check that W is skew.
Vec3 vee(const Mat3& W);

// Exp(w) = cos(|w|/2) + sin(|w|/2) w/|w| (quaternion), Rodrigues' formula for the matrix:
//   R = I + sin(t)/t [w]x + (1 - cos(t))/t^2 [w]x^2, t = |w|.
// d_R_d_w (right tangent): Exp(w + dw) = Exp(w) * Exp(Jr(w) dw), so d_R_d_w = Jr(w).
Quat exp_quat(const Vec3& w, Mat3* d_R_d_w = nullptr);
Mat3 exp_mat(const Vec3& w, Mat3* d_R_d_w = nullptr);

// Log(q): the rotation vector of q, |Log(q)| in [0, pi]; q and -q give the same result.
// Need not be unit: q is normalised first. Exact at theta = pi (either axis sign is valid there).
// d_w_d_R (right tangent): Log(R * Exp(d)) = Log(R) + Jr^-1(Log(R)) d, so d_w_d_R = Jr^-1(w).
Vec3 log(const Quat& q, Mat3* d_w_d_R = nullptr);
// The matrix must be a rotation (orthonormal, det +1); it goes through a quaternion (Shepperd).
Vec3 log(const Mat3& R, Mat3* d_w_d_R = nullptr);

// Right Jacobian Jr(w) = I - (1 - cos t)/t^2 [w]x + (t - sin t)/t^3 [w]x^2 (t = |w|):
//   Exp(w + dw) = Exp(w) Exp(Jr(w) dw).
// Left Jacobian Jl(w) = Jr(-w) = Jr(w)^T:  Exp(w + dw) = Exp(Jl(w) dw) Exp(w).
// Inverses: Jr^-1(w) = I + [w]x/2 + (1/t^2 - (1 + cos t)/(2 t sin t)) [w]x^2, Jl^-1(w) = Jr^-1(-w).
// The inverses are finite for t < 2 pi (Jr is singular at t = 2 pi); at t = pi the coefficient is
// 1/pi^2.
Mat3 right_jacobian(const Vec3& w);
Mat3 right_jacobian_inv(const Vec3& w);
Mat3 left_jacobian(const Vec3& w);
Mat3 left_jacobian_inv(const Vec3& w);

// q (+) d = q * Exp(d), normalised.
//   d_res_d_q = Exp(d)^T (the adjoint of Exp(-d)),  d_res_d_d = Jr(d).
Quat boxplus(const Quat& q, const Vec3& d, Mat3* d_res_d_q = nullptr, Mat3* d_res_d_d = nullptr);
// a (-) b = Log(b^-1 * a) in [0, pi], so that b (+) (a (-) b) = a.
//   d_res_d_a = Jr^-1(r),  d_res_d_b = -Jl^-1(r), r = a (-) b.
Vec3 boxminus(const Quat& a, const Quat& b, Mat3* d_res_d_a = nullptr, Mat3* d_res_d_b = nullptr);

// v_a = R_a_b * v_b, with d_va_d_R = -R_a_b [v_b]x (right tangent) and d_va_d_vb = R_a_b.
Vec3 rotate(const Quat& q_a_b, const Vec3& v_b, Mat3* d_va_d_R = nullptr,
            Mat3* d_va_d_vb = nullptr);
// v_b = R_a_b^T * v_a, with d_vb_d_R = [R_a_b^T v_a]x (right tangent) and d_vb_d_va = R_a_b^T.
Vec3 rotate_inverse(const Quat& q_a_b, const Vec3& v_a, Mat3* d_vb_d_R = nullptr,
                    Mat3* d_vb_d_va = nullptr);

// The unit quaternion with w >= 0 for the same rotation (q and -q are one rotation). At w == 0
// (theta = pi) the first non-zero of (x, y, z) is made positive, so the result is unique.
Quat canonical(const Quat& q);

// True when a and b are the same rotation within tol_rad (|a (-) b| <= tol_rad); sign-blind.
bool same_rotation(const Quat& a, const Quat& b, double tol_rad);

// Plain arrays at boundaries: (w, x, y, z) order, as the N1 broadcast and Ceres' arrays.
Quat quat_from_wxyz(const std::array<double, 4>& wxyz);
std::array<double, 4> quat_to_wxyz(const Quat& q);

// Euler angles, intrinsic Z-Y'-X'' (yaw, then pitch, then roll), i.e.
//   R_a_b = Rz(yaw) * Ry(pitch) * Rx(roll),
// as in the paper (roll phi about x, pitch theta about y, yaw psi about z) and the autopilot.
// Ranges returned by euler_from_*: roll, yaw in [-pi, pi], pitch in [-pi/2, pi/2].
struct EulerZyx {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

// |cos(pitch)| below which euler_from_* treats the rotation as gimbal-locked.
inline constexpr double kGimbalLockCos = 1e-9;

Quat quat_from_euler(const EulerZyx& e);
Mat3 mat_from_euler(const EulerZyx& e);
// Gimbal lock (pitch = +-pi/2, |cos(pitch)| < kGimbalLockCos): only yaw - roll (pitch = +pi/2) or
// yaw + roll (pitch = -pi/2) is defined. Then roll is set to 0 and yaw carries the whole heading,
// yaw = atan2(-R(0,1), R(1,1)). The rotation itself always round-trips: R(euler(R)) = R.
// Near the lock (not in it) roll and yaw lose accuracy as ~1e-16 / cos(pitch) rad.
EulerZyx euler_from_quat(const Quat& q);
EulerZyx euler_from_mat(const Mat3& R);

}  // namespace kestrel::math
