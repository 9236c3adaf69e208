// Options of the VIO filter. Defaults are the flown system's ROVIO configuration
// (../shared/data/calib/zr300_raven/rovio_filter.info, from ethz-asl/mav_dji_ros_interface, see
// its SOURCE.txt) and ROVIO's compile-time settings used by the paper (Sa et al. sec. IV: 25
// features, 4 pyramid levels, patch size 6). Each field names the rovio_filter.info key it comes
// from. Every value has its unit in its name or comment.
//
// File format (YAML, every key optional, unknown keys are errors; config::Error with
// file:line:column: key.path):
//   max_features: 25
//   pyramid_levels: 4
//   patch_size_px: 6
//   gravity_mps2: 9.81
//   extrinsics: {estimate: false, q_v_c_xyzw: [x, y, z, w], p_v_c_m: [x, y, z]}
//   initial_covariance: {position_m2: [..], velocity_m2ps2: [..], attitude_rad2: [..],
//                        accel_bias_m2ps4: [..], gyro_bias_rad2ps2: [..],
//                        extrinsic_position_m2, extrinsic_attitude_rad2}
//   process_noise: {position_m2ps: [..], accel_m2ps3: [..], gyro_rad2ps: [..],
//                   accel_bias_m2ps5: [..], gyro_bias_rad2ps3: [..], extrinsic_position_m2ps,
//                   extrinsic_attitude_rad2ps, inverse_distance_per_m2ps, bearing_rad2ps}
//   image_update: {start_level, end_level, intensity_noise_var, alignment_noise_px,
//                  mahalanobis_threshold,
//                  max_iterations, termination_norm, patch_rejection_threshold,
//                  residual_quantile_z, huber_threshold, intensity_offset,
//                  patch_warping, patch_update_min_time_s, patch_update_max_error,
//                  init_inverse_distance_per_m, init_inverse_distance_rel_var,
//                  init_depth_from_scene,
//                  init_bearing_var_rad2}
//   detection: {fast_threshold, fast_prepass_threshold, buckets, start_detection_threshold, min_absolute_shi_tomasi,
//               min_relative_shi_tomasi, score_detection_exponent, penalty_distance_px,
//               zero_distance_penalty, min_feature_distance_px, tracking_upper_bound,
//               tracking_lower_bound, min_tracked_and_free, removal_factor,
//               local_quality_range_frames, local_visibility_range_frames,
//               min_global_quality_range_frames}
//   motion_detection: {enabled, inertial_rate_threshold_radps, inertial_accel_threshold_mps2,
//                      pixel_motion_threshold_px, moving_features_ratio, min_feature_count}
//   zero_velocity_update: {enabled, velocity_var_m2ps2, mahalanobis_threshold,
//                          min_no_motion_time_s}
//   initialisation: {static_window_s, rest_zero_rotation, rest_pixel_motion_threshold_px}
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/config/config.h"
#include "common/config/writer.h"
#include "daemon/vio/prediction.h"

namespace kestrel::vio {

struct VioOptions {
  // ROVIO template parameters as the paper runs them.
  int max_features = 25;   // nMax: landmark slots of the state
  int pyramid_levels = 4;  // nLevels: image pyramid levels (level l is 2^-l of the image)
  int patch_size_px = 6;   // patchSize: side of the square patch at each level [px], even
  double gravity_mps2 = 9.81;

  // Camera-IMU extrinsics (rovio_filter.info Common.doVECalibration, Camera0.qCM, Camera0.MrMC).
  // qCM is ROVIO's "IMU to camera" rotation, v_c = qCM v_v, so q_v_c = qCM^-1; MrMC is the
  // camera's position in the IMU frame, p_v_c.
  bool estimate_extrinsics = false;
  Eigen::Quaterniond q_v_c =
      Eigen::Quaterniond(0.999945472892, -0.00348978671042, 0.00445213339269, -0.00877787785881)
          .conjugate();
  Eigen::Vector3d p_v_c_m{0.00872824823522, 0.00488656622539, 0.00656756962179};

  // Initial covariance (Init.Covariance), diagonal.
  Eigen::Vector3d init_position_var_m2{1e-4, 1e-4, 1e-4};        // pos_i
  Eigen::Vector3d init_velocity_var_m2ps2{1.0, 1.0, 1.0};        // vel_i
  Eigen::Vector3d init_attitude_var_rad2{0.1, 0.1, 0.1};         // att_i
  Eigen::Vector3d init_accel_bias_var_m2ps4{4e-4, 4e-4, 4e-4};   // acb_i
  Eigen::Vector3d init_gyro_bias_var_rad2ps2{3e-4, 3e-4, 3e-4};  // gyb_i
  double init_extrinsic_position_var_m2 = 1e-4;                  // vep (used only when estimated)
  double init_extrinsic_attitude_var_rad2 = 0.01;                // vea (used only when estimated)

