// NMPC options: the committed config equals the defaults and the flown file; strict parsing.
#include "daemon/control/nmpc_options.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

namespace kestrel::control {
namespace {

constexpr double kRadPerDeg = M_PI / 180.0;

void expect_equal(const NmpcOptions& a, const NmpcOptions& b) {
  EXPECT_EQ(a.horizon_steps, b.horizon_steps);
  EXPECT_DOUBLE_EQ(a.prediction_step_s, b.prediction_step_s);
  EXPECT_DOUBLE_EQ(a.control_period_s, b.control_period_s);
  EXPECT_DOUBLE_EQ(a.roll_time_constant_s, b.roll_time_constant_s);
  EXPECT_DOUBLE_EQ(a.pitch_time_constant_s, b.pitch_time_constant_s);
  EXPECT_DOUBLE_EQ(a.roll_gain, b.roll_gain);
  EXPECT_DOUBLE_EQ(a.pitch_gain, b.pitch_gain);
  EXPECT_EQ(a.drag_per_thrust_xy, b.drag_per_thrust_xy);
  EXPECT_EQ(a.position_weight, b.position_weight);
  EXPECT_EQ(a.velocity_weight, b.velocity_weight);
  EXPECT_EQ(a.attitude_weight, b.attitude_weight);
  EXPECT_EQ(a.input_weight, b.input_weight);
  EXPECT_NEAR(a.roll_max_rad, b.roll_max_rad, 1e-15);
  EXPECT_NEAR(a.pitch_max_rad, b.pitch_max_rad, 1e-15);
  EXPECT_DOUBLE_EQ(a.thrust_min_mps2, b.thrust_min_mps2);
  EXPECT_DOUBLE_EQ(a.thrust_max_mps2, b.thrust_max_mps2);
  EXPECT_DOUBLE_EQ(a.yaw_gain_per_s, b.yaw_gain_per_s);
  EXPECT_DOUBLE_EQ(a.yaw_rate_limit_radps, b.yaw_rate_limit_radps);
  EXPECT_EQ(a.max_qp_iterations, b.max_qp_iterations);
  EXPECT_DOUBLE_EQ(a.qp_tolerance, b.qp_tolerance);
}

TEST(NmpcOptions, CommittedConfigEqualsDefaults) {
  const NmpcOptions loaded =
      load_nmpc_options(std::string(KESTREL_SOURCE_DIR) + "/config/nmpc.yaml");
  expect_equal(loaded, NmpcOptions{});
}

TEST(NmpcOptions, DefaultsAreTheFlownValues) {
  // The flown mav_control_rw file (its own format; angles as "deg(28.0)").
  const std::string path =
      std::string(KESTREL_SHARED_DIR) + "/data/calib/zr300_raven/nonlinear_mpc_50hz.yaml";
  YAML::Node flown;
  try {
    flown = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    GTEST_SKIP() << "shared data absent: " << path;
  }
  const NmpcOptions o;
  auto deg = [](const YAML::Node& n) {
    const std::string s = n.as<std::string>();
    return std::stod(s.substr(s.find('(') + 1)) * kRadPerDeg;
  };
  EXPECT_DOUBLE_EQ(o.roll_time_constant_s, flown["roll_time_constant"].as<double>());
  EXPECT_DOUBLE_EQ(o.pitch_time_constant_s, flown["pitch_time_constant"].as<double>());
  EXPECT_DOUBLE_EQ(o.roll_gain, flown["roll_gain"].as<double>());
  EXPECT_DOUBLE_EQ(o.pitch_gain, flown["pitch_gain"].as<double>());
  EXPECT_DOUBLE_EQ(o.drag_per_thrust_xy.x(), flown["linear_drag_coefficients"][0].as<double>());
  EXPECT_DOUBLE_EQ(o.drag_per_thrust_xy.y(), flown["linear_drag_coefficients"][1].as<double>());
  EXPECT_DOUBLE_EQ(o.position_weight.x(), flown["q_x"].as<double>());
  EXPECT_DOUBLE_EQ(o.position_weight.y(), flown["q_y"].as<double>());
  EXPECT_DOUBLE_EQ(o.position_weight.z(), flown["q_z"].as<double>());
  EXPECT_DOUBLE_EQ(o.velocity_weight.x(), flown["q_vx"].as<double>());
  EXPECT_DOUBLE_EQ(o.velocity_weight.z(), flown["q_vz"].as<double>());
  EXPECT_DOUBLE_EQ(o.attitude_weight.x(), flown["q_roll"].as<double>());
  EXPECT_DOUBLE_EQ(o.attitude_weight.y(), flown["q_pitch"].as<double>());
  EXPECT_DOUBLE_EQ(o.input_weight.x(), flown["r_roll"].as<double>());
  EXPECT_DOUBLE_EQ(o.input_weight.y(), flown["r_pitch"].as<double>());
  EXPECT_DOUBLE_EQ(o.input_weight.z(), flown["r_thrust"].as<double>());
  EXPECT_NEAR(o.roll_max_rad, deg(flown["roll_max"]), 1e-15);
  EXPECT_NEAR(o.pitch_max_rad, deg(flown["pitch_max"]), 1e-15);
  EXPECT_DOUBLE_EQ(o.thrust_min_mps2, flown["thrust_min"].as<double>());
  EXPECT_DOUBLE_EQ(o.thrust_max_mps2, flown["thrust_max"].as<double>());
  EXPECT_DOUBLE_EQ(o.yaw_gain_per_s, flown["K_yaw"].as<double>());
  EXPECT_DOUBLE_EQ(o.control_period_s, flown["sampling_time"].as<double>());
  EXPECT_DOUBLE_EQ(o.prediction_step_s, flown["prediction_sampling_time"].as<double>());
}

TEST(NmpcOptions, RoundTripsThroughItsYaml) {
  NmpcOptions o;
  o.horizon_steps = 15;
  o.position_weight = Eigen::Vector3d(1, 2, 3);
  o.roll_max_rad = 20.0 * kRadPerDeg;
  expect_equal(parse_nmpc_options(o.to_yaml()), o);
}

void expect_error(const std::string& yaml, const std::string& needle) {
  try {
    parse_nmpc_options(yaml, "test.yaml");
    ADD_FAILURE() << "no error for: " << yaml;
  } catch (const config::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_NE(what.find("test.yaml"), std::string::npos) << what;
  }
}

TEST(NmpcOptions, ErrorsNameTheFileAndTheKey) {
  expect_error("horizon_stepz: 20\n", "test.yaml:1:1: horizon_stepz: unknown key");
  expect_error("weights: {position: [1, 2]}\n",
               "test.yaml:1:11: weights.position: expected a sequence of 3 numbers");
  expect_error("weights: {input: [1, 0, 1]}\n", "weights.input");
  expect_error("bounds: {thrust_max_mps2: 9}\n", "hover thrust");
  expect_error("model: {roll_gain: abc}\n", "test.yaml:1:9: model.roll_gain: expected a number");
  expect_error("model: {roll_tau: 1}\n", "model.roll_tau: unknown key");
  expect_error("horizon_steps: 0\n", "horizon_steps");
  expect_error("a: [\n", "invalid YAML");
  EXPECT_THROW(load_nmpc_options("/nonexistent/nmpc.yaml"), config::Error);
}

}  // namespace
}  // namespace kestrel::control
