#include "daemon/control/nmpc_options.h"

#include <cmath>
#include <sstream>

#include "daemon/control/yaml_fields.h"

namespace kestrel::control {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr int kMaxHorizonSteps = 200;

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw OptionsError("nmpc options: '" + field + "': " + what);
}

template <class V>
bool all_nonnegative(const V& v) {
  return v.allFinite() && (v.array() >= 0.0).all();
}

NmpcOptions read(const YAML::Node& root, const std::string& where) {
  NmpcOptions o;
  detail::YamlFields f(root, where);
  f.get("horizon_steps", &o.horizon_steps);
  f.get("prediction_step_s", &o.prediction_step_s);
  f.get("control_period_s", &o.control_period_s);
  f.get("gravity_mps2", &o.gravity_mps2);
  {
    auto m = f.section("model");
    m.get("roll_time_constant_s", &o.roll_time_constant_s);
    m.get("pitch_time_constant_s", &o.pitch_time_constant_s);
    m.get("roll_gain", &o.roll_gain);
    m.get("pitch_gain", &o.pitch_gain);
    m.get("drag_per_thrust_xy", &o.drag_per_thrust_xy);
    m.finish();
  }
  {
    auto w = f.section("weights");
    w.get("position", &o.position_weight);
    w.get("velocity", &o.velocity_weight);
    w.get("attitude", &o.attitude_weight);
    w.get("input", &o.input_weight);
    w.finish();
  }
  {
    auto b = f.section("bounds");
    double roll_max_deg = o.roll_max_rad / kRadPerDeg;
    double pitch_max_deg = o.pitch_max_rad / kRadPerDeg;
    b.get("roll_max_deg", &roll_max_deg);
    b.get("pitch_max_deg", &pitch_max_deg);
    o.roll_max_rad = roll_max_deg * kRadPerDeg;
    o.pitch_max_rad = pitch_max_deg * kRadPerDeg;
    b.get("thrust_min_mps2", &o.thrust_min_mps2);
    b.get("thrust_max_mps2", &o.thrust_max_mps2);
    b.finish();
  }
  {
    auto y = f.section("yaw");
    y.get("gain_per_s", &o.yaw_gain_per_s);
    y.get("rate_limit_radps", &o.yaw_rate_limit_radps);
    y.finish();
  }
  {
    auto s = f.section("solver");
    s.get("max_qp_iterations", &o.max_qp_iterations);
    s.get("qp_tolerance", &o.qp_tolerance);
    s.finish();
  }
  f.finish();
  try {
    o.validate();
  } catch (const OptionsError& e) {
    throw OptionsError(where + ": " + e.what());
  }
  return o;
}

}  // namespace

void NmpcOptions::validate() const {
  require(horizon_steps >= 1 && horizon_steps <= kMaxHorizonSteps, "horizon_steps",
          "must be in 1.." + std::to_string(kMaxHorizonSteps));
  require(std::isfinite(prediction_step_s) && prediction_step_s > 0.0, "prediction_step_s",
          "must be > 0");
  require(std::isfinite(control_period_s) && control_period_s > 0.0 &&
              control_period_s <= prediction_step_s,
          "control_period_s", "must be in (0, prediction_step_s]");
  require(std::isfinite(gravity_mps2) && gravity_mps2 > 0.0, "gravity_mps2", "must be > 0");
  require(std::isfinite(roll_time_constant_s) && roll_time_constant_s > 0.0,
          "model.roll_time_constant_s", "must be > 0");
  require(std::isfinite(pitch_time_constant_s) && pitch_time_constant_s > 0.0,
          "model.pitch_time_constant_s", "must be > 0");
  require(std::isfinite(roll_gain) && roll_gain > 0.0, "model.roll_gain", "must be > 0");
  require(std::isfinite(pitch_gain) && pitch_gain > 0.0, "model.pitch_gain", "must be > 0");
  require(all_nonnegative(drag_per_thrust_xy) && (drag_per_thrust_xy.array() < 1.0).all(),
          "model.drag_per_thrust_xy", "must be in [0, 1)");
  require(all_nonnegative(position_weight), "weights.position", "must be >= 0");
  require(all_nonnegative(velocity_weight), "weights.velocity", "must be >= 0");
  require(all_nonnegative(attitude_weight), "weights.attitude", "must be >= 0");
  require(input_weight.allFinite() && (input_weight.array() > 0.0).all(), "weights.input",
          "must be > 0 (R positive definite)");
  require(std::isfinite(roll_max_rad) && roll_max_rad > 0.0 && roll_max_rad < 0.5 * kPi,
          "bounds.roll_max_deg", "must be in (0, 90) deg");
  require(std::isfinite(pitch_max_rad) && pitch_max_rad > 0.0 && pitch_max_rad < 0.5 * kPi,
          "bounds.pitch_max_deg", "must be in (0, 90) deg");
  require(std::isfinite(thrust_min_mps2) && thrust_min_mps2 >= 0.0, "bounds.thrust_min_mps2",
          "must be >= 0");
  require(std::isfinite(thrust_max_mps2) && thrust_max_mps2 > thrust_min_mps2,
          "bounds.thrust_max_mps2", "must be > thrust_min_mps2");
  require(thrust_min_mps2 < gravity_mps2 && gravity_mps2 < thrust_max_mps2, "bounds",
          "hover thrust (gravity_mps2) must lie strictly inside [thrust_min, thrust_max]");
  require(std::isfinite(yaw_gain_per_s) && yaw_gain_per_s >= 0.0, "yaw.gain_per_s",
          "must be >= 0");
  require(std::isfinite(yaw_rate_limit_radps) && yaw_rate_limit_radps > 0.0,
          "yaw.rate_limit_radps", "must be > 0");
  require(max_qp_iterations >= 1, "solver.max_qp_iterations", "must be >= 1");
  require(std::isfinite(qp_tolerance) && qp_tolerance > 0.0, "solver.qp_tolerance",
          "must be > 0");
}

