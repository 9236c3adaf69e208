# VIO parameters, indoor (office-like) set: the paper's vehicle (DJI M100 + Intel ZR300, camera
# looking down) hovering and flying trajectories at about 1 m over a textured floor in still air.
# Loaded by daemon/vio/vio_options.h (load_vio_options; every key optional, unknown keys are
# errors reported as FILE:LINE:COL: key.path: what). Use: kestreld --vio-config config/vio_indoor.yaml
#
# Origin of the values. The paper (Sa et al., sec. IV) says it ships "pre-tuned parameters for the
# camera-IMU (Intel ZR300) and the MAV (Matrice 100) in office-like indoor and farm-site
# environments" but does not print them; the flown indoor file is rovio_filter.info
# (../shared/data/calib/zr300_raven, the defaults of VioOptions). This set is that file with the
# changes marked CHANGED below, each with its reason; tests/vio/sim_*_test.cc measure it.
#
# ROVIO template parameters (compile-time in ROVIO).
max_features: 25             # landmark slots in the state [-] (paper: 25)
pyramid_levels: 4            # image pyramid levels [-] (level l is 2^-l of the image) (paper: 4)
patch_size_px: 6             # side of the square patch at each level [px], even (paper: 6)
gravity_mps2: 9.81           # gravity magnitude [m/s^2]
extrinsics:
  estimate: false            # estimate the camera-IMU extrinsics online (flown: off)
  # Camera c in the VI-sensor IMU frame v: q_v_c (Hamilton, x y z w) and p_v_c [m]. The flown
  # values (rovio_filter.info qCM^-1, MrMC); a dataset's calibration replaces them
  # (VioFilter::set_extrinsics; the simulated tests take the export's camchain).
  q_v_c_xyzw: [0.00348978671042, -0.00445213339269, 0.00877787785881, 0.999945472892]
  p_v_c_m: [0.00872824823522, 0.00488656622539, 0.00656756962179]
initial_covariance:          # diagonal, at initialisation
  position_m2: [1.0e-4, 1.0e-4, 1.0e-4]        # [m^2]
  velocity_m2ps2: [1.0, 1.0, 1.0]              # [m^2/s^2]
  attitude_rad2: [0.1, 0.1, 0.1]               # [rad^2], right perturbation of q_o_v
  # CHANGED (4e-4): the ZR300's turn-on accelerometer bias, 0.03 m/s^2 per axis (sim/scenarios
  # imu.accel_initial_bias_std_mps2 after realsense.yaml's calibration residual): std 0.03.
  accel_bias_m2ps4: [9.0e-4, 9.0e-4, 9.0e-4]   # [m^2/s^4]
  # CHANGED (3e-4): the gyro bias is initialised from the resting mean (std ~0.002 rad/s).
  gyro_bias_rad2ps2: [4.0e-6, 4.0e-6, 4.0e-6]  # [rad^2/s^2]
  extrinsic_position_m2: 1.0e-4                # [m^2] (only when extrinsics.estimate)
  extrinsic_attitude_rad2: 0.01                # [rad^2] (only when extrinsics.estimate)
