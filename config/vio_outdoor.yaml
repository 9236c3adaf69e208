# VIO parameters, outdoor (farm-site) set: the paper's vehicle (DJI M100 + Intel ZR300, camera
# looking down) flying at about 1.3 m over grass and soil in wind (paper: the 15 m square flown 3
# times at 1.288 m). Differences from config/vio_indoor.yaml are marked OUTDOOR.
# Loaded by daemon/vio/vio_options.h (load_vio_options; every key optional, unknown keys are
# errors reported as FILE:LINE:COL: key.path: what). Use: kestreld --vio-config config/vio_outdoor.yaml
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
  # CHANGED (4e-5): the ZR300's density, as indoors (config/vio_indoor.yaml).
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
  # CHANGED (1e-4, ROVIO's), OUTDOOR: a static point's inverse distance has no process noise of its
  # own (the robocentric prediction moves it exactly); the random walk only absorbs model error,
  # and on the simulated square it pulled the scale down (seed 1: speed estimated / true 0.93 at
  # 1e-4, 0.80 at 1e-3, 0.99 at 1e-5). 3e-5 on the square's seeds 1-3 (daemon/vio/README.md,
  # "The square's consistency"): Monte-Carlo NEES 60.9 -> 97.6 % of frames inside, drift 0.636 /
  # 0.539 / 0.658 -> 0.521 / 0.674 / 0.428 %; 1e-5 was conservative (seed 1 NEES mean 2.8).
  inverse_distance_per_m2ps: 3.0e-5            # [1/(m^2 s)] on each landmark's inverse distance
  # CHANGED (1e-5): the measured drift of a tracked point, as indoors.
  bearing_rad2ps: 1.0e-6                       # [rad^2/s] on each landmark's bearing
image_update:
  start_level: 2                 # coarsest pyramid level used in the update [-]
  end_level: 1                   # finest pyramid level used in the update [-]
  intensity_noise_var: 400.0     # photometric noise [intensity^2] (8-bit intensities)
  # CHANGED (ROVIO: none): as indoors (config/vio_indoor.yaml).
  alignment_noise_px: 0.5        # [px]
  mahalanobis_threshold: 9.21    # per-feature gate, chi^2 2 dof (99 %) [-]
  max_iterations: 20             # of the iterated update [-]
  termination_norm: 1.0e-4       # |dx| change that stops the iterations [state units]
  patch_rejection_threshold: 50.0  # mean |intensity error| of an aligned patch [intensity]
  residual_quantile_z: 3.09      # aligned-patch residual chi^2 test at this normal z; <= 0 off [-]
  huber_threshold: 10.0          # Huber norm threshold of the alignment [intensity]
  intensity_offset: true         # remove a per-level intensity offset in the alignment
  # CHANGED (off in VioOptions{}): ROVIO's patch warping and re-extraction (photometric.h); 0.5 s:
  # the 180 m square drifted 0.99 % (1 s: 1.23 %, no re-extraction: 1.62 %; daemon/vio/README.md).
  patch_warping: true            # sample patches with the warp predicted since extraction
  patch_update_min_time_s: 0.5   # re-extract a well-tracked feature's patch after this [s]; <= 0 never
  patch_update_max_error: 10.0   # ... if its mean |intensity error| was <= this [intensity]
  # CHANGED (0.5), OUTDOOR: the ground is about 1.3 m below the camera at the paper's height.
  init_inverse_distance_per_m: 0.77  # new landmarks' inverse distance [1/m]
  init_inverse_distance_rel_var: 0.5  # their variance relative to its square [-]
  init_bearing_var_rad2: 1.0e-5      # their bearing variance [rad^2]
  # CHANGED (ROVIO: constant): new features at the scene's depth (median optical-axis depth of the
  # established features; before any, a plane at 1 / init_inverse_distance_per_m facing the
  # camera): the fisheye sees the ground up to 80 deg off its axis, at 1 to 6 times its depth.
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
  # OUTDOOR: rovio_filter.info's value (a vehicle standing in wind still rocks on its legs).
  velocity_var_m2ps2: 0.01             # zero-velocity measurement noise [m^2/s^2]
  mahalanobis_threshold: 7.69          # chi^2 3 dof gate [-]
  min_no_motion_time_s: 1.0            # static this long before the update [s]
initialisation:
  static_window_s: 0.1                 # accelerometer mean over this window gives gravity [s]
  # Off (session 7): the synthetic slow side keeps its scale with it (9 gyro-noise seeds 0.937 ->
  # 0.985), the exported square does not (end drift 0.66 -> 1.20 %, NEES mean 9.2 -> 11.4; its
  # first 30 s with gyro noise only: distance ratio 0.947 -> 0.923); daemon/vio/README.md,
  # "The rest before take-off".
  rest_zero_rotation: false            # the rest before take-off as a zero rotation [-]
  rest_pixel_motion_threshold_px: 0.2  # a rest while the image holds still to this [px]
  # Off here (session 7, helper Y): on the exported square it made the end drift 0.66 -> 1.01 %
  # and the NEES mean 9.2 -> 13.6 (the runs part after 60 s, in the along-track speed only);
  # daemon/vio/README.md, "The gentle NEES decomposed".
  tilt_from_gravity: false             # initial tilt covariance from the gravity measurement [-]
