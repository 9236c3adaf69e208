#include "daemon/vio/vio_options.h"

#include <cmath>
#include <stdexcept>

#include "common/config/checks.h"

namespace kestrel::vio {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  config::require<std::invalid_argument>(ok, "vio", field, what);
}
using config::all_nonnegative;
using config::all_positive;
using config::finite_nonnegative;
using config::finite_positive;

constexpr int kMaxFeatures = 100;
constexpr int kMaxLevels = 8;
constexpr int kMaxPatchSize = 32;

}  // namespace

void VioOptions::validate() const {
  require(max_features >= 1 && max_features <= kMaxFeatures, "max_features",
          "must be in 1.." + std::to_string(kMaxFeatures));
  require(pyramid_levels >= 1 && pyramid_levels <= kMaxLevels, "pyramid_levels",
          "must be in 1.." + std::to_string(kMaxLevels));
  require(patch_size_px >= 2 && patch_size_px <= kMaxPatchSize && patch_size_px % 2 == 0,
          "patch_size_px", "must be even and in 2.." + std::to_string(kMaxPatchSize));
  require(finite_positive(gravity_mps2), "gravity_mps2", "must be > 0");
  require(std::abs(q_v_c.norm() - 1.0) < 1e-6, "extrinsics.q_v_c_xyzw",
          "must be a unit quaternion");
  require(p_v_c_m.allFinite(), "extrinsics.p_v_c_m", "must be finite");
  require(all_nonnegative(init_position_var_m2) && all_positive(init_velocity_var_m2ps2) &&
              all_positive(init_attitude_var_rad2) && all_nonnegative(init_accel_bias_var_m2ps4) &&
              all_nonnegative(init_gyro_bias_var_rad2ps2) &&
              finite_nonnegative(init_extrinsic_position_var_m2) &&
              finite_nonnegative(init_extrinsic_attitude_var_rad2),
          "initial_covariance", "variances must be >= 0 (velocity, attitude > 0)");
  const ProcessNoise& q = process_noise;
  require(
      all_nonnegative(q.position_m2ps) && all_positive(q.accel_m2ps3) &&
          all_positive(q.gyro_rad2ps) && all_nonnegative(q.accel_bias_m2ps5) &&
          all_nonnegative(q.gyro_bias_rad2ps3) && finite_nonnegative(q.extrinsic_position_m2ps) &&
          finite_nonnegative(q.extrinsic_attitude_rad2ps) &&
          finite_nonnegative(q.inverse_distance_per_m2ps) && finite_nonnegative(q.bearing_rad2ps),
      "process_noise", "must be >= 0 (accel, gyro > 0)");
  require(end_level >= 0 && start_level >= end_level && start_level < pyramid_levels,
          "image_update.start_level", "need 0 <= end_level <= start_level < pyramid_levels");
  require(finite_positive(intensity_noise_var), "image_update.intensity_noise_var", "must be > 0");
  require(finite_nonnegative(alignment_noise_px), "image_update.alignment_noise_px", "must be >= 0");
  require(std::isfinite(patch_update_min_time_s), "image_update.patch_update_min_time_s",
          "must be finite");
  require(finite_positive(patch_update_max_error), "image_update.patch_update_max_error",
          "must be > 0");
  require(finite_positive(mahalanobis_threshold), "image_update.mahalanobis_threshold",
          "must be > 0");
  require(max_iterations >= 1, "image_update.max_iterations", "must be >= 1");
  require(std::isfinite(residual_quantile_z), "image_update.residual_quantile_z", "must be finite");
  require(finite_positive(termination_norm), "image_update.termination_norm", "must be > 0");
  require(finite_positive(init_inverse_distance_per_m), "image_update.init_inverse_distance_per_m",
          "must be > 0");
  require(finite_positive(init_inverse_distance_rel_var),
          "image_update.init_inverse_distance_rel_var", "must be > 0");
  require(finite_positive(init_bearing_var_rad2), "image_update.init_bearing_var_rad2",
          "must be > 0");
  require(fast_threshold >= 1 && fast_threshold <= 255, "detection.fast_threshold",
          "must be in 1..255");
  require(fast_prepass_threshold >= 0 && fast_prepass_threshold <= 255,
          "detection.fast_prepass_threshold", "must be in 0..255");
  require(detection_buckets >= 1, "detection.buckets", "must be >= 1");
  require(start_detection_threshold > 0.0 && start_detection_threshold <= 1.0,
          "detection.start_detection_threshold", "must be in (0, 1]");
  require(tracking_lower_bound <= tracking_upper_bound, "detection.tracking_lower_bound",
          "must be <= tracking_upper_bound");
  require(finite_positive(min_no_motion_time_s), "zero_velocity_update.min_no_motion_time_s",
          "must be > 0");
  require(finite_positive(zero_velocity_var_m2ps2), "zero_velocity_update.velocity_var_m2ps2",
          "must be > 0");
  require(finite_positive(init_static_window_s), "initialisation.static_window_s", "must be > 0");
  require(finite_positive(rest_pixel_motion_threshold_px),
          "initialisation.rest_pixel_motion_threshold_px", "must be > 0");
}

