// Rigid transforms; conventions in se3.h.
#include "common/math/se3.h"

namespace kestrel::math {

Transform::Transform(const Quat& q_a_b, const Vec3& p_a_b) : q_(q_a_b.normalized()), p_(p_a_b) {}

Transform Transform::from_matrix(const Mat4& M) {
  return Transform(Quat(Mat3(M.topLeftCorner<3, 3>())), M.topRightCorner<3, 1>());
}

Mat4 Transform::matrix() const {
  Mat4 M = Mat4::Identity();
  M.topLeftCorner<3, 3>() = rotation_matrix();
  M.topRightCorner<3, 1>() = p_;
  return M;
}

Transform Transform::operator*(const Transform& T_b_c) const {
  // R_a_c = R_a_b R_b_c,  p_a_c = R_a_b p_b_c + p_a_b.
  return Transform(q_ * T_b_c.q_, q_ * T_b_c.p_ + p_);
}

Transform Transform::inverse() const {
  // R_b_a = R_a_b^T,  p_b_a = -R_a_b^T p_a_b.
  const Quat q_b_a = q_.conjugate();
  return Transform(q_b_a, -(q_b_a * p_));
}

Vec3 Transform::act(const Vec3& p_b, Eigen::Matrix<double, 3, 6>* d_pa_d_T, Mat3* d_pa_d_pb) const {
  const Mat3 R = rotation_matrix();
  if (d_pa_d_T != nullptr) {
    // T Exp(xi) p = R (Exp(phi) p + Jl(phi) rho) + t  ~  R p + R rho - R [p]x phi + t.
    d_pa_d_T->leftCols<3>() = R;
    d_pa_d_T->rightCols<3>() = -R * hat(p_b);
  }
  if (d_pa_d_pb != nullptr) *d_pa_d_pb = R;
  return R * p_b + p_;
}

Transform Transform::exp(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return Transform(exp_quat(phi), left_jacobian(phi) * rho);
}

Vec6 Transform::log() const {
  const Vec3 phi = math::log(q_);
  Vec6 xi;
  xi.head<3>() = left_jacobian_inv(phi) * p_;
  xi.tail<3>() = phi;
  return xi;
}

Transform boxplus(const Transform& T, const Vec6& xi) { return T * Transform::exp(xi); }
Vec6 boxminus(const Transform& A, const Transform& B) { return (B.inverse() * A).log(); }

}  // namespace kestrel::math
