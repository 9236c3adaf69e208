#include "daemon/control/nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "daemon/control/care.h"

namespace kestrel::control {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Largest accepted CARE residual relative to the largest weight (the solution is computed, not
// hard-coded; a bad one means inconsistent options).
constexpr double kCareRelativeResidual = 1e-8;

double wrap_pi(double angle_rad) {
  const double w = std::remainder(angle_rad, 2.0 * kPi);
  return w >= kPi ? w - 2.0 * kPi : w;
}

bool finite(const ReferencePoint& r) {
  return r.p_w_m.allFinite() && r.v_w_mps.allFinite() && r.a_w_mps2.allFinite() &&
         std::isfinite(r.yaw_rad) && std::isfinite(r.yaw_rate_radps);
}

struct ReferenceSample {
  ControlledStateVector x_ref;
  InputVector u_ref;
};

// x_ref / u_ref at step k: reference position and velocity, feed-forward attitude and inputs
// along the predicted yaw yaw0 + k dt yaw_rate.
ReferenceSample reference_sample(const ReferencePoint& r, double yaw_rad, const ModelParams& p) {
  const FeedForward ff = feed_forward(r.a_w_mps2, r.v_w_mps, yaw_rad, p);
  ReferenceSample s;
  s.x_ref.segment<3>(StateIndex::kPosition) = r.p_w_m;
  s.x_ref.segment<3>(StateIndex::kVelocity) = r.v_w_mps;
  s.x_ref[StateIndex::kRoll] = ff.roll_rad;
  s.x_ref[StateIndex::kPitch] = ff.pitch_rad;
  s.u_ref = ff.u;
  return s;
}

const NmpcOptions& validated(const NmpcOptions& options) {
  options.validate();
  return options;
}

}  // namespace

std::string_view to_string(NmpcStatus status) {
  switch (status) {
    case NmpcStatus::kConverged:
      return "converged";
    case NmpcStatus::kIterationLimit:
      return "iteration_limit";
    case NmpcStatus::kInfeasibleClipped:
      return "infeasible_clipped";
    case NmpcStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

NonlinearMpc::NonlinearMpc(const NmpcOptions& options)
    : options_(validated(options)), qp_(options.horizon_steps) {
  const int N = options_.horizon_steps;
  const double dt = options_.prediction_step_s;
  q_diag_ << options_.position_weight, options_.velocity_weight, options_.attitude_weight;
  r_diag_ = options_.input_weight;

  // Terminal weight: CARE of the translational model linearised at hover (yaw 0; the x and y
  // channels are symmetric up to the small difference of the attitude gains).
  const double g = options_.gravity_mps2;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  A.block<3, 3>(0, 3).setIdentity();
  A(3, 3) = -g * options_.drag_per_thrust_xy.x();
  A(4, 4) = -g * options_.drag_per_thrust_xy.y();
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(6, 3);
  B(3, InputIndex::kPitchCmd) = g * options_.pitch_gain;
  B(4, InputIndex::kRollCmd) = -g * options_.roll_gain;
  B(5, InputIndex::kThrust) = 1.0;
  Eigen::VectorXd q(6);
  q << options_.position_weight, options_.velocity_weight;
  const Eigen::MatrixXd Q = q.asDiagonal();
  const Eigen::MatrixXd R = Eigen::VectorXd(r_diag_).asDiagonal();
  const CareResult care = solve_continuous_are(A, B, Q, R);
  const double weight_scale = std::max(q.maxCoeff(), r_diag_.maxCoeff());
  if (!(care.residual <= kCareRelativeResidual * weight_scale)) {
    throw OptionsError("nmpc: terminal-cost Riccati equation residual " +
                       std::to_string(care.residual) + " too large (check the weights)");
  }
  P_pv_ = care.P;
  P_terminal_.setZero();
  P_terminal_.topLeftCorner<6, 6>() = P_pv_;
  P_terminal_(StateIndex::kRoll, StateIndex::kRoll) = dt * options_.attitude_weight[0];
  P_terminal_(StateIndex::kPitch, StateIndex::kPitch) = dt * options_.attitude_weight[1];

  u_min_ << -options_.roll_max_rad, -options_.pitch_max_rad, options_.thrust_min_mps2;
  u_max_ << options_.roll_max_rad, options_.pitch_max_rad, options_.thrust_max_mps2;

  // The QP's objective phi (1/2 x'Hx form) is the change of J: weights 2 dt Q, 2 dt R, 2 P.
  qp_.state_weight = 2.0 * dt * q_diag_;
  qp_.input_weight = 2.0 * dt * r_diag_;
  qp_.terminal_weight = 2.0 * P_terminal_;

  const auto n = static_cast<std::size_t>(N);
  x_lin_.assign(n + 1, StateVector::Zero());
  u_lin_.assign(n, InputVector::Zero());
  x_ref_.assign(n + 1, ControlledStateVector::Zero());
  u_ref_.assign(n + 1, InputVector::Zero());
  x_pred_.assign(n + 1, StateVector::Zero());
  u_pred_.assign(n, InputVector::Zero());
  u_warm_.assign(n, InputVector::Zero());
  last_command_.thrust_mps2 = g;
}

void NonlinearMpc::reset() { have_warm_start_ = false; }

double NonlinearMpc::yaw_rate_command(double yaw_rad, const ReferencePoint& reference0) const {
  const double rate =
      reference0.yaw_rate_radps + options_.yaw_gain_per_s * wrap_pi(reference0.yaw_rad - yaw_rad);
  return std::clamp(rate, -options_.yaw_rate_limit_radps, options_.yaw_rate_limit_radps);
}

InputVector NonlinearMpc::clip(const InputVector& u) const {
  return u.cwiseMax(u_min_).cwiseMin(u_max_);
}

double NonlinearMpc::stage_cost(const StateVector& x, const InputVector& u,
                                const ControlledStateVector& xr, const InputVector& ur) const {
  const ControlledStateVector e = x.head<kControlledStateDim>() - xr;
  const InputVector eu = u - ur;
  return options_.prediction_step_s *
         (e.dot(q_diag_.cwiseProduct(e)) + eu.dot(r_diag_.cwiseProduct(eu)));
}

double NonlinearMpc::terminal_cost(const StateVector& x, const ControlledStateVector& xr) const {
  const ControlledStateVector e = x.head<kControlledStateDim>() - xr;
  return e.dot(P_terminal_ * e);
}

void NonlinearMpc::build_reference(const StateVector& x0, std::span<const ReferencePoint> reference,
                                   const ModelParams& params,
                                   std::vector<ControlledStateVector>* x_ref,
                                   std::vector<InputVector>* u_ref) const {
  const double dt = options_.prediction_step_s;
  for (int k = 0; k <= options_.horizon_steps; ++k) {
    const double yaw = x0[StateIndex::kYaw] + k * dt * params.yaw_rate_radps;
    const ReferenceSample s = reference_sample(reference[k], yaw, params);
    (*x_ref)[k] = s.x_ref;
    (*u_ref)[k] = s.u_ref;
  }
}

double NonlinearMpc::evaluate_cost(const StateVector& x0, std::span<const InputVector> inputs,
                                   std::span<const ReferencePoint> reference,
                                   const Eigen::Vector3d& external_accel_w_mps2) const {
  const int N = options_.horizon_steps;
  if (static_cast<int>(inputs.size()) != N || static_cast<int>(reference.size()) != N + 1) {
    return std::nan("");
  }
  const ModelParams params = options_.model_params(
      external_accel_w_mps2, yaw_rate_command(x0[StateIndex::kYaw], reference[0]));
  const double dt = options_.prediction_step_s;
  StateVector x = x0;
  double J = 0.0;
  for (int k = 0; k < N; ++k) {
    const ReferenceSample s = reference_sample(
        reference[k], x0[StateIndex::kYaw] + k * dt * params.yaw_rate_radps, params);
    J += stage_cost(x, inputs[k], s.x_ref, s.u_ref);
    x = discrete_step(x, inputs[k], params, dt);
  }
  const ReferenceSample s =
      reference_sample(reference[N], x0[StateIndex::kYaw] + N * dt * params.yaw_rate_radps, params);
  return J + terminal_cost(x, s.x_ref);
}

NmpcResult NonlinearMpc::solve(const StateVector& x0, std::span<const ReferencePoint> reference,
                               const Eigen::Vector3d& external_accel_w_mps2) {
  return solve(x0, reference, external_accel_w_mps2, options_.control_period_s);
}

NmpcResult NonlinearMpc::solve(const StateVector& x0, std::span<const ReferencePoint> reference,
                               const Eigen::Vector3d& external_accel_w_mps2, double since_last_solve_s) {
  const auto t_start = std::chrono::steady_clock::now();
  const int N = options_.horizon_steps;
  const double dt = options_.prediction_step_s;
  NmpcResult res;
  auto finish = [&]() {
    res.solve_time_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::steady_clock::now() - t_start)
                            .count();
    return res;
  };
  auto invalid = [&](std::string_view why) {
    res.status = NmpcStatus::kInvalidInput;
    res.message = why;
    res.command = last_command_;
    res.predicted_states = {};
    res.predicted_inputs = {};
    return finish();
  };
  if (static_cast<int>(reference.size()) != N + 1) {
    return invalid("reference must hold horizon_steps + 1 points");
  }
  if (!x0.allFinite()) return invalid("non-finite state");
  if (!external_accel_w_mps2.allFinite()) return invalid("non-finite external acceleration");
  for (const ReferencePoint& r : reference) {
    if (!finite(r)) return invalid("non-finite reference point");
  }

  const double yaw_rate = yaw_rate_command(x0[StateIndex::kYaw], reference[0]);
  const ModelParams params = options_.model_params(external_accel_w_mps2, yaw_rate);
  build_reference(x0, reference, params, &x_ref_, &u_ref_);

  // Warm start: the previous solution shifted by the time since it (linear interpolation
  // between its knots, the last input held), or the feed-forward inputs.
  if (have_warm_start_) {
    const double elapsed_s = std::isfinite(since_last_solve_s)
                                 ? std::clamp(since_last_solve_s, 0.0, dt)
                                 : options_.control_period_s;
    const double shift = elapsed_s / dt;
    for (int k = 0; k < N; ++k) {
      const double t = k + shift;
      const int i = static_cast<int>(std::floor(t));
      const double f = t - i;
      u_lin_[k] = i >= N - 1 ? u_warm_[N - 1] : ((1.0 - f) * u_warm_[i] + f * u_warm_[i + 1]);
      u_lin_[k] = clip(u_lin_[k]);
    }
  } else {
    for (int k = 0; k < N; ++k) u_lin_[k] = clip(u_ref_[k]);
  }

  // Linearisation along the simulated trajectory and the QP data.
  auto& stages = qp_.stages();
  x_lin_[0] = x0;
  double J = 0.0;
  for (int k = 0; k < N; ++k) {
    RiccatiBoxQp::Stage& s = stages[k];
    x_lin_[k + 1] = discrete_step_controlled(x_lin_[k], u_lin_[k], params, dt, &s.A, &s.B);
    const ControlledStateVector e = x_lin_[k].head<kControlledStateDim>() - x_ref_[k];
    const InputVector eu = u_lin_[k] - u_ref_[k];
    J += dt * (e.dot(q_diag_.cwiseProduct(e)) + eu.dot(r_diag_.cwiseProduct(eu)));
    s.q = qp_.state_weight.cwiseProduct(e);
    s.r = qp_.input_weight.cwiseProduct(eu);
    s.lower = u_min_ - u_lin_[k];
    s.upper = u_max_ - u_lin_[k];
  }
  const ControlledStateVector eN = x_lin_[N].head<kControlledStateDim>() - x_ref_[N];
  J += eN.dot(P_terminal_ * eN);
  qp_.terminal_gradient = qp_.terminal_weight * eN;
  res.cost_at_warm_start = J;

  RiccatiBoxQp::Settings settings;
  settings.max_iterations = options_.max_qp_iterations;
  settings.tolerance = options_.qp_tolerance;
  const RiccatiBoxQp::Info info = qp_.solve(settings);
  res.qp_iterations = info.iterations;
  res.qp_factorizations = info.factorizations;

  if (info.status == RiccatiBoxQp::Status::kNumericalFailure) {
    res.status = NmpcStatus::kInfeasibleClipped;
    res.message = "QP numerical failure: warm-start input clipped to the bounds";
    for (int k = 0; k < N; ++k) u_pred_[k] = u_lin_[k];
    for (int k = 0; k <= N; ++k) x_pred_[k] = x_lin_[k];
    res.cost_predicted = J;
    have_warm_start_ = false;
  } else {
    res.status = info.status == RiccatiBoxQp::Status::kConverged ? NmpcStatus::kConverged
                                                                 : NmpcStatus::kIterationLimit;
    const auto& du = qp_.du();
    const auto& dx = qp_.dx();
    for (int k = 0; k < N; ++k) {
      u_pred_[k] = clip(u_lin_[k] + du[k]);
      u_warm_[k] = u_pred_[k];
    }
    for (int k = 0; k <= N; ++k) {
      x_pred_[k] = x_lin_[k];
      x_pred_[k].head<kControlledStateDim>() += dx[k];
    }
    res.cost_predicted = J + info.objective;
    res.active_bounds = info.active_bounds;
    have_warm_start_ = true;
  }
  res.command.roll_cmd_rad = u_pred_[0][InputIndex::kRollCmd];
  res.command.pitch_cmd_rad = u_pred_[0][InputIndex::kPitchCmd];
  res.command.thrust_mps2 = u_pred_[0][InputIndex::kThrust];
  res.command.yaw_rate_cmd_radps = yaw_rate;
  last_command_ = res.command;
  res.predicted_states = std::span<const StateVector>(x_pred_);
  res.predicted_inputs = std::span<const InputVector>(u_pred_);
  return finish();
}

}  // namespace kestrel::control