process_noise:               # continuous-time densities (variance per second)
  position_m2ps: [1.0e-4, 1.0e-4, 1.0e-4]      # [m^2/s], on p_o_v
  # CHANGED (4e-5, ROVIO's): 4.3 times the ZR300's density 0.001865^2 = 3.5e-6 (realsense.yaml),
  # a measured trade (daemon/vio/README.md, "The measured alignment error"): the gentle flights'
  # Monte-Carlo NEES wants <= 1.5e-5 (the zero-velocity rest's velocity sigma: 4e-5 80 % of
  # frames inside, 1.5e-5 87 %, 3.5e-6 92 %), the fan hover's pitch >= 1.5e-5 (campaign seed 1:
  # estimation pitch RMS 0.26 deg, 0.35 at 8e-6, 0.39 at 3.5e-6; paper 0.291), cause not found.
  accel_m2ps3: [1.5e-5, 1.5e-5, 1.5e-5]        # [m^2/s^3], accelerometer white noise
  # CHANGED (7.6e-8): the ZR300 gyro's noise density 0.0018685 rad/s/sqrt(Hz) squared (Kalibr,
  # realsense.yaml); ROVIO's value is 46 times smaller and made the filter overconfident in tilt.
  gyro_rad2ps: [3.5e-6, 3.5e-6, 3.5e-6]        # [rad^2/s]
  # CHANGED (1e-8): the ZR300 accelerometer's bias random walk 4.339e-4 m/s^2/sqrt(s), squared.
  accel_bias_m2ps5: [1.9e-7, 1.9e-7, 1.9e-7]   # [m^2/s^5]
  # CHANGED (3.8e-7): 2.664e-5 rad/s/sqrt(s) squared is 7.1e-10; kept 14x above that for the
  # unmodelled temperature drift.
  gyro_bias_rad2ps3: [1.0e-8, 1.0e-8, 1.0e-8]  # [rad^2/s^3]
  extrinsic_position_m2ps: 1.0e-8              # [m^2/s] (only when estimated)
  extrinsic_attitude_rad2ps: 1.0e-8            # [rad^2/s] (only when estimated)
  inverse_distance_per_m2ps: 1.0e-4            # [1/(m^2 s)] on each landmark's inverse distance
  # CHANGED (1e-5): the drift of a tracked point against the scene, measured on the simulated
  # flights (KESTREL_VIO_SIM_PIXEL_STATS): the aligned pixel's error against the truth grows from
  # 0.18 px per axis (young) to 0.46 px after 2-4 s (square_180m), 0.06 px^2/s = 8e-7 rad^2/s at
  # f = 277 px. ROVIO's 1e-5 (0.9 px/sqrt(s)) let the landmarks drift three times faster.
  bearing_rad2ps: 1.0e-6                       # [rad^2/s] on each landmark's bearing
image_update:
  start_level: 2                 # coarsest pyramid level used in the update [-]
  end_level: 1                   # finest pyramid level used in the update [-]
  intensity_noise_var: 400.0     # photometric noise [intensity^2] (8-bit intensities)
  # CHANGED (ROVIO: none): the patch alignment's error in level-0 pixels (std) beside the
  # photometric information (which claims ~0.1 px): on the simulated flights the aligned pixel
  # changes by 0.2 px per frame and axis while moving (0.05 px still) and errs 0.2-0.5 px against
  # the truth (KESTREL_VIO_SIM_PIXEL_STATS). Without it the scale was underestimated
  # (tests/vio/vio_scale_test.cc). 1.0 until session 8 (with bearing_rad2ps 1e-5).
  alignment_noise_px: 0.5        # [px]
  mahalanobis_threshold: 9.21    # per-feature gate, chi^2 2 dof (99 %) [-]
  max_iterations: 20             # of the iterated update [-]
  termination_norm: 1.0e-4       # |dx| change that stops the iterations [state units]
  patch_rejection_threshold: 50.0  # mean |intensity error| of an aligned patch [intensity]
  residual_quantile_z: 3.09      # aligned-patch residual chi^2 test at this normal z; <= 0 off [-]
  huber_threshold: 10.0          # Huber norm threshold of the alignment [intensity]
  intensity_offset: true         # remove a per-level intensity offset in the alignment
  # CHANGED (off in VioOptions{}): ROVIO's patch warping and re-extraction (photometric.h); 1 s:
  # the gentle flights end 25 / 13 / 14 / 16 % off (0.5 s: 29 / 13 / 14 / 16 %; daemon/vio/README.md).
  patch_warping: true            # sample patches with the warp predicted since extraction
  patch_update_min_time_s: 1.0   # re-extract a well-tracked feature's patch after this [s]; <= 0 never
  patch_update_max_error: 10.0   # ... if its mean |intensity error| was <= this [intensity]
  # CHANGED (0.5): indoors the floor is about 1 m below the camera.
  init_inverse_distance_per_m: 1.0   # new landmarks' inverse distance [1/m]
  init_inverse_distance_rel_var: 0.5  # their variance relative to its square [-]
  init_bearing_var_rad2: 1.0e-5      # their bearing variance [rad^2]
  # CHANGED (ROVIO: constant): new features at the scene's depth (median optical-axis depth of the
  # established features; before any, a plane at 1 / init_inverse_distance_per_m facing the
  # camera): the fisheye sees the floor up to 80 deg off its axis, at 1 to 6 times its depth.
  init_depth_from_scene: true
