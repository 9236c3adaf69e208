// SO(3) maps and Jacobians; formulas and references in so3.h.
#include "common/math/so3.h"

#include <cmath>

namespace kestrel::math {
namespace {

// Below this angle the Jacobian coefficients use their series: the closed forms of
// (t - sin t)/t^3 and 1/t^2 - cot(t/2)/(2t) cancel, losing ~1e-15/t^2 relative accuracy.
constexpr double kSeriesAngle_rad = 0.1;

// (1 - cos t)/t^2 = 2 sin^2(t/2)/t^2, cancellation-free except at t = 0.
double one_minus_cos_over_t2(double t) {
  if (t < kSmallAngle_rad) {
    const double t2 = t * t;
    return 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  }
  const double s = std::sin(0.5 * t);
  return 2.0 * s * s / (t * t);
}

// (t - sin t)/t^3 = sum_k (-1)^k t^(2k) / (2k + 3)!
double t_minus_sin_over_t3(double t) {
  if (t < kSeriesAngle_rad) {
    const double t2 = t * t;
    return 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0;
  }
  return (t - std::sin(t)) / (t * t * t);
}

// 1/t^2 - (1 + cos t)/(2 t sin t) = 1/t^2 - cot(t/2)/(2 t); the cot form stays finite at t = pi.
// Series from t cot t = 1 - t^2/3 - t^4/45 - 2 t^6/945 - t^8/4725 with t -> t/2.
double jr_inv_coefficient(double t) {
  if (t < kSeriesAngle_rad) {
    const double t2 = t * t;
    return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0;
  }
  const double half = 0.5 * t;
  return 1.0 / (t * t) - std::cos(half) / (std::sin(half) * 2.0 * t);
}

}  // namespace

Mat3 hat(const Vec3& w) {
  Mat3 W;
  W << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return W;
}

Vec3 vee(const Mat3& W) { return Vec3(W(2, 1), W(0, 2), W(1, 0)); }

Quat exp_quat(const Vec3& w, Mat3* d_R_d_w) {
  const double t = w.norm();
  double c;         // cos(t/2)
  double s_over_t;  // sin(t/2)/t
  if (t < kSmallAngle_rad) {
    const double t2 = t * t;
    c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
    s_over_t = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
  } else {
    c = std::cos(0.5 * t);
    s_over_t = std::sin(0.5 * t) / t;
  }
  Quat q(c, s_over_t * w.x(), s_over_t * w.y(), s_over_t * w.z());
  q.normalize();
  if (d_R_d_w != nullptr) *d_R_d_w = right_jacobian(w);
  return q;
}

Mat3 exp_mat(const Vec3& w, Mat3* d_R_d_w) {
  const double t = w.norm();
  double a;  // sin(t)/t
  if (t < kSmallAngle_rad) {
    const double t2 = t * t;
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
  } else {
    a = std::sin(t) / t;
  }
  const double b = one_minus_cos_over_t2(t);
  const Mat3 W = hat(w);
  if (d_R_d_w != nullptr) *d_R_d_w = right_jacobian(w);
  return Mat3::Identity() + a * W + b * W * W;
}

Vec3 log(const Quat& q_in, Mat3* d_w_d_R) {
  Quat q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // same rotation, angle in [0, pi]
  const Vec3 v = q.vec();
  const double n = v.norm();  // sin(t/2)
  const double c = q.w();     // cos(t/2) >= 0
  double t_over_n;            // t / sin(t/2) = 2 atan2(n, c) / n
  if (n < 0.5 * kSmallAngle_rad) {
    // atan(x)/x = 1 - x^2/3 + x^4/5 with x = n/c; c ~ 1 here.
    const double x2 = (n * n) / (c * c);
    t_over_n = (2.0 / c) * (1.0 - x2 / 3.0 + x2 * x2 / 5.0);
  } else {
    t_over_n = 2.0 * std::atan2(n, c) / n;
  }
  const Vec3 w = t_over_n * v;
  if (d_w_d_R != nullptr) *d_w_d_R = right_jacobian_inv(w);
  return w;
}

Vec3 log(const Mat3& R, Mat3* d_w_d_R) { return log(Quat(R), d_w_d_R); }

Mat3 right_jacobian(const Vec3& w) {
  const double t = w.norm();
  const Mat3 W = hat(w);
  return Mat3::Identity() - one_minus_cos_over_t2(t) * W + t_minus_sin_over_t3(t) * W * W;
}

Mat3 right_jacobian_inv(const Vec3& w) {
  const double t = w.norm();
  const Mat3 W = hat(w);
  return Mat3::Identity() + 0.5 * W + jr_inv_coefficient(t) * W * W;
}

Mat3 left_jacobian(const Vec3& w) { return right_jacobian(-w); }
Mat3 left_jacobian_inv(const Vec3& w) { return right_jacobian_inv(-w); }

Quat boxplus(const Quat& q, const Vec3& d, Mat3* d_res_d_q, Mat3* d_res_d_d) {
  const Quat e = exp_quat(d, d_res_d_d);
  if (d_res_d_q != nullptr) *d_res_d_q = e.toRotationMatrix().transpose();
  return (q * e).normalized();
}

Vec3 boxminus(const Quat& a, const Quat& b, Mat3* d_res_d_a, Mat3* d_res_d_b) {
  const Vec3 r = log(b.conjugate() * a);
  if (d_res_d_a != nullptr) *d_res_d_a = right_jacobian_inv(r);
  if (d_res_d_b != nullptr) *d_res_d_b = -left_jacobian_inv(r);
  return r;
}

Vec3 rotate(const Quat& q_a_b, const Vec3& v_b, Mat3* d_va_d_R, Mat3* d_va_d_vb) {
  const Mat3 R_a_b = q_a_b.normalized().toRotationMatrix();
  if (d_va_d_R != nullptr) *d_va_d_R = -R_a_b * hat(v_b);
  if (d_va_d_vb != nullptr) *d_va_d_vb = R_a_b;
  return R_a_b * v_b;
}

Vec3 rotate_inverse(const Quat& q_a_b, const Vec3& v_a, Mat3* d_vb_d_R, Mat3* d_vb_d_va) {
  const Mat3 R_b_a = q_a_b.normalized().toRotationMatrix().transpose();
  const Vec3 v_b = R_b_a * v_a;
  if (d_vb_d_R != nullptr) *d_vb_d_R = hat(v_b);
  if (d_vb_d_va != nullptr) *d_vb_d_va = R_b_a;
  return v_b;
}

Quat canonical(const Quat& q_in) {
  Quat q = q_in.normalized();
  bool flip = q.w() < 0.0;
  if (q.w() == 0.0) {
    if (q.x() != 0.0) {
      flip = q.x() < 0.0;
    } else if (q.y() != 0.0) {
      flip = q.y() < 0.0;
    } else {
      flip = q.z() < 0.0;
    }
  }
  if (flip) q.coeffs() = -q.coeffs();
  return q;
}

bool same_rotation(const Quat& a, const Quat& b, double tol_rad) {
  return boxminus(a, b).norm() <= tol_rad;
}

Quat quat_from_wxyz(const std::array<double, 4>& wxyz) {
  return Quat(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
}

std::array<double, 4> quat_to_wxyz(const Quat& q) { return {q.w(), q.x(), q.y(), q.z()}; }

Quat quat_from_euler(const EulerZyx& e) {
  const Quat qz(Eigen::AngleAxisd(e.yaw_rad, Vec3::UnitZ()));
  const Quat qy(Eigen::AngleAxisd(e.pitch_rad, Vec3::UnitY()));
  const Quat qx(Eigen::AngleAxisd(e.roll_rad, Vec3::UnitX()));
  return (qz * qy * qx).normalized();
}

Mat3 mat_from_euler(const EulerZyx& e) { return quat_from_euler(e).toRotationMatrix(); }

EulerZyx euler_from_mat(const Mat3& R) {
  // R = Rz(y) Ry(p) Rx(r):  R(2,0) = -sin p, R(2,1) = cos p sin r, R(2,2) = cos p cos r,
  //                         R(0,0) = cos y cos p, R(1,0) = sin y cos p.
  EulerZyx e;
  const double cos_pitch = std::hypot(R(0, 0), R(1, 0));
  if (cos_pitch < kGimbalLockCos) {
    e.pitch_rad = R(2, 0) < 0.0 ? 0.5 * M_PI : -0.5 * M_PI;
    e.roll_rad = 0.0;
    // With roll = 0 (either lock): R(0,1) = -sin y, R(1,1) = cos y.
    e.yaw_rad = std::atan2(-R(0, 1), R(1, 1));
    return e;
  }
  e.roll_rad = std::atan2(R(2, 1), R(2, 2));
  e.pitch_rad = std::atan2(-R(2, 0), cos_pitch);
  e.yaw_rad = std::atan2(R(1, 0), R(0, 0));
  return e;
}

EulerZyx euler_from_quat(const Quat& q) {
  return euler_from_mat(q.normalized().toRotationMatrix());
}

}  // namespace kestrel::math