VioOptions VioOptions::load(config::Reader r) {
  using config::Range;
  using V3 = Eigen::Vector3d;
  const Range positive = Range::greater_than(0.0);
  const Range nonneg = Range::at_least(0.0);
  const Range unit{0.0, 1.0};
  VioOptions o;
  o.max_features = r.optional<int>("max_features", o.max_features, Range{1, kMaxFeatures});
  o.pyramid_levels = r.optional<int>("pyramid_levels", o.pyramid_levels, Range{1, kMaxLevels});
  o.patch_size_px = r.optional<int>("patch_size_px", o.patch_size_px, Range{2, kMaxPatchSize});
  o.gravity_mps2 = r.optional<double>("gravity_mps2", o.gravity_mps2, positive);
  {
    config::Reader e = r.optional_child("extrinsics");
    o.estimate_extrinsics = e.optional<bool>("estimate", o.estimate_extrinsics);
    const Eigen::Vector4d q = e.optional<Eigen::Vector4d>(
        "q_v_c_xyzw", Eigen::Vector4d(o.q_v_c.x(), o.q_v_c.y(), o.q_v_c.z(), o.q_v_c.w()),
        Range{-1.0, 1.0});
    if (std::abs(q.norm() - 1.0) > 1e-6) throw e.error("q_v_c_xyzw", "must be a unit quaternion");
    o.q_v_c = Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
    o.p_v_c_m = e.optional<V3>("p_v_c_m", o.p_v_c_m);
  }
  {
    config::Reader c = r.optional_child("initial_covariance");
    o.init_position_var_m2 = c.optional<V3>("position_m2", o.init_position_var_m2, nonneg);
    o.init_velocity_var_m2ps2 =
        c.optional<V3>("velocity_m2ps2", o.init_velocity_var_m2ps2, positive);
    o.init_attitude_var_rad2 = c.optional<V3>("attitude_rad2", o.init_attitude_var_rad2, positive);
    o.init_accel_bias_var_m2ps4 =
        c.optional<V3>("accel_bias_m2ps4", o.init_accel_bias_var_m2ps4, nonneg);
    o.init_gyro_bias_var_rad2ps2 =
        c.optional<V3>("gyro_bias_rad2ps2", o.init_gyro_bias_var_rad2ps2, nonneg);
    o.init_extrinsic_position_var_m2 =
        c.optional<double>("extrinsic_position_m2", o.init_extrinsic_position_var_m2, nonneg);
    o.init_extrinsic_attitude_var_rad2 =
        c.optional<double>("extrinsic_attitude_rad2", o.init_extrinsic_attitude_var_rad2, nonneg);
  }
  {
    config::Reader n = r.optional_child("process_noise");
    ProcessNoise& q = o.process_noise;
    q.position_m2ps = n.optional<V3>("position_m2ps", q.position_m2ps, nonneg);
    q.accel_m2ps3 = n.optional<V3>("accel_m2ps3", q.accel_m2ps3, positive);
    q.gyro_rad2ps = n.optional<V3>("gyro_rad2ps", q.gyro_rad2ps, positive);
    q.accel_bias_m2ps5 = n.optional<V3>("accel_bias_m2ps5", q.accel_bias_m2ps5, nonneg);
    q.gyro_bias_rad2ps3 = n.optional<V3>("gyro_bias_rad2ps3", q.gyro_bias_rad2ps3, nonneg);
    q.extrinsic_position_m2ps =
        n.optional<double>("extrinsic_position_m2ps", q.extrinsic_position_m2ps, nonneg);
    q.extrinsic_attitude_rad2ps =
        n.optional<double>("extrinsic_attitude_rad2ps", q.extrinsic_attitude_rad2ps, nonneg);
    q.inverse_distance_per_m2ps =
        n.optional<double>("inverse_distance_per_m2ps", q.inverse_distance_per_m2ps, nonneg);
    q.bearing_rad2ps = n.optional<double>("bearing_rad2ps", q.bearing_rad2ps, nonneg);
  }
  {
    config::Reader u = r.optional_child("image_update");
    o.start_level = u.optional<int>("start_level", o.start_level, Range{0, kMaxLevels - 1});
    o.end_level = u.optional<int>("end_level", o.end_level, Range{0, kMaxLevels - 1});
    o.intensity_noise_var =
        u.optional<double>("intensity_noise_var", o.intensity_noise_var, positive);
    o.alignment_noise_px =
        u.optional<double>("alignment_noise_px", o.alignment_noise_px, nonneg);
    o.mahalanobis_threshold =
        u.optional<double>("mahalanobis_threshold", o.mahalanobis_threshold, positive);
    o.max_iterations = u.optional<int>("max_iterations", o.max_iterations, Range{1, 1000});
    o.termination_norm = u.optional<double>("termination_norm", o.termination_norm, positive);
    o.patch_rejection_threshold =
        u.optional<double>("patch_rejection_threshold", o.patch_rejection_threshold, positive);
    o.residual_quantile_z = u.optional<double>("residual_quantile_z", o.residual_quantile_z);
    o.huber_threshold = u.optional<double>("huber_threshold", o.huber_threshold, positive);
    o.intensity_offset = u.optional<bool>("intensity_offset", o.intensity_offset);
    o.patch_warping = u.optional<bool>("patch_warping", o.patch_warping);
    o.patch_update_min_time_s =
        u.optional<double>("patch_update_min_time_s", o.patch_update_min_time_s);
    o.patch_update_max_error =
        u.optional<double>("patch_update_max_error", o.patch_update_max_error, positive);
    o.init_inverse_distance_per_m =
        u.optional<double>("init_inverse_distance_per_m", o.init_inverse_distance_per_m, positive);
    o.init_inverse_distance_rel_var = u.optional<double>("init_inverse_distance_rel_var",
                                                         o.init_inverse_distance_rel_var, positive);
    o.init_depth_from_scene = u.optional<bool>("init_depth_from_scene", o.init_depth_from_scene);
    o.init_bearing_var_rad2 =
        u.optional<double>("init_bearing_var_rad2", o.init_bearing_var_rad2, positive);
  }
  {
    config::Reader d = r.optional_child("detection");
    o.fast_threshold = d.optional<int>("fast_threshold", o.fast_threshold, Range{1, 255});
    o.fast_prepass_threshold =
        d.optional<int>("fast_prepass_threshold", o.fast_prepass_threshold, Range{0, 255});
    o.detection_buckets = d.optional<int>("buckets", o.detection_buckets, Range{1, 10000});
    o.start_detection_threshold = d.optional<double>(
        "start_detection_threshold", o.start_detection_threshold, Range{0.0, 1.0, true, false});
    o.min_absolute_shi_tomasi =
        d.optional<double>("min_absolute_shi_tomasi", o.min_absolute_shi_tomasi, nonneg);
    o.min_relative_shi_tomasi =
        d.optional<double>("min_relative_shi_tomasi", o.min_relative_shi_tomasi, unit);
    o.score_detection_exponent =
        d.optional<double>("score_detection_exponent", o.score_detection_exponent, nonneg);
    o.penalty_distance_px =
        d.optional<double>("penalty_distance_px", o.penalty_distance_px, nonneg);
    o.zero_distance_penalty =
        d.optional<double>("zero_distance_penalty", o.zero_distance_penalty, nonneg);
    o.min_feature_distance_px =
        d.optional<double>("min_feature_distance_px", o.min_feature_distance_px, nonneg);
    o.tracking_upper_bound =
        d.optional<double>("tracking_upper_bound", o.tracking_upper_bound, unit);
    o.tracking_lower_bound =
        d.optional<double>("tracking_lower_bound", o.tracking_lower_bound, unit);
    o.min_tracked_and_free =
        d.optional<double>("min_tracked_and_free", o.min_tracked_and_free, unit);
    o.removal_factor = d.optional<double>("removal_factor", o.removal_factor, Range::at_least(1.0));
    o.local_quality_range_frames = d.optional<int>("local_quality_range_frames",
                                                   o.local_quality_range_frames, Range{1, 100000});
    o.local_visibility_range_frames = d.optional<int>(
        "local_visibility_range_frames", o.local_visibility_range_frames, Range{1, 100000});
    o.min_global_quality_range_frames = d.optional<int>(
        "min_global_quality_range_frames", o.min_global_quality_range_frames, Range{1, 100000});
  }
  {
    config::Reader m = r.optional_child("motion_detection");
    o.motion_detection = m.optional<bool>("enabled", o.motion_detection);
    o.inertial_rate_threshold_radps = m.optional<double>("inertial_rate_threshold_radps",
                                                         o.inertial_rate_threshold_radps, positive);
    o.inertial_accel_threshold_mps2 = m.optional<double>("inertial_accel_threshold_mps2",
                                                         o.inertial_accel_threshold_mps2, positive);
    o.pixel_motion_threshold_px =
        m.optional<double>("pixel_motion_threshold_px", o.pixel_motion_threshold_px, positive);
    o.moving_features_ratio =
        m.optional<double>("moving_features_ratio", o.moving_features_ratio, unit);
    o.min_feature_count_for_static = m.optional<int>(
        "min_feature_count", o.min_feature_count_for_static, Range{0, kMaxFeatures});
  }
  {
    config::Reader z = r.optional_child("zero_velocity_update");
    o.zero_velocity_update = z.optional<bool>("enabled", o.zero_velocity_update);
    o.zero_velocity_var_m2ps2 =
        z.optional<double>("velocity_var_m2ps2", o.zero_velocity_var_m2ps2, positive);
    o.zero_velocity_mahalanobis =
        z.optional<double>("mahalanobis_threshold", o.zero_velocity_mahalanobis, positive);
    o.min_no_motion_time_s =
        z.optional<double>("min_no_motion_time_s", o.min_no_motion_time_s, positive);
  }
  {
    config::Reader i = r.optional_child("initialisation");
    o.init_static_window_s =
        i.optional<double>("static_window_s", o.init_static_window_s, positive);
    o.rest_zero_rotation = i.optional<bool>("rest_zero_rotation", o.rest_zero_rotation);
    o.rest_pixel_motion_threshold_px = i.optional<double>(
        "rest_pixel_motion_threshold_px", o.rest_pixel_motion_threshold_px, positive);
    o.tilt_from_gravity = i.optional<bool>("tilt_from_gravity", o.tilt_from_gravity);
  }
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw r.error("", e.what());
  }
  return o;
}