detection:
  fast_threshold: 5                # FAST corner threshold [intensity]
  fast_prepass_threshold: 50       # first pass over the image [intensity] (same candidates, faster)
  buckets: 100                     # detection buckets over the image [-]
  start_detection_threshold: 0.8   # detect when fewer than this share of slots is used [-]
  min_absolute_shi_tomasi: 5.0     # minimum multi-scale Shi-Tomasi score [intensity^2]
  min_relative_shi_tomasi: 0.75    # ... relative to the frame's median candidate [-]
  score_detection_exponent: 0.25   # exponent of the distance penalty [-]
  penalty_distance_px: 100.0       # candidates nearer than this to a feature are penalised [px]
  zero_distance_penalty: 100.0     # penalty at distance zero [buckets]
  min_feature_distance_px: 10.0    # candidates nearer than this to a feature are dropped [px]
  tracking_upper_bound: 0.9        # local tracking quality a new feature must keep [-]
  tracking_lower_bound: 0.8        # ... an established one [-]
  min_tracked_and_free: 0.75       # share of tracked and free slots to keep [-]
  removal_factor: 1.1              # ROVIO's removalFactor [-]
  local_quality_range_frames: 10   # window of the local tracking quality [frames]
  local_visibility_range_frames: 100  # window of the local visibility [frames]
  min_global_quality_range_frames: 100  # frames until a feature counts as established [frames]
motion_detection:
  enabled: true
  inertial_rate_threshold_radps: 0.1   # |gyro - bias| above this: moving [rad/s]
  inertial_accel_threshold_mps2: 0.5   # ||accel - bias| - g| above this: moving [m/s^2]
  pixel_motion_threshold_px: 1.0       # a feature that moved more than this moved [px]
  moving_features_ratio: 0.5           # static when fewer than this share moved [-]
  min_feature_count: 5                 # below this many measured features: the IMU decides [-]
zero_velocity_update:
  enabled: true
  # CHANGED (0.01): indoors in still air a standing vehicle is still to well below 1 cm/s.
  velocity_var_m2ps2: 1.0e-4           # zero-velocity measurement noise [m^2/s^2]
  mahalanobis_threshold: 7.69          # chi^2 3 dof gate [-]
  min_no_motion_time_s: 1.0            # static this long before the update [s]
initialisation:
  static_window_s: 0.1                 # accelerometer mean over this window gives gravity [s]
  # Off (session 7): hover_60s improves with it (RMS 2.9 -> 1.1 mm), the gentle Monte-Carlo NEES
  # does not (68 -> 51 % of frames inside); daemon/vio/README.md, "The rest before take-off".
  rest_zero_rotation: false            # the rest before take-off as a zero rotation [-]
  rest_pixel_motion_threshold_px: 0.2  # a rest while the image holds still to this [px]
  # CHANGED (ROVIO: initial_covariance.attitude_rad2, 0.1 rad^2 uncorrelated): the initial tilt's
  # covariance is the gravity measurement's, [u]x (P_ba + Q_n) [u]x^T / g^2, correlated with the
  # accelerometer bias (vio_options.h). Gentle Monte-Carlo NEES 68.4 -> 73.5 % of frames inside
  # (above 14.8 -> 8.9 %), hover_60s RMS 2.9 -> 2.3 mm; daemon/vio/README.md, session 7, helper Y.
  tilt_from_gravity: true              # initial tilt covariance from the gravity measurement [-]
