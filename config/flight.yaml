# Position-control stage of kestreld (daemon/flight/flight_options.h). Unknown keys are errors.
odometry_timeout_s: 0.1      # older odometry is lost: the autopilot's hold takes over
step_on_new_pose: true       # a fused camera pose runs a control step and sends its setpoint at once
goto:                        # minimum-snap goto trajectory, then a hold at the goal
  max_speed_mps: 1.0
  max_accel_mps2: 1.0
  max_yaw_rate_radps: 0.8
  position_tolerance_m: 0.1  # done within this for settle_s
  yaw_tolerance_deg: 5.0
  settle_s: 1.0
geofence:                    # world frame, origin = take-off point; goals outside are rejected
  min_height_m: 0.3
  max_height_m: 10.0
  max_distance_m: 30.0