void VioOptions::save(config::Writer w) const {
  w.set("max_features", max_features);
  w.set("pyramid_levels", pyramid_levels);
  w.set("patch_size_px", patch_size_px);
  w.set("gravity_mps2", gravity_mps2);
  config::Writer e = w.child("extrinsics");
  e.set("estimate", estimate_extrinsics);
  e.set("q_v_c_xyzw", Eigen::Vector4d(q_v_c.x(), q_v_c.y(), q_v_c.z(), q_v_c.w()));
  e.set("p_v_c_m", p_v_c_m);
  config::Writer c = w.child("initial_covariance");
  c.set("position_m2", init_position_var_m2);
  c.set("velocity_m2ps2", init_velocity_var_m2ps2);
  c.set("attitude_rad2", init_attitude_var_rad2);
  c.set("accel_bias_m2ps4", init_accel_bias_var_m2ps4);
  c.set("gyro_bias_rad2ps2", init_gyro_bias_var_rad2ps2);
  c.set("extrinsic_position_m2", init_extrinsic_position_var_m2);
  c.set("extrinsic_attitude_rad2", init_extrinsic_attitude_var_rad2);
  config::Writer n = w.child("process_noise");
  const ProcessNoise& q = process_noise;
  n.set("position_m2ps", q.position_m2ps);
  n.set("accel_m2ps3", q.accel_m2ps3);
  n.set("gyro_rad2ps", q.gyro_rad2ps);
  n.set("accel_bias_m2ps5", q.accel_bias_m2ps5);
  n.set("gyro_bias_rad2ps3", q.gyro_bias_rad2ps3);
  n.set("extrinsic_position_m2ps", q.extrinsic_position_m2ps);
  n.set("extrinsic_attitude_rad2ps", q.extrinsic_attitude_rad2ps);
  n.set("inverse_distance_per_m2ps", q.inverse_distance_per_m2ps);
  n.set("bearing_rad2ps", q.bearing_rad2ps);
  config::Writer u = w.child("image_update");
  u.set("start_level", start_level);
  u.set("end_level", end_level);
  u.set("intensity_noise_var", intensity_noise_var);
  u.set("alignment_noise_px", alignment_noise_px);
  u.set("mahalanobis_threshold", mahalanobis_threshold);
  u.set("max_iterations", max_iterations);
  u.set("termination_norm", termination_norm);
  u.set("patch_rejection_threshold", patch_rejection_threshold);
  u.set("residual_quantile_z", residual_quantile_z);
  u.set("huber_threshold", huber_threshold);
  u.set("intensity_offset", intensity_offset);
  u.set("patch_warping", patch_warping);
  u.set("patch_update_min_time_s", patch_update_min_time_s);
  u.set("patch_update_max_error", patch_update_max_error);
  u.set("init_inverse_distance_per_m", init_inverse_distance_per_m);
  u.set("init_inverse_distance_rel_var", init_inverse_distance_rel_var);
  u.set("init_depth_from_scene", init_depth_from_scene);
  u.set("init_bearing_var_rad2", init_bearing_var_rad2);
  config::Writer d = w.child("detection");
  d.set("fast_threshold", fast_threshold);
  d.set("fast_prepass_threshold", fast_prepass_threshold);
  d.set("buckets", detection_buckets);
  d.set("start_detection_threshold", start_detection_threshold);
  d.set("min_absolute_shi_tomasi", min_absolute_shi_tomasi);
  d.set("min_relative_shi_tomasi", min_relative_shi_tomasi);
  d.set("score_detection_exponent", score_detection_exponent);
  d.set("penalty_distance_px", penalty_distance_px);
  d.set("zero_distance_penalty", zero_distance_penalty);
  d.set("min_feature_distance_px", min_feature_distance_px);
  d.set("tracking_upper_bound", tracking_upper_bound);
  d.set("tracking_lower_bound", tracking_lower_bound);
  d.set("min_tracked_and_free", min_tracked_and_free);
  d.set("removal_factor", removal_factor);
  d.set("local_quality_range_frames", local_quality_range_frames);
  d.set("local_visibility_range_frames", local_visibility_range_frames);
  d.set("min_global_quality_range_frames", min_global_quality_range_frames);
  config::Writer m = w.child("motion_detection");
  m.set("enabled", motion_detection);
  m.set("inertial_rate_threshold_radps", inertial_rate_threshold_radps);
  m.set("inertial_accel_threshold_mps2", inertial_accel_threshold_mps2);
  m.set("pixel_motion_threshold_px", pixel_motion_threshold_px);
  m.set("moving_features_ratio", moving_features_ratio);
  m.set("min_feature_count", min_feature_count_for_static);
  config::Writer z = w.child("zero_velocity_update");
  z.set("enabled", zero_velocity_update);
  z.set("velocity_var_m2ps2", zero_velocity_var_m2ps2);
  z.set("mahalanobis_threshold", zero_velocity_mahalanobis);
  z.set("min_no_motion_time_s", min_no_motion_time_s);
  config::Writer i = w.child("initialisation");
  i.set("static_window_s", init_static_window_s);
  i.set("rest_zero_rotation", rest_zero_rotation);
  i.set("rest_pixel_motion_threshold_px", rest_pixel_motion_threshold_px);
  i.set("tilt_from_gravity", tilt_from_gravity);
}

VioOptions parse_vio_options(const std::string& yaml_text, const std::string& source_name) {
  config::Node root = config::load_string(yaml_text, source_name);
  config::Reader r = root.reader();
  VioOptions o = VioOptions::load(r);
  r.finish();
  return o;
}

VioOptions load_vio_options(const std::string& path) {
  config::Node root = config::load_file(path);
  config::Reader r = root.reader();
  VioOptions o = VioOptions::load(r);
  r.finish();
  return o;
}

}  // namespace kestrel::vio
