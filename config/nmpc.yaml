# Nonlinear MPC position controller (daemon/control/nmpc.h), the flown system's values:
# ../shared/data/calib/zr300_raven/nonlinear_mpc_50hz.yaml (mav_control_rw, vehicle "raven")
# and ../shared/docs/vehicle-and-sensor-facts.md. Unknown keys are errors.
horizon_steps: 20          # N
prediction_step_s: 0.1     # prediction_sampling_time
control_period_s: 0.02     # sampling_time: 50 Hz
gravity_mps2: 9.81

model:                     # first-order attitude response of the N1 autopilot
  roll_time_constant_s: 0.253
  pitch_time_constant_s: 0.267
  roll_gain: 1.101
  pitch_gain: 1.097
  drag_per_thrust_xy: [0.01, 0.01]   # linear_drag_coefficients (z: 0)

weights:                   # q_x.., q_vx.., q_roll/q_pitch, r_roll/r_pitch/r_thrust
  position: [25, 25, 70]
  velocity: [7, 7, 18]
  attitude: [30, 30]
  input: [105, 105, 1]

bounds:
  roll_max_deg: 28
  pitch_max_deg: 28
  thrust_min_mps2: 5
  thrust_max_mps2: 20

yaw:                       # separate proportional yaw loop
  gain_per_s: 1.8          # K_yaw
  rate_limit_radps: 1.5

solver:
  max_qp_iterations: 20
  qp_tolerance: 1.0e-9
