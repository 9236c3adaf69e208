// The prediction model of the nonlinear MPC: the paper's eqs. (2)-(6) (Sa et al. 2018, Sec. V-B;
// Kamel et al. 2016), per unit mass, in the world frame W (z up).
//
//   state  x = (p_w [m] (3), v_w [m/s] (3), roll [rad], pitch [rad], yaw [rad])
//   input  u = (roll_cmd [rad], pitch_cmd [rad], thrust T [m/s^2] = thrust force / mass)
//
//   p'     = v
//   v'     = T z_w_b(roll, pitch, yaw) - T diag(kd_x, kd_y, 0) v + F_ext + (0, 0, -g)
//   roll'  = (k_roll  roll_cmd  - roll ) / tau_roll
//   pitch' = (k_pitch pitch_cmd - pitch) / tau_pitch
//   yaw'   = yaw_rate          (the yaw-rate command, held constant over the horizon, eq. 6)
//
// z_w_b is the body z-axis in W (thrust_direction.h), F_ext [m/s^2] the external acceleration
// estimated by the disturbance observer (the paper's F_ext / m).
//
// Jacobians are optional outputs beside the functions (nullptr: not computed). The discrete
// model is one classic Runge-Kutta-4 step with its sensitivities propagated through the stages
// (the "internal numerical differentiation" of the integrator, exact for the RK4 map).
#pragma once

#include <Eigen/Core>

namespace kestrel::control {

// Offsets into the state and input vectors (one table instead of scattered indices).
struct StateIndex {
  static constexpr int kPosition = 0;  // p_w (3)
  static constexpr int kVelocity = 3;  // v_w (3)
  static constexpr int kRoll = 6;
  static constexpr int kPitch = 7;
  static constexpr int kYaw = 8;
};
struct InputIndex {
  static constexpr int kRollCmd = 0;
  static constexpr int kPitchCmd = 1;
  static constexpr int kThrust = 2;
};

inline constexpr int kStateDim = 9;
inline constexpr int kInputDim = 3;
// The states the inputs can influence: all but yaw. The QP works on these (yaw follows the
// separate yaw-rate loop and its deviation in the linearised problem is identically zero).
inline constexpr int kControlledStateDim = 8;

using StateVector = Eigen::Matrix<double, kStateDim, 1>;
using InputVector = Eigen::Matrix<double, kInputDim, 1>;
using StateMatrix = Eigen::Matrix<double, kStateDim, kStateDim>;
using InputMatrix = Eigen::Matrix<double, kStateDim, kInputDim>;
using ControlledStateVector = Eigen::Matrix<double, kControlledStateDim, 1>;
using ControlledStateMatrix = Eigen::Matrix<double, kControlledStateDim, kControlledStateDim>;
using ControlledInputMatrix = Eigen::Matrix<double, kControlledStateDim, kInputDim>;

// Model parameters (identified values are the defaults of NmpcOptions).
struct ModelParams {
  double roll_time_constant_s = 0.253;
  double pitch_time_constant_s = 0.267;
  double roll_gain = 1.101;                        // steady-state roll / roll_cmd
  double pitch_gain = 1.097;                       // steady-state pitch / pitch_cmd
  Eigen::Vector2d drag_per_thrust_xy{0.01, 0.01};  // kd_x, kd_y [1/m]: drag accel = T kd v
  double gravity_mps2 = 9.81;
  Eigen::Vector3d external_accel_w_mps2 = Eigen::Vector3d::Zero();  // F_ext / m
  double yaw_rate_radps = 0.0;                                      // eq. (6), held constant
};

// x' = f(x, u); A = df/dx (9x9), B = df/du (9x3).
StateVector continuous_dynamics(const StateVector& x, const InputVector& u, const ModelParams& p,
                                StateMatrix* A = nullptr, InputMatrix* B = nullptr);

// x_next = RK4(x, u, dt) with u held over the step; Phi = dx_next/dx, Gamma = dx_next/du.
StateVector discrete_step(const StateVector& x, const InputVector& u, const ModelParams& p,
                          double dt_s, StateMatrix* Phi = nullptr, InputMatrix* Gamma = nullptr);

// The same RK4 step with the sensitivities of the controlled states (all but yaw) only:
// Phi8 = d x_next[0:8] / d x[0:8], Gamma8 = d x_next[0:8] / du (the top-left blocks of
// discrete_step's Phi and Gamma). This is what the MPC's QP uses; it is cheaper.
StateVector discrete_step_controlled(const StateVector& x, const InputVector& u,
                                     const ModelParams& p, double dt_s, ControlledStateMatrix* Phi8,
                                     ControlledInputMatrix* Gamma8);

// Steady attitude and thrust that make the model follow an acceleration: the roll and pitch
// (and the commands that hold them, angle / gain) and the thrust T such that, at velocity v_w and
// with the model's F_ext,
//   T z_w_b(roll, pitch, yaw) - T Kd v_w + F_ext - g e3 = a_w.
// Solved in closed form: with t = a_w + g e3 - F_ext and d = Kd v_w, z = t / T + d must be a unit
// vector, a quadratic in 1 / T. A degenerate request (|t| ~ 0, free fall) gives T = 0 and level
// attitude.
struct FeedForward {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  InputVector u = InputVector::Zero();  // (roll_cmd, pitch_cmd, T)
};
FeedForward feed_forward(const Eigen::Vector3d& a_w_mps2, const Eigen::Vector3d& v_w_mps,
                         double yaw_rad, const ModelParams& p);

}  // namespace kestrel::control