std::string NmpcOptions::to_yaml() const {
  std::ostringstream out;
  out.precision(10);
  auto list = [&out](const auto& v) {
    out << "[";
    for (Eigen::Index i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v[i];
    out << "]";
  };
  out << "horizon_steps: " << horizon_steps << "\n"
      << "prediction_step_s: " << prediction_step_s << "\n"
      << "control_period_s: " << control_period_s << "\n"
      << "gravity_mps2: " << gravity_mps2 << "\n"
      << "model:\n"
      << "  roll_time_constant_s: " << roll_time_constant_s << "\n"
      << "  pitch_time_constant_s: " << pitch_time_constant_s << "\n"
      << "  roll_gain: " << roll_gain << "\n"
      << "  pitch_gain: " << pitch_gain << "\n"
      << "  drag_per_thrust_xy: ";
  list(drag_per_thrust_xy);
  out << "\nweights:\n  position: ";
  list(position_weight);
  out << "\n  velocity: ";
  list(velocity_weight);
  out << "\n  attitude: ";
  list(attitude_weight);
  out << "\n  input: ";
  list(input_weight);
  out << "\nbounds:\n"
      << "  roll_max_deg: " << roll_max_rad / kRadPerDeg << "\n"
      << "  pitch_max_deg: " << pitch_max_rad / kRadPerDeg << "\n"
      << "  thrust_min_mps2: " << thrust_min_mps2 << "\n"
      << "  thrust_max_mps2: " << thrust_max_mps2 << "\n"
      << "yaw:\n"
      << "  gain_per_s: " << yaw_gain_per_s << "\n"
      << "  rate_limit_radps: " << yaw_rate_limit_radps << "\n"
      << "solver:\n"
      << "  max_qp_iterations: " << max_qp_iterations << "\n"
      << "  qp_tolerance: " << qp_tolerance << "\n";
  return out.str();
}

ModelParams NmpcOptions::model_params(const Eigen::Vector3d& external_accel_w_mps2,
                                      double yaw_rate_radps) const {
  ModelParams p;
  p.roll_time_constant_s = roll_time_constant_s;
  p.pitch_time_constant_s = pitch_time_constant_s;
  p.roll_gain = roll_gain;
  p.pitch_gain = pitch_gain;
  p.drag_per_thrust_xy = drag_per_thrust_xy;
  p.gravity_mps2 = gravity_mps2;
  p.external_accel_w_mps2 = external_accel_w_mps2;
  p.yaw_rate_radps = yaw_rate_radps;
  return p;
}

NmpcOptions load_nmpc_options(const std::string& path) {
  return read(detail::load_yaml_file(path), path);
}

NmpcOptions parse_nmpc_options(const std::string& yaml_text, const std::string& source_name) {
  return read(detail::parse_yaml_text(yaml_text, source_name), source_name);
}

}  // namespace kestrel::control