  // Prediction.PredictionNoise (prediction.h ProcessNoise: pos, vel, att, acb, gyb, vep, vea, dep,
  // nor). ROVIO's "vel" [m^2/s^3] is the accelerometer noise, "att" [rad^2/s] the gyroscope's.
  ProcessNoise process_noise;

  // ImgUpdate.
  int start_level = 2;                      // startLevel: coarsest pyramid level used in the update
  int end_level = 1;                        // endLevel: finest pyramid level used in the update
  double intensity_noise_var = 400.0;       // UpdateNoise.int: photometric noise [intensity^2]
  // Not in ROVIO: the alignment error of a patch in level-0 pixels (std) that the photometric
  // information does not model. The reduced photometric measurement y = R du (R^T R = sum of the
  // patch's gradient products, noise intensity_noise_var) claims a pixel covariance
  // intensity_noise_var (R^T R)^-1, ~0.1 px on textured patches, as if the pixel errors were white;
  // the unwarped template's mismatch grows with the feature's age (0.2 px young, 0.6 px RMS over
  // the track on the synthetic flight, tests/vio/vio_scale_test.cc) and is correlated over time, so
  // an overconfident update fits it with the weakly observable scale (velocity and inverse
  // distances together: -18 % there). The update uses intensity_noise_var (R^T R)^-1 + s^2 I.
  // 0: ROVIO's model.
  double alignment_noise_px = 0.0;
  double mahalanobis_threshold = 9.21;      // MahalanobisTh: per-feature gate (chi^2, 2 dof, 99 %)
  int max_iterations = 20;                  // maxNumIteration of the iterated update
  double termination_norm = 1e-4;           // updateVecNormTermination: |dx| to stop iterating
  double patch_rejection_threshold = 50.0;  // patchRejectionTh: mean |intensity error| [intensity]
  // Not in ROVIO: the aligned patch's residual sum of squares / intensity_noise_var is tested as
  // chi^2 (samples - 2 dof) at the quantile of this standard-normal z (3.09: 99.9 %); <= 0: off.
  double residual_quantile_z = 3.09;
  double huber_threshold = 10.0;             // alignmentHuberNormThreshold [intensity]
  bool intensity_offset = true;              // useIntensityOffsetForAlignment: per-level offset out
  // doPatchWarping: each patch is sampled with the affine warp predicted from its landmark and the
  // pose change since the patch was extracted (photometric.h, predict_patch_warp); false: unwarped.
  bool patch_warping = false;
  // minTimeBetweenPatchUpdate: a feature's patch is re-extracted from the current image (at the
  // pixel of its updated bearing; the anchor becomes the current camera) when it was used in the
  // update with a mean |intensity error| <= patch_update_max_error and its patch is at least this
  // old [s]; <= 0: never (the first patch is kept).
  double patch_update_min_time_s = 0.0;
  double patch_update_max_error = 10.0;  // [intensity]
  double init_inverse_distance_per_m = 0.5;  // initDepth (depthType 1: inverse depth) [1/m]
  double init_inverse_distance_rel_var = 0.5;  // initCovFeature_0, relative: var = 0.5 rho0^2
  // Not ROVIO's constant initial inverse distance (false) but the scene's depth (true; our reading
  // of ROVIO's median-depth initialisation): a new feature with bearing mu (camera frame) gets
  //   rho0 = mu_z / d_med,  d_med = median over established features (tracked >= 10 frames) of
  //   their depth along the optical axis mu_z / rho,
  // or rho0 = mu_z init_inverse_distance_per_m while none is established (the scene as a plane
  // facing the camera at 1 / init_inverse_distance_per_m); mu_z is clamped to >= 0.1. For a
  // fisheye over the ground the distance of a point 60 deg off the axis is twice its depth.
  bool init_depth_from_scene = false;
  double init_bearing_var_rad2 = 1e-5;         // initCovFeature_1, _2

