# kestrel-sim flavour of config/fusion.yaml (kestreld --odometry vio in simulation): the VIO pose
# is stamped with its exposure time on the daemon clock, the N1 IMU on arrival (lockstep: no
# clock offset), so delay_s is 0; T_b_v is always the VI calibration's (zr300_sim.yaml).
# Sensor fusion (error-state EKF, daemon/fusion/fusion.h): the autopilot IMU (50 Hz) propagates,
# the VIO pose T_o_v (30 Hz) updates. Values are the flown system's MSF pose-sensor settings:
# ../shared/data/calib/zr300_raven/msf_parameters_raven_realsense-2017-05-11-18-42-09.yaml
# (ethz-asl/mav_dji_ros_interface, cfg/raven) and ../shared/docs/vehicle-and-sensor-facts.md.
# Every key is optional (the defaults are these values); unknown keys are errors.
# Frames: w world (z up), b body (FLU, the autopilot IMU), o the VIO odometry frame, v the pose
# sensor (VI-sensor IMU). Quaternions are written [x, y, z, w] (key q_xyzw), Hamilton.
gravity_mps2: 9.81               # |g| [m/s^2]; g_w = (0, 0, -gravity_mps2)

imu:                             # continuous-time noise of the autopilot IMU (MSF core_noise_*)
  accel_noise_mps2_sqrthz: 0.083               # accelerometer white noise [m/s^2/sqrt(Hz)]   (core_noise_acc)
  accel_bias_random_walk_mps3_sqrthz: 5.0e-5   # accelerometer bias random walk [m/s^3/sqrt(Hz)] (core_noise_accbias)
  gyro_noise_radps_sqrthz: 0.0013              # gyro white noise [rad/s/sqrt(Hz)]            (core_noise_gyr)
  gyro_bias_random_walk_radps2_sqrthz: 1.3e-6  # gyro bias random walk [rad/s^2/sqrt(Hz)]     (core_noise_gyrbias)
  max_gap_s: 0.1                 # [s] a longer gap between samples resets the filter (re-init from the next pose)
  max_accel_mps2: 160.0          # [m/s^2] |specific force| above this: sample rejected (invalid)
  max_gyro_radps: 35.0           # [rad/s] |rate| above this: sample rejected (invalid)

pose_sensor:                     # the VIO pose T_o_v
  delay_s: 0.0                   # [s] a pose stamped t belongs to IMU time t - delay_s
  position_noise_m: 0.02         # [m] std dev per axis
  attitude_noise_rad: 0.09       # [rad] std dev per axis (the flown MSF's pose_noise_meas_q; 0.02 let the
                                 # VIO's hover tilt wander through: campaign seeds 1-3, hover)
  use_measurement_covariance: false  # true: use each pose's covariance (MSF pose_use_fixed_covariance: true)
  max_age_s: 0.5                 # [s] poses older than the newest IMU sample by more: rejected (too old)
  max_ahead_s: 0.1               # [s] poses later than the newest IMU sample wait for it, up to this far
  max_pending_measurements: 8    # poses that may wait for the IMU at once
  gate:
    enabled: true                # Mahalanobis gating of each pose
    nis_threshold: 22.458        # NIS (6 dof) above this: rejected; chi2(6) 99.9 % quantile
    max_consecutive_rejections: 30   # then re-initialise from the next pose (0: never)

extrinsics:
  T_b_v:                         # pose sensor in body (MSF pose_sensor/init/q_ic, p_ic)
    q_xyzw: [0.704754446355, -0.708229159884, -0.0267591331242, 0.0318837925519]
    p_m: [0.0312049862392, 0.0639849685927, -0.0618914813697]   # [m]
    estimate: fixed              # fixed | full (MSF pose_fixed_q_ic / p_ic: true)
    position_sigma_m: 0.02       # [m] prior std dev per axis when estimated
    attitude_sigma_rad: 0.02     # [rad] prior std dev per axis when estimated
    position_random_walk_m_sqrts: 0.0      # [m/sqrt(s)] (MSF pose_noise_p_ic)
    attitude_random_walk_rad_sqrts: 0.0    # [rad/sqrt(s)] (MSF pose_noise_q_ic)
  T_w_o:                         # VIO odometry frame in world (MSF q_wv, p_wv)
    q_xyzw: [0.0, 0.0, 0.0, 1.0]
    p_m: [0.0, 0.0, 0.0]         # [m]
    estimate: fixed              # fixed | position_yaw | full (MSF pose_fixed_q_wv / p_wv: true)
    position_sigma_m: 0.1        # [m]
    attitude_sigma_rad: 0.05     # [rad] (yaw only for position_yaw)
    position_random_walk_m_sqrts: 0.0      # [m/sqrt(s)] (MSF pose_noise_p_wv)
    attitude_random_walk_rad_sqrts: 0.0    # [rad/sqrt(s)] (MSF pose_noise_q_wv)

init:                            # from the first pose (position, attitude) with zero velocity
  attitude: pose                 # pose | gravity (roll/pitch from the mean specific force, yaw from the pose)
  gravity_samples: 10            # IMU samples averaged for attitude: gravity
  velocity_sigma_mps: 0.5        # [m/s] prior std dev per axis of the (zero) initial velocity
  attitude_sigma_rad: 0.1        # [rad] prior std dev per axis of the attitude
  gyro_bias_radps: [0.0, 0.0, 0.0]        # [rad/s] initial gyro bias
  accel_bias_mps2: [0.0, 0.0, 0.0]        # [m/s^2] initial accelerometer bias
  gyro_bias_sigma_radps: 0.05    # [rad/s] prior std dev per axis
  accel_bias_sigma_mps2: 0.2     # [m/s^2] prior std dev per axis

buffer:
  state_entries: 128             # past states kept for delayed poses (IMU samples + one per pose);
                                 # at 50 Hz + 30 Hz, 128 entries cover ~1.6 s (> max_age_s)
