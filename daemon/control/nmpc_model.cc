#include "daemon/control/nmpc_model.h"

#include <cmath>

#include "daemon/control/thrust_direction.h"

namespace kestrel::control {
namespace {

using Index = StateIndex;

// The model's Jacobians at one point, kept in the few numbers that are not structural zeros.
struct Linearization {
  double thrust_mps2 = 0.0;
  ThrustDirection dir;
  Eigen::Vector3d drag_w;  // Kd v
};

StateVector dynamics_at(const StateVector& x, const InputVector& u, const ModelParams& p,
                        Linearization* lin) {
  const double thrust = u[InputIndex::kThrust];
  const ThrustDirection dir =
      thrust_direction(x[Index::kRoll], x[Index::kPitch], x[Index::kYaw], lin != nullptr);
  const Eigen::Vector3d v = x.segment<3>(Index::kVelocity);
  const Eigen::Vector3d drag(p.drag_per_thrust_xy.x() * v.x(), p.drag_per_thrust_xy.y() * v.y(),
                             0.0);
  StateVector xdot;
  xdot.segment<3>(Index::kPosition) = v;
  xdot.segment<3>(Index::kVelocity) = thrust * (dir.z_w - drag) + p.external_accel_w_mps2 +
                                      Eigen::Vector3d(0.0, 0.0, -p.gravity_mps2);
  xdot[Index::kRoll] =
      (p.roll_gain * u[InputIndex::kRollCmd] - x[Index::kRoll]) / p.roll_time_constant_s;
  xdot[Index::kPitch] =
      (p.pitch_gain * u[InputIndex::kPitchCmd] - x[Index::kPitch]) / p.pitch_time_constant_s;
  xdot[Index::kYaw] = p.yaw_rate_radps;
  if (lin != nullptr) {
    lin->thrust_mps2 = thrust;
    lin->dir = dir;
    lin->drag_w = drag;
  }
  return xdot;
}

// out = [A B] * [S; 0 I] restricted to the first NX states, i.e. the stage derivative
// d xdot / d(x0, u) = A S_x + [0 B] for a sensitivity S = d x_stage / d(x0[0:NX], u). A is
// applied by its structure (p' = v; v' couples v diagonally and the angles; the angle rows are
// diagonal), about 15 flops per column instead of a dense NX x NX product.
template <int NX>
void stage_sensitivity(const Linearization& lin, const ModelParams& p,
                       const Eigen::Matrix<double, NX, NX + kInputDim>& S,
                       Eigen::Matrix<double, NX, NX + kInputDim>* out) {
  static_assert(NX == kStateDim || NX == kControlledStateDim);
  auto& K = *out;
  const double T = lin.thrust_mps2;
  K.template middleRows<3>(Index::kPosition) = S.template middleRows<3>(Index::kVelocity);
  for (int i = 0; i < 3; ++i) {
    const double kd = i < 2 ? p.drag_per_thrust_xy[i] : 0.0;
    K.row(Index::kVelocity + i) = (-T * kd) * S.row(Index::kVelocity + i) +
                                  (T * lin.dir.dz_droll[i]) * S.row(Index::kRoll) +
                                  (T * lin.dir.dz_dpitch[i]) * S.row(Index::kPitch);
    if constexpr (NX == kStateDim) {
      K.row(Index::kVelocity + i) += (T * lin.dir.dz_dyaw[i]) * S.row(Index::kYaw);
    }
  }
  K.row(Index::kRoll) = (-1.0 / p.roll_time_constant_s) * S.row(Index::kRoll);
  K.row(Index::kPitch) = (-1.0 / p.pitch_time_constant_s) * S.row(Index::kPitch);
  if constexpr (NX == kStateDim) K.row(Index::kYaw).setZero();
  // + [0 B]
  K.template block<3, 1>(Index::kVelocity, NX + InputIndex::kThrust) += lin.dir.z_w - lin.drag_w;
  K(Index::kRoll, NX + InputIndex::kRollCmd) += p.roll_gain / p.roll_time_constant_s;
  K(Index::kPitch, NX + InputIndex::kPitchCmd) += p.pitch_gain / p.pitch_time_constant_s;
}

// One RK4 step; when S_out is given, also d x_next[0:NX] / d (x[0:NX], u).
template <int NX>
StateVector rk4(const StateVector& x, const InputVector& u, const ModelParams& p, double h,
                Eigen::Matrix<double, NX, NX + kInputDim>* S_out) {
  using Sens = Eigen::Matrix<double, NX, NX + kInputDim>;
  if (S_out == nullptr) {
    const StateVector k1 = dynamics_at(x, u, p, nullptr);
    const StateVector k2 = dynamics_at(x + 0.5 * h * k1, u, p, nullptr);
    const StateVector k3 = dynamics_at(x + 0.5 * h * k2, u, p, nullptr);
    const StateVector k4 = dynamics_at(x + h * k3, u, p, nullptr);
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  Sens S0 = Sens::Zero();
  S0.template leftCols<NX>().setIdentity();
  Linearization lin;
  Sens K1, K2, K3, K4, Si;
  const StateVector k1 = dynamics_at(x, u, p, &lin);
  stage_sensitivity<NX>(lin, p, S0, &K1);
  const StateVector k2 = dynamics_at(x + 0.5 * h * k1, u, p, &lin);
  Si = S0 + (0.5 * h) * K1;
  stage_sensitivity<NX>(lin, p, Si, &K2);
  const StateVector k3 = dynamics_at(x + 0.5 * h * k2, u, p, &lin);
  Si = S0 + (0.5 * h) * K2;
  stage_sensitivity<NX>(lin, p, Si, &K3);
  const StateVector k4 = dynamics_at(x + h * k3, u, p, &lin);
  Si = S0 + h * K3;
  stage_sensitivity<NX>(lin, p, Si, &K4);
  *S_out = S0 + (h / 6.0) * (K1 + 2.0 * K2 + 2.0 * K3 + K4);
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace

StateVector continuous_dynamics(const StateVector& x, const InputVector& u, const ModelParams& p,
                                StateMatrix* A, InputMatrix* B) {
  if (A == nullptr && B == nullptr) return dynamics_at(x, u, p, nullptr);
  Linearization lin;
  const StateVector xdot = dynamics_at(x, u, p, &lin);
  using Sens = Eigen::Matrix<double, kStateDim, kStateDim + kInputDim>;
  Sens S = Sens::Zero();
  S.leftCols<kStateDim>().setIdentity();
  Sens AB;
  stage_sensitivity<kStateDim>(lin, p, S, &AB);
  if (A != nullptr) *A = AB.leftCols<kStateDim>();
  if (B != nullptr) *B = AB.rightCols<kInputDim>();
  return xdot;
}

StateVector discrete_step(const StateVector& x, const InputVector& u, const ModelParams& p,
                          double dt_s, StateMatrix* Phi, InputMatrix* Gamma) {
  if (Phi == nullptr && Gamma == nullptr) return rk4<kStateDim>(x, u, p, dt_s, nullptr);
  Eigen::Matrix<double, kStateDim, kStateDim + kInputDim> S;
  const StateVector next = rk4<kStateDim>(x, u, p, dt_s, &S);
  if (Phi != nullptr) *Phi = S.leftCols<kStateDim>();
  if (Gamma != nullptr) *Gamma = S.rightCols<kInputDim>();
  return next;
}

StateVector discrete_step_controlled(const StateVector& x, const InputVector& u,
                                     const ModelParams& p, double dt_s, ControlledStateMatrix* Phi8,
                                     ControlledInputMatrix* Gamma8) {
  if (Phi8 == nullptr && Gamma8 == nullptr) return rk4<kControlledStateDim>(x, u, p, dt_s, nullptr);
  Eigen::Matrix<double, kControlledStateDim, kControlledStateDim + kInputDim> S;
  const StateVector next = rk4<kControlledStateDim>(x, u, p, dt_s, &S);
  if (Phi8 != nullptr) *Phi8 = S.leftCols<kControlledStateDim>();
  if (Gamma8 != nullptr) *Gamma8 = S.rightCols<kInputDim>();
  return next;
}

FeedForward feed_forward(const Eigen::Vector3d& a_w_mps2, const Eigen::Vector3d& v_w_mps,
                         double yaw_rad, const ModelParams& p) {
  FeedForward ff;
  const Eigen::Vector3d t =
      a_w_mps2 + Eigen::Vector3d(0.0, 0.0, p.gravity_mps2) - p.external_accel_w_mps2;
  const Eigen::Vector3d d(p.drag_per_thrust_xy.x() * v_w_mps.x(),
                          p.drag_per_thrust_xy.y() * v_w_mps.y(), 0.0);
  const double tt = t.squaredNorm();
  constexpr double kMinThrustSq = 1e-12;  // (m/s^2)^2: below this the direction is undefined
  if (tt < kMinThrustSq) return ff;
  // |t s + d|^2 = 1 with s = 1/T:  tt s^2 + 2 (t.d) s + (|d|^2 - 1) = 0, positive root.
  const double td = t.dot(d);
  const double disc = td * td - tt * (d.squaredNorm() - 1.0);
  if (disc < 0.0) return ff;  // |d| > 1: drag larger than any thrust can balance (v ~ 100 m/s)
  const double s = (-td + std::sqrt(disc)) / tt;
  if (!(s > 0.0)) return ff;
  const Eigen::Vector3d z_w = t * s + d;
  // Into the yaw frame: z_y = Rz(-yaw) z_w = (cos(roll) sin(pitch), -sin(roll), cos(pitch)
  // cos(roll)).
  const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
  const double zx = cy * z_w.x() + sy * z_w.y();
  const double zy = -sy * z_w.x() + cy * z_w.y();
  const double zz = z_w.z();
  ff.roll_rad = std::atan2(-zy, std::sqrt(zx * zx + zz * zz));
  ff.pitch_rad = std::atan2(zx, zz);
  ff.u[InputIndex::kRollCmd] = ff.roll_rad / p.roll_gain;
  ff.u[InputIndex::kPitchCmd] = ff.pitch_rad / p.pitch_gain;
  ff.u[InputIndex::kThrust] = 1.0 / s;
  return ff;
}

}  // namespace kestrel::control