  // Feature detection and management (ImgUpdate).
  int fast_threshold = 5;                   // fastDetectionThreshold [intensity]
  // The detection's first pass over the whole image runs FAST at this threshold [intensity], and
  // only the buckets it leaves without a candidate run again at fast_threshold: the same
  // candidates as one pass at fast_threshold (vio_filter.cc says why), in a fraction of the time
  // on a noisy image (the simulated ZR300's at threshold 5: ~20,000 corners after the
  // non-maximum suppression for ~100 buckets, 5 ms). <= fast_threshold: one pass.
  int fast_prepass_threshold = 50;
  int detection_buckets = 100;              // nDetectionBuckets
  double start_detection_threshold = 0.8;   // startDetectionTh: detect when tracked < 0.8 max
  double min_absolute_shi_tomasi = 5.0;     // minAbsoluteSTScore
  double min_relative_shi_tomasi = 0.75;    // minRelativeSTScore (of the median candidate)
  double score_detection_exponent = 0.25;   // scoreDetectionExponent
  double penalty_distance_px = 100.0;       // penaltyDistance [px]
  double zero_distance_penalty = 100.0;     // zeroDistancePenalty [buckets]
  double min_feature_distance_px = 10.0;    // candidates closer than this to a feature are dropped
  double tracking_upper_bound = 0.9;        // trackingUpperBound (local quality)
  double tracking_lower_bound = 0.8;        // trackingLowerBound
  double min_tracked_and_free = 0.75;       // minTrackedAndFreeFeatures
  double removal_factor = 1.1;              // removalFactor
  int local_quality_range_frames = 10;      // statLocalQualityRange
  int local_visibility_range_frames = 100;  // statLocalVisibilityRange
  int min_global_quality_range_frames = 100;  // statMinGlobalQualityRange

  // Motion detection (Prediction.MotionDetection, ImgUpdate.MotionDetection).
  bool motion_detection = true;                // isEnabled
  double inertial_rate_threshold_radps = 0.1;  // inertialMotionRorTh
  double inertial_accel_threshold_mps2 = 0.5;  // inertialMotionAccTh
  double pixel_motion_threshold_px = 1.0;      // pixelCoordinateMotionTh
  double moving_features_ratio = 0.5;          // rateOfMovingFeaturesTh
  int min_feature_count_for_static = 5;        // minFeatureCountForNoMotionDetection

  // Zero-velocity update (ImgUpdate.ZeroVelocityUpdate).
  bool zero_velocity_update = true;                      // isEnabled
  double zero_velocity_var_m2ps2 = 0.01;                 // UpdateNoise.vel_i
  double zero_velocity_mahalanobis = 7.689997599999999;  // MahalanobisTh0 (chi^2 3 dof ~95 %)
  double min_no_motion_time_s = 1.0;                     // minNoMotionTime

  // Initialisation: the accelerometer mean over this long a window gives gravity's direction.
  double init_static_window_s = 0.1;
  // Not in ROVIO: the rest before take-off as a zero rotation. While every frame since the
  // initialisation has been static (static detection above), each image interval whose mean gyro
  // reading is consistent with the gyro bias (chi^2 3 dof, 99.9 %) is predicted without rotation
  // (the attitude and the bearings kept, no gyro noise, no bias coupling) and its mean reading
  // updates the gyro bias with variance q / interval (q the gyro noise density, process_noise):
  // the bias becomes the whole rest's mean instead of the first init_static_window_s's.
  bool rest_zero_rotation = false;
  // An interval is a rest only while fewer than moving_features_ratio of the measured features
  // (at least min_feature_count_for_static) moved more than this since the static run began [px]
  // (stricter than pixel_motion_threshold_px: a slow start turns before it is seen to move).
  double rest_pixel_motion_threshold_px = 0.2;
  // Not in ROVIO: the initial tilt's covariance from the gravity measurement it is taken from
  // instead of initial_covariance.attitude_rad2. At rest the accelerometer mean is
  // a = R_o_v^T g e_z + ba + n (n the mean's white noise, variance accel_m2ps3 / window), so
  // the tilt error is dtheta = [u]x (dba + n) / g (u = a / |a|, vio_filter.h): its covariance
  // [u]x (P_ba + Q_n) [u]x^T / g^2 and its correlation with the bias [u]x P_ba / g. With the
  // options' uncorrelated 0.1 rad^2 the tilt and the horizontal bias, which no rest separates,
  // start as independent (the first seconds pessimistic); with a small uncorrelated variance
  // their sum would be overconfident.
  bool tilt_from_gravity = false;

  // Throws std::invalid_argument naming the first bad field.
  void validate() const;
  static VioOptions load(config::Reader r);
  void save(config::Writer w) const;
  std::string to_yaml() const { return config::to_yaml(*this); }
};

// Parse/load the format above (validated).
VioOptions parse_vio_options(const std::string& yaml_text,
                             const std::string& source_name = "<vio options>");
VioOptions load_vio_options(const std::string& path);

}  // namespace kestrel::vio
