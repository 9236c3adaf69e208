// Nonlinear model predictive position controller (Sa et al. 2018, Sec. V-B, eqs. 1-6; Kamel et
// al. 2016), solved by a real-time iteration (RTI) SQP: one Gauss-Newton step per control step.
//
// Problem (discretised eq. 1), N steps of dt, over the model of nmpc_model.h:
//   J = sum_{k=0}^{N-1} dt [ e_k' Q e_k + (u_k - u_ref_k)' R (u_k - u_ref_k) ] + e_N' P e_N,
//   e_k = x_k[0:8] - x_ref_k[0:8]  (position, velocity, roll, pitch; yaw is not weighted),
//   x_{k+1} = RK4(x_k, u_k, dt),  x_0 = measured state,
//   roll/pitch_cmd in [-max, max],  T in [T_min, T_max].
// x_ref: the reference positions and velocities, and the feed-forward roll and pitch that make
// the model follow the reference acceleration; u_ref: the feed-forward commands (feed_forward()
// of nmpc_model.h, with the estimated F_ext and the predicted yaw).
// P: on (p, v) the stabilising solution of the continuous-time algebraic Riccati equation of the
// translational model linearised at hover,
//   d/dt (p, v) = [0 I; 0 -g Kd] (p, v) + [0; B_v] (roll_cmd, pitch_cmd, T - g),
//   B_v = [0 g k_pitch 0; -g k_roll 0 0; 0 0 1],
// with weights Q_pv and R (computed at construction); on roll/pitch dt * Q_att.
// Yaw: yaw_rate = clamp(yaw_rate_ref + K_yaw wrap(yaw_ref - yaw), +-limit), held constant over
// the horizon (eq. 6) and sent with the command.
//
// Each solve(): shift the previous input trajectory by control_period_s (or the time since the
// previous solve, when given; warm start; the
// feed-forward inputs when there is none), simulate the model from the measured state with RK4
// and its sensitivities (linearisation), build the QP in the input deviations and solve it with
// RiccatiBoxQp (structure-exploiting, box constraints), return the first input. No I/O, no
// threads, no allocation after construction.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "daemon/control/nmpc_model.h"
#include "daemon/control/nmpc_options.h"
#include "daemon/control/riccati_box_qp.h"

namespace kestrel::control {

// One point of the reference trajectory, in W, at t0 + k dt (k = 0..N).
struct ReferencePoint {
  Eigen::Vector3d p_w_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_w_mps2 = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;  // feed-forward of the yaw loop (used at k = 0)
};

// The command to the autopilot (to be mapped to the N1 setpoint by the driver).
struct NmpcCommand {
  double roll_cmd_rad = 0.0;
  double pitch_cmd_rad = 0.0;
  double thrust_mps2 = 0.0;  // thrust force / mass
  double yaw_rate_cmd_radps = 0.0;
};

enum class NmpcStatus {
  kConverged,          // the QP of this RTI step converged
  kIterationLimit,     // the QP hit its iteration limit; its last (feasible) iterate is used
  kInfeasibleClipped,  // numerical failure in the QP: the warm-start input, clipped to the
                       // bounds, is returned and the warm start is dropped
  kInvalidInput,       // non-finite state / reference / F_ext or a reference of the wrong
                       // length: the previous command (hover thrust if none) is returned
};
std::string_view to_string(NmpcStatus status);

struct NmpcResult {
  NmpcCommand command;
  NmpcStatus status = NmpcStatus::kInvalidInput;
  std::string_view message;  // empty, or what was wrong (kInvalidInput, kInfeasibleClipped)
  int qp_iterations = 0;
  int qp_factorizations = 0;
  int active_bounds = 0;            // input components at a bound in the predicted inputs
  double cost_at_warm_start = 0.0;  // J of the linearisation trajectory (the shifted inputs)
  double cost_predicted = 0.0;      // J of the Gauss-Newton model after the step
  int64_t solve_time_ns = 0;        // wall time of solve(), steady clock
  // The predicted trajectory of the linearised model, x_0..x_N and u_0..u_{N-1}; views into
  // the controller, valid until the next solve() or reset().
  std::span<const StateVector> predicted_states;
  std::span<const InputVector> predicted_inputs;
};

class NonlinearMpc {
 public:
  // Validates the options (OptionsError) and solves the terminal-cost Riccati equation.
  explicit NonlinearMpc(const NmpcOptions& options);

  // One RTI step. x0: the measured state (p_w, v_w, roll, pitch, yaw); reference: N + 1 points;
  // external_accel_w_mps2: F_ext / m from the disturbance observer.
  NmpcResult solve(const StateVector& x0, std::span<const ReferencePoint> reference,
                   const Eigen::Vector3d& external_accel_w_mps2);
  // The same when the steps are not control_period_s apart (a step on a fresh camera pose
  // between the periodic ones): the warm start is shifted by since_last_solve_s, clamped to
  // [0, prediction_step_s].
  NmpcResult solve(const StateVector& x0, std::span<const ReferencePoint> reference,
                   const Eigen::Vector3d& external_accel_w_mps2, double since_last_solve_s);

  // Forget the warm start (the next solve starts from the feed-forward inputs).
  void reset();

  const NmpcOptions& options() const { return options_; }
  int horizon() const { return options_.horizon_steps; }
  // P of the (p, v) block (6x6), the continuous-time cost-to-go of the translational model.
  const Eigen::Matrix<double, 6, 6>& translational_terminal_weight() const { return P_pv_; }
  // The full terminal weight on the controlled states (8x8).
  const ControlledStateMatrix& terminal_weight() const { return P_terminal_; }
  // The separate yaw loop: the yaw-rate command for a measured yaw and the reference point 0.
  double yaw_rate_command(double yaw_rad, const ReferencePoint& reference0) const;
  // J of the nonlinear model (RK4) for an input sequence of N inputs, with the same reference
  // and yaw handling as solve() (for tests and diagnostics; allocates nothing).
  double evaluate_cost(const StateVector& x0, std::span<const InputVector> inputs,
                       std::span<const ReferencePoint> reference,
                       const Eigen::Vector3d& external_accel_w_mps2) const;

 private:
  // x_ref_k (controlled part) and u_ref_k for k = 0..N along the predicted yaw.
  void build_reference(const StateVector& x0, std::span<const ReferencePoint> reference,
                       const ModelParams& params, std::vector<ControlledStateVector>* x_ref,
                       std::vector<InputVector>* u_ref) const;
  double stage_cost(const StateVector& x, const InputVector& u, const ControlledStateVector& xr,
                    const InputVector& ur) const;
  double terminal_cost(const StateVector& x, const ControlledStateVector& xr) const;
  InputVector clip(const InputVector& u) const;

  NmpcOptions options_;
  ControlledStateVector q_diag_;  // Q (diagonal), yaw excluded
  InputVector r_diag_;
  Eigen::Matrix<double, 6, 6> P_pv_;
  ControlledStateMatrix P_terminal_;
  InputVector u_min_, u_max_;

  RiccatiBoxQp qp_;
  std::vector<StateVector> x_lin_;            // N + 1, linearisation trajectory
  std::vector<InputVector> u_lin_;            // N
  std::vector<ControlledStateVector> x_ref_;  // N + 1
  std::vector<InputVector> u_ref_;            // N + 1
  std::vector<StateVector> x_pred_;           // N + 1
  std::vector<InputVector> u_pred_;           // N
  std::vector<InputVector> u_warm_;           // N, the previous solution
  bool have_warm_start_ = false;
  NmpcCommand last_command_;
};

}  // namespace kestrel::control
