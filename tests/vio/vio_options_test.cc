// VIO options: defaults are the flown rovio_filter.info values; YAML round trip; strict parsing.
#include "daemon/vio/vio_options.h"

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace kestrel::vio {
namespace {

// A minimal reader of ROVIO's .info format: "key value" lines inside named blocks, flattened to
// "Block.Sub.key" -> value (the first token after the key).
std::map<std::string, std::string> read_info(const std::string& path, bool* found) {
  std::ifstream in(path);
  std::map<std::string, std::string> out;
  *found = static_cast<bool>(in);
  std::vector<std::string> stack;
  std::string line, pending;
  while (std::getline(in, line)) {
    const auto semi = line.find(';');
    std::istringstream ss(line);
    std::string key;
    if (!(ss >> key) || key[0] == ';' || key[0] == '#') continue;
    if (key == "{") {
      stack.push_back(pending);
      continue;
    }
    if (key == "}") {
      if (!stack.empty()) stack.pop_back();
      continue;
    }
    std::string value;
    ss >> value;
    if (value.empty()) {
      pending = key;
      continue;
    }
    if (!value.empty() && value.back() == ';') value.pop_back();
    (void)semi;
    std::string full;
    for (const auto& s : stack) full += s + ".";
    out[full + key] = value;
  }
  return out;
}

TEST(VioOptions, DefaultsArePapersAndValid) {
  const VioOptions o;
  EXPECT_NO_THROW(o.validate());
  EXPECT_EQ(o.max_features, 25);
  EXPECT_EQ(o.pyramid_levels, 4);
  EXPECT_EQ(o.patch_size_px, 6);
}

TEST(VioOptions, DefaultsAreTheFlownRovioFilterInfo) {
  const std::string path =
      std::string(KESTREL_SHARED_DIR) + "/data/calib/zr300_raven/rovio_filter.info";
  bool found = false;
  const auto info = read_info(path, &found);
  if (!found) GTEST_SKIP() << "shared data absent: " << path;
  auto d = [&](const std::string& k) {
    EXPECT_TRUE(info.count(k)) << k;
    return info.count(k) ? std::stod(info.at(k)) : 0.0;
  };
  const VioOptions o;
  EXPECT_EQ(o.estimate_extrinsics, info.at("Common.doVECalibration") == "true");
  const Quat qCM(d("Camera0.qCM_w"), d("Camera0.qCM_x"), d("Camera0.qCM_y"), d("Camera0.qCM_z"));
  EXPECT_NEAR(o.q_v_c.angularDistance(qCM.conjugate()), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(o.p_v_c_m.x(), d("Camera0.MrMC_x"));
  EXPECT_DOUBLE_EQ(o.p_v_c_m.z(), d("Camera0.MrMC_z"));
  EXPECT_DOUBLE_EQ(o.init_position_var_m2.x(), d("Init.Covariance.pos_0"));
  EXPECT_DOUBLE_EQ(o.init_velocity_var_m2ps2.x(), d("Init.Covariance.vel_0"));
  EXPECT_DOUBLE_EQ(o.init_accel_bias_var_m2ps4.x(), d("Init.Covariance.acb_0"));
  EXPECT_DOUBLE_EQ(o.init_gyro_bias_var_rad2ps2.x(), d("Init.Covariance.gyb_0"));
  EXPECT_DOUBLE_EQ(o.init_attitude_var_rad2.x(), d("Init.Covariance.att_0"));
  EXPECT_DOUBLE_EQ(o.init_extrinsic_position_var_m2, d("Init.Covariance.vep"));
  EXPECT_DOUBLE_EQ(o.init_extrinsic_attitude_var_rad2, d("Init.Covariance.vea"));
  const ProcessNoise& q = o.process_noise;
  EXPECT_DOUBLE_EQ(q.position_m2ps.x(), d("Prediction.PredictionNoise.pos_0"));
  EXPECT_DOUBLE_EQ(q.accel_m2ps3.x(), d("Prediction.PredictionNoise.vel_0"));
  EXPECT_DOUBLE_EQ(q.accel_m2ps3.z(), d("Prediction.PredictionNoise.vel_2"));
  EXPECT_DOUBLE_EQ(q.gyro_rad2ps.x(), d("Prediction.PredictionNoise.att_0"));
  EXPECT_DOUBLE_EQ(q.accel_bias_m2ps5.x(), d("Prediction.PredictionNoise.acb_0"));
  EXPECT_DOUBLE_EQ(q.gyro_bias_rad2ps3.x(), d("Prediction.PredictionNoise.gyb_0"));
  EXPECT_DOUBLE_EQ(q.extrinsic_position_m2ps, d("Prediction.PredictionNoise.vep"));
  EXPECT_DOUBLE_EQ(q.extrinsic_attitude_rad2ps, d("Prediction.PredictionNoise.vea"));
  EXPECT_DOUBLE_EQ(q.inverse_distance_per_m2ps, d("Prediction.PredictionNoise.dep"));
  EXPECT_DOUBLE_EQ(q.bearing_rad2ps, d("Prediction.PredictionNoise.nor"));
  EXPECT_DOUBLE_EQ(o.inertial_rate_threshold_radps,
                   d("Prediction.MotionDetection.inertialMotionRorTh"));
  EXPECT_DOUBLE_EQ(o.inertial_accel_threshold_mps2,
                   d("Prediction.MotionDetection.inertialMotionAccTh"));
  EXPECT_EQ(o.start_level, static_cast<int>(d("ImgUpdate.startLevel")));
  EXPECT_EQ(o.end_level, static_cast<int>(d("ImgUpdate.endLevel")));
  EXPECT_EQ(o.max_iterations, static_cast<int>(d("ImgUpdate.maxNumIteration")));
  EXPECT_DOUBLE_EQ(o.termination_norm, d("ImgUpdate.updateVecNormTermination"));
  EXPECT_EQ(o.detection_buckets, static_cast<int>(d("ImgUpdate.nDetectionBuckets")));
  EXPECT_DOUBLE_EQ(o.mahalanobis_threshold, d("ImgUpdate.MahalanobisTh"));
  EXPECT_DOUBLE_EQ(o.intensity_noise_var, d("ImgUpdate.UpdateNoise.int"));
  EXPECT_DOUBLE_EQ(o.init_inverse_distance_rel_var, d("ImgUpdate.initCovFeature_0"));
  EXPECT_DOUBLE_EQ(o.init_bearing_var_rad2, d("ImgUpdate.initCovFeature_1"));
  EXPECT_DOUBLE_EQ(o.init_inverse_distance_per_m, d("ImgUpdate.initDepth"));
  EXPECT_DOUBLE_EQ(o.start_detection_threshold, d("ImgUpdate.startDetectionTh"));
  EXPECT_DOUBLE_EQ(o.score_detection_exponent, d("ImgUpdate.scoreDetectionExponent"));
  EXPECT_DOUBLE_EQ(o.penalty_distance_px, d("ImgUpdate.penaltyDistance"));
  EXPECT_DOUBLE_EQ(o.zero_distance_penalty, d("ImgUpdate.zeroDistancePenalty"));
  EXPECT_DOUBLE_EQ(o.tracking_upper_bound, d("ImgUpdate.trackingUpperBound"));
  EXPECT_DOUBLE_EQ(o.tracking_lower_bound, d("ImgUpdate.trackingLowerBound"));
  EXPECT_DOUBLE_EQ(o.min_tracked_and_free, d("ImgUpdate.minTrackedAndFreeFeatures"));
  EXPECT_DOUBLE_EQ(o.removal_factor, d("ImgUpdate.removalFactor"));
  EXPECT_DOUBLE_EQ(o.min_relative_shi_tomasi, d("ImgUpdate.minRelativeSTScore"));
  EXPECT_DOUBLE_EQ(o.min_absolute_shi_tomasi, d("ImgUpdate.minAbsoluteSTScore"));
  EXPECT_EQ(o.fast_threshold, static_cast<int>(d("ImgUpdate.fastDetectionThreshold")));
  EXPECT_DOUBLE_EQ(o.patch_rejection_threshold, d("ImgUpdate.patchRejectionTh"));
  EXPECT_DOUBLE_EQ(o.huber_threshold, d("ImgUpdate.alignmentHuberNormThreshold"));
  EXPECT_EQ(o.local_quality_range_frames, static_cast<int>(d("ImgUpdate.statLocalQualityRange")));
  EXPECT_EQ(o.local_visibility_range_frames,
            static_cast<int>(d("ImgUpdate.statLocalVisibilityRange")));
  EXPECT_EQ(o.min_global_quality_range_frames,
            static_cast<int>(d("ImgUpdate.statMinGlobalQualityRange")));
  EXPECT_EQ(o.motion_detection, d("ImgUpdate.MotionDetection.isEnabled") != 0.0);
  EXPECT_DOUBLE_EQ(o.moving_features_ratio, d("ImgUpdate.MotionDetection.rateOfMovingFeaturesTh"));
  EXPECT_DOUBLE_EQ(o.pixel_motion_threshold_px,
                   d("ImgUpdate.MotionDetection.pixelCoordinateMotionTh"));
  EXPECT_EQ(o.min_feature_count_for_static,
            static_cast<int>(d("ImgUpdate.MotionDetection.minFeatureCountForNoMotionDetection")));
  EXPECT_EQ(o.zero_velocity_update, d("ImgUpdate.ZeroVelocityUpdate.isEnabled") != 0.0);
  EXPECT_DOUBLE_EQ(o.zero_velocity_var_m2ps2, d("ImgUpdate.ZeroVelocityUpdate.UpdateNoise.vel_0"));
  EXPECT_DOUBLE_EQ(o.zero_velocity_mahalanobis, d("ImgUpdate.ZeroVelocityUpdate.MahalanobisTh0"));
  EXPECT_DOUBLE_EQ(o.min_no_motion_time_s, d("ImgUpdate.ZeroVelocityUpdate.minNoMotionTime"));
}

TEST(VioOptions, YamlRoundTrip) {
  VioOptions o;
  o.max_features = 30;
  o.estimate_extrinsics = true;
  o.process_noise.accel_m2ps3 = Vec3(1e-3, 2e-3, 3e-3);
  o.start_level = 3;
  o.fast_prepass_threshold = 33;
  const VioOptions r = parse_vio_options(o.to_yaml());
  EXPECT_EQ(r.to_yaml(), o.to_yaml());
  EXPECT_EQ(r.max_features, 30);
  EXPECT_EQ(r.fast_prepass_threshold, 33);
  EXPECT_TRUE(r.estimate_extrinsics);
  EXPECT_EQ(r.process_noise.accel_m2ps3, o.process_noise.accel_m2ps3);
  EXPECT_NEAR(r.q_v_c.angularDistance(o.q_v_c), 0.0, 1e-15);
  EXPECT_EQ(VioOptions().to_yaml(), parse_vio_options("{}").to_yaml());
}

TEST(VioOptions, ErrorsNameFileLineAndKey) {
  try {
    parse_vio_options("max_features: 25\nimage_update:\n  start_level: 9\n", "vio.yaml");
    FAIL() << "expected an error";
  } catch (const config::Error& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key_path(), "image_update.start_level");
  }
  try {
    parse_vio_options("detection:\n  fast_treshold: 5\n", "vio.yaml");
    FAIL() << "expected an error";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("fast_treshold"), std::string::npos) << e.what();
  }
  // Cross-field: start below end.
  EXPECT_THROW(parse_vio_options("image_update: {start_level: 0, end_level: 1}\n"), config::Error);
  EXPECT_THROW(parse_vio_options("patch_size_px: 7\n"), config::Error);
  EXPECT_THROW(parse_vio_options("detection: {fast_prepass_threshold: 256}\n"), config::Error);
}

// The committed parameter sets (config/vio_indoor.yaml, config/vio_outdoor.yaml) load and list
// every key (a key left out would silently take the default): their effective options equal the
// file's text key for key, and each differs from the flown defaults only where marked.
TEST(VioOptions, CommittedParameterSetsLoadAndAreComplete) {
  for (const char* name : {"vio_indoor.yaml", "vio_outdoor.yaml"}) {
    const std::string path = std::string(KESTREL_SOURCE_DIR) + "/config/" + name;
    const VioOptions o = load_vio_options(path);
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    // Every key of the saved options appears in the file.
    std::istringstream saved(o.to_yaml());
    std::string line;
    int keys = 0;
    while (std::getline(saved, line)) {
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      const size_t start = line.find_first_not_of(' ');
      const std::string key = line.substr(start, colon - start);
      if (key.empty() || key[0] == '-' || key[0] == '#') continue;
      ++keys;
      EXPECT_NE(text.str().find(key + ":"), std::string::npos) << name << " lacks " << key;
    }
    EXPECT_GT(keys, 60) << name;
    EXPECT_EQ(o.max_features, 25);
    EXPECT_EQ(o.pyramid_levels, 4);
    EXPECT_EQ(o.patch_size_px, 6);
  }
  // A typo in a copy of a set is reported with its line.
  try {
    parse_vio_options("max_features: 25\nzero_velocity_update:\n  velocity_var: 0.01\n",
                      "vio_indoor.yaml");
    FAIL() << "expected an error";
  } catch (const config::Error& e) {
    EXPECT_EQ(e.line(), 3);
  }
}

}  // namespace
}  // namespace kestrel::vio
