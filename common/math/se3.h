// A rigid transform T_a_b (rotation q_a_b + translation p_a_b): p_a = R_a_b * p_b + p_a_b.
//
// Naming (frames.h): T_a_b maps coordinates in b into a; T_a_c = T_a_b * T_b_c;
// T_a_b.inverse() = T_b_a; the translation p_a_b is b's origin expressed in a.
//
// Tangent vectors are xi = (rho, phi) (translation part first, then rotation), with
//   Exp(xi) = (Exp(phi), Jl(phi) * rho),   Log(T) = (Jl(phi)^-1 p, phi), phi = Log(R),
// and perturbations on the right as for SO(3) (so3.h): T (+) xi = T * Exp(xi),
// A (-) B = Log(B^-1 A). Reference: Sola et al., arXiv:1812.01537, sec. IV-D / app. D.
#pragma once

#include "common/math/so3.h"

namespace kestrel::math {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;

class Transform {
 public:
  Transform() = default;  // identity
  // q_a_b is normalised.
  Transform(const Quat& q_a_b, const Vec3& p_a_b);
  static Transform identity() { return Transform(); }
  // From a homogeneous 4x4 matrix [R p; 0 1] (R must be a rotation).
  static Transform from_matrix(const Mat4& M);

  const Quat& rotation() const { return q_; }
  const Vec3& translation() const { return p_; }
  Mat3 rotation_matrix() const { return q_.toRotationMatrix(); }
  Mat4 matrix() const;

  // T_a_c = T_a_b * T_b_c.
  Transform operator*(const Transform& T_b_c) const;
  // T_b_a.
  Transform inverse() const;
  // p_a = T_a_b * p_b.
  Vec3 operator*(const Vec3& p_b) const { return q_ * p_b + p_; }
  // p_a = T_a_b * p_b with Jacobians: d_pa_d_T = [R, -R [p_b]x] (right tangent, (rho, phi)),
  // d_pa_d_pb = R.
  Vec3 act(const Vec3& p_b, Eigen::Matrix<double, 3, 6>* d_pa_d_T = nullptr,
           Mat3* d_pa_d_pb = nullptr) const;

  static Transform exp(const Vec6& xi);
  Vec6 log() const;

 private:
  Quat q_ = Quat::Identity();
  Vec3 p_ = Vec3::Zero();
};

// T (+) xi = T * Exp(xi);  A (-) B = Log(B^-1 * A).
Transform boxplus(const Transform& T, const Vec6& xi);
Vec6 boxminus(const Transform& A, const Transform& B);

}  // namespace kestrel::math
