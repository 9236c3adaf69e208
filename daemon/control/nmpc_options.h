// Options of the nonlinear MPC. Defaults are the flown system's (raven, mav_control_rw
// nonlinear_mpc_50hz.yaml; ../shared/docs/vehicle-and-sensor-facts.md); config/nmpc.yaml holds
// the same values in the file format below.
#pragma once

#include <string>

#include <Eigen/Core>

#include "common/config/config.h"
#include "common/config/writer.h"
#include "daemon/control/nmpc_model.h"
#include "daemon/control/options_error.h"

namespace kestrel::control {

struct NmpcOptions {
  // Horizon and rates.
  int horizon_steps = 20;          // N
  double prediction_step_s = 0.1;  // dt of the prediction model
  double control_period_s = 0.02;  // 50 Hz: the warm start is shifted by this much per solve
  double gravity_mps2 = 9.81;

  // Model (first-order attitude response of the N1 autopilot, drag per unit thrust).
  double roll_time_constant_s = 0.253;
  double pitch_time_constant_s = 0.267;
  double roll_gain = 1.101;
  double pitch_gain = 1.097;
  Eigen::Vector2d drag_per_thrust_xy{0.01, 0.01};  // [1/m]

  // Weights of the cost (eq. 1): stage state error (position [1/m^2 s], velocity, roll/pitch),
  // input error (roll_cmd, pitch_cmd, thrust). The stage cost is integrated over each prediction
  // step (x dt), so that it is on the scale of the terminal cost, the continuous-time
  // cost-to-go from the Riccati equation of the linearised translational model.
  Eigen::Vector3d position_weight{25.0, 25.0, 70.0};
  Eigen::Vector3d velocity_weight{7.0, 7.0, 18.0};
  Eigen::Vector2d attitude_weight{30.0, 30.0};
  Eigen::Vector3d input_weight{105.0, 105.0, 1.0};

  // Input bounds (U_C of eq. 1).
  double roll_max_rad = 28.0 * 3.14159265358979323846 / 180.0;
  double pitch_max_rad = 28.0 * 3.14159265358979323846 / 180.0;
  double thrust_min_mps2 = 5.0;
  double thrust_max_mps2 = 20.0;

  // Separate proportional yaw loop: yaw_rate = clamp(yaw_rate_ref + K (yaw_ref - yaw)).
  double yaw_gain_per_s = 1.8;
  double yaw_rate_limit_radps = 1.5;

  // QP (real-time iteration: one Gauss-Newton step per control step).
  int max_qp_iterations = 20;
  double qp_tolerance = 1e-9;  // relative projected-gradient tolerance

  // Throws OptionsError naming the first bad field.
  void validate() const;
  // From / to the file format below (config::Reader / config::Writer of common/config). load()
  // checks each value's range (config::Error with file:line:column: key.path) and then
  // validate()s the whole (cross-field errors as config::Error at the map).
  static NmpcOptions load(config::Reader r);
  void save(config::Writer w) const;
  // The effective configuration in the file format (YAML), for logs.
  std::string to_yaml() const { return config::to_yaml(*this); }
  // The model parameters for an external acceleration and a yaw rate.
  ModelParams model_params(const Eigen::Vector3d& external_accel_w_mps2 = Eigen::Vector3d::Zero(),
                           double yaw_rate_radps = 0.0) const;
};

// File format (all keys optional, unknown keys are errors; angles in degrees where named _deg):
//   horizon_steps: 20
//   prediction_step_s: 0.1
//   control_period_s: 0.02
//   gravity_mps2: 9.81
//   model:   {roll_time_constant_s, pitch_time_constant_s, roll_gain, pitch_gain,
//             drag_per_thrust_xy: [kx, ky]}
//   weights: {position: [x, y, z], velocity: [x, y, z], attitude: [roll, pitch],
//             input: [roll_cmd, pitch_cmd, thrust]}
//   bounds:  {roll_max_deg, pitch_max_deg, thrust_min_mps2, thrust_max_mps2}
//   yaw:     {gain_per_s, rate_limit_radps}
//   solver:  {max_qp_iterations, qp_tolerance}
// The result is validated; unknown keys are errors. Errors (config::Error) name the file, line,
// column and key path.
NmpcOptions load_nmpc_options(const std::string& path);
NmpcOptions parse_nmpc_options(const std::string& yaml_text,
                               const std::string& source_name = "<nmpc options>");

}  // namespace kestrel::control
