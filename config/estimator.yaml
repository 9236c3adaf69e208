# kestreld's estimator (daemon/estimation/estimator.h): start-up and health of VIO + fusion.
# Every key is optional (these are the defaults but start_camera_depth_m, 0 = off by default,
# anchor_tilt_from_autopilot, false by default, vio_tilt_from_autopilot_rad, 0 = off by default, and
# output_pending_poses, false by default);
# unknown keys are errors.
static:                      # the VI-sensor IMU must be still before the VIO starts
  window_s: 1.0              # [s] this long
  block_s: 0.1               # [s] means over blocks this long are compared (vibration averages out)
  gyro_radps: 0.03           # [rad/s] max |block mean - window mean| of the gyroscope
  accel_mps2: 0.3            # [m/s^2] max |block mean - window mean| of the accelerometer
health:                      # "tracking" (take-off allowed) needs all of these
  min_tracked_features: 8    # features used in the last VIO update
  max_pose_age_s: 0.2        # [s] the last applied VIO pose, against the newest autopilot IMU sample
  max_recent_nis: 60.0       # fusion's recent NIS (6 dof: 6 when consistent)
initial_p_w_b_m: [0.0, 0.0, 0.0]  # [m] the body in the world at start-up (the take-off point)
body_imu_buffer: 100         # autopilot IMU samples kept until the fusion starts (2 s at 50 Hz)
start_camera_depth_m: 0.106  # [m] the ground below the camera at start-up, on the legs (M100 + ZR300,
                             # vehicle-and-sensor facts): the VIO's first features start there (0: off)
anchor_tilt_from_autopilot: true  # the odometry frame's tilt from the autopilot's attitude at the first
                             # VIO pose (MSF: q_wv from the core IMU's gravity), not from the VI
                             # sensor's uncalibrated accelerometer (false: o gravity-aligned by the VIO)
vio_tilt_from_autopilot_rad: 0.003  # [rad] the autopilot's attitude at the VIO's first pose as a
                             # measurement of the VIO's tilt with this std (0.17 deg), before the anchor:
                             # corrects the VIO's tilt and, through their correlation, its horizontal
                             # accelerometer bias (0: off; with the anchor alone the VIO learnt part of
                             # that bias in flight and tilted against the anchored frame: campaign seed 1
                             # indoor hover estimated pitch 0.113 -> 0.053 deg, fan 0.229 -> 0.131;
                             # 0.002 rad: 0.042 / 0.088 but the fan hover's z 7.3 mm; 0.005: 0.073 / 0.185).
                             # Only for a VIO set with initialisation.tilt_from_gravity (indoors).
output_pending_poses: true   # the fused state handed out already holds a VIO pose later than the newest
                             # autopilot IMU sample (that sample held to the pose's time), so the
                             # controller steps on it at once instead of at the next sample (<= 20 ms)
