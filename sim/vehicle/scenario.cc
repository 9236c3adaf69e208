#include "sim/vehicle/scenario.h"

#include "common/config/config.h"
#include "common/config/writer.h"

#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

namespace kestrel::sim {
namespace {

// Every scenario key, its type and its valid range is listed once, in the visit_* functions below.
// Three visitors walk them: the YAML loader (with file/line errors), the range validator of
// programmatically built scenarios, and the YAML writer of the effective configuration.

template <class S, class V>
void visit_vehicle(S& p, V& v) {
  v.number("mass_kg", p.mass_kg, 0.3, 30.0);
  v.number("gravity_mps2", p.gravity_mps2, 9.0, 10.5);
  v.number("max_thrust_N", p.max_thrust_N, 5.0, 500.0);
  v.number("thrust_time_constant_s", p.thrust_time_constant_s, 0.001, 1.0);
  v.section("thrust_map", [&](V& s) {
    s.number("offset_pct", p.thrust_map_offset_pct, -50.0, 50.0);
    s.number("slope_pct_per_N", p.thrust_map_slope_pct_per_N, 0.01, 20.0);
  });
  v.section("drag", [&](V& s) {
    s.number("linear_per_thrust_spm", p.drag_linear_per_thrust_spm, 0.0, 1.0);
    s.vec3("quadratic_Ns2pm2", p.drag_quadratic_Ns2pm2, 0.0, 5.0);
  });
  v.section("attitude", [&](V& s) {
    s.number("natural_frequency_radps", p.attitude_natural_frequency_radps, 0.5, 100.0);
    s.number("damping", p.attitude_damping, 0.05, 5.0);
    s.number("gain", p.attitude_gain, 0.5, 1.5);
  });
  v.section("yaw_rate", [&](V& s) {
    s.number("time_constant_s", p.yaw_rate_time_constant_s, 0.005, 5.0);
    s.number("gain", p.yaw_rate_gain, 0.5, 1.5);
  });
  v.number("ground_friction", p.ground_friction, 0.0, 3.0);
}

template <class S, class V>
void visit_battery(S& p, V& v) {
  v.number("capacity_mAh", p.capacity_mAh, 100.0, 100000.0);
  v.integer("cells", p.cells, 1, 24);
  v.number("cell_full_V", p.cell_full_V, 2.0, 5.0);
  v.number("cell_empty_V", p.cell_empty_V, 2.0, 5.0);
  v.number("internal_resistance_ohm", p.internal_resistance_ohm, 0.0, 1.0);
  v.number("avionics_power_W", p.avionics_power_W, 0.0, 500.0);
  v.number("rotor_disk_area_m2", p.rotor_disk_area_m2, 0.01, 10.0);
  v.number("air_density_kgpm3", p.air_density_kgpm3, 0.5, 1.5);
  v.number("propulsion_efficiency", p.propulsion_efficiency, 0.05, 1.0);
  v.number("initial_pct", p.initial_pct, 0.0, 100.0);
}

template <class S, class V>
void visit_quirks(S& p, V& v) {
  v.section("auto_trim", [&](V& s) {
    s.boolean("enabled", p.auto_trim_enabled);
    s.vec2("cog_offset_b_m", p.cog_offset_b_m, -0.2, 0.2);
    s.number("tilt_per_cog_offset_deg_per_m", p.trim_tilt_per_cog_offset_deg_per_m, 0.0, 1000.0);
  });
  v.section("dead_zone", [&](V& s) {
    s.boolean("enabled", p.dead_zone_enabled);
    s.number("roll_pitch_deg", p.dead_zone_roll_pitch_deg, 0.0, 10.0);
    s.number("yaw_rate_degps", p.dead_zone_yaw_rate_degps, 0.0, 50.0);
    s.number("thrust_pct", p.dead_zone_thrust_pct, 0.0, 20.0);
    s.number("velocity_mps", p.dead_zone_velocity_mps, 0.0, 2.0);
    s.number("stick", p.dead_zone_stick, 0.0, 0.5);
  });
}

template <class S, class V>
void visit_fan(S& p, V& v) {
  v.vec3("position_w_m", p.position_w_m, -1000.0, 1000.0);
  v.vec3("direction_w", p.direction_w, -1.0, 1.0);
  v.number("speed_at_reference_mps", p.speed_at_reference_mps, 0.0, 40.0);
  v.number("reference_distance_m", p.reference_distance_m, 0.1, 100.0);
  v.number("outlet_radius_m", p.outlet_radius_m, 0.05, 10.0);
  v.number("spread_rate", p.spread_rate, 0.0, 1.0);
}

// The wind section minus its preset key (handled by the loader: a preset fills these first).
template <class S, class V>
void visit_wind_fields(S& p, V& v) {
  v.vec3("mean_w_mps", p.mean_w_mps, -40.0, 40.0);
  v.vec3("gust_std_mps", p.gust_std_mps, 0.0, 20.0);
  v.number("gust_time_constant_s", p.gust_time_constant_s, 0.05, 600.0);
  v.boolean("fan_enabled", p.fan_enabled);
  v.section("fan", [&](V& s) { visit_fan(p.fan, s); });
}

template <class S, class V>
void visit_sensors(S& p, V& v) {
  v.section("n1", [&](V& s) {
    s.number("accel_std_mps2", p.n1_accel_std_mps2, 0.0, 5.0);
    s.number("gyro_std_radps", p.n1_gyro_std_radps, 0.0, 1.0);
    s.number("velocity_std_mps", p.n1_velocity_std_mps, 0.0, 5.0);
    s.number("attitude_std_rad", p.n1_attitude_std_rad, 0.0, 0.5);
  });
  v.section("zr300", [&](V& s) {
    s.number("gyro_noise_density", p.zr300_gyro_noise_density, 0.0, 1.0);
    s.number("gyro_bias_random_walk", p.zr300_gyro_bias_random_walk, 0.0, 1.0);
    s.number("accel_noise_density", p.zr300_accel_noise_density, 0.0, 1.0);
    s.number("accel_bias_random_walk", p.zr300_accel_bias_random_walk, 0.0, 1.0);
  });
}

template <class S, class V>
void visit_initial(S& p, V& v) {
  v.vec3("position_w_m", p.position_w_m, -10000.0, 10000.0);
  v.vec3("velocity_w_mps", p.velocity_w_mps, -20.0, 20.0);
  v.number("yaw_deg", p.yaw_deg, -360.0, 360.0);
}

template <class S, class V>
void visit_n1(S& p, V& v) {
  v.mode("mode_switch", p.mode_switch);
  v.number("setpoint_hold_s", p.setpoint_hold_s, 0.0, 10.0);
  v.number("takeoff_height_m", p.takeoff_height_m, 0.3, 10.0);
  v.number("takeoff_climb_mps", p.takeoff_climb_mps, 0.1, 4.0);
  v.number("landing_descent_mps", p.landing_descent_mps, 0.1, 4.0);
  v.number("landed_confirm_s", p.landed_confirm_s, 0.0, 10.0);
  v.number("motor_off_delay_s", p.motor_off_delay_s, 0.0, 30.0);
  v.number("finish_landing_s", p.finish_landing_s, 0.0, 30.0);
  v.number("motor_start_throttle_pct", p.motor_start_throttle_pct, 10.0, 100.0);
  v.section("velocity_loop", [&](V& s) {
    s.number("gain_per_s", p.velocity_gain_per_s, 0.0, 20.0);
    s.number("integral_gain_per_s2", p.velocity_integral_gain_per_s2, 0.0, 20.0);
    s.number("vertical_gain_per_s", p.vertical_velocity_gain_per_s, 0.0, 20.0);
    s.number("vertical_integral_gain_per_s2", p.vertical_integral_gain_per_s2, 0.0, 20.0);
    s.number("height_gain_per_s", p.height_gain_per_s, 0.0, 20.0);
    s.number("yaw_angle_gain_per_s", p.yaw_angle_gain_per_s, 0.0, 20.0);
    s.number("max_tilt_deg", p.max_tilt_deg, 1.0, 30.0);
  });
  v.section("remote", [&](V& s) {
    s.number("stick_max_velocity_mps", p.stick_max_velocity_mps, 0.1, 20.0);
    s.number("stick_max_climb_mps", p.stick_max_climb_mps, 0.1, 4.0);
    s.number("stick_full_attitude_deg", p.stick_full_attitude_deg, 5.0, 45.0);
    s.number("stick_full_yaw_rate_degps", p.stick_full_yaw_rate_degps, 10.0, 300.0);
  });
  v.section("gps", [&](V& s) {
    s.boolean("available", p.gps_available);
    s.number("home_latitude_deg", p.home_latitude_deg, -90.0, 90.0);
    s.number("home_longitude_deg", p.home_longitude_deg, -180.0, 180.0);
    s.number("home_altitude_m", p.home_altitude_m, -500.0, 9000.0);
  });
}

template <class S, class V>
void visit_zr300(S& p, V& v) {
  v.boolean("enabled", p.enabled);
  v.section("camera", [&](V& s) {
    s.number("fps", p.fps, 1.0, 60.0);
    s.number("exposure_ms", p.exposure_ms, 0.05, 30.0);
    s.number("noise_std", p.image_noise_std, 0.0, 50.0);
    s.integer("blur_samples", p.blur_samples, 1, 16);
    s.number("brightness_gain", p.brightness_gain, 0.05, 5.0);
    s.vec3("position_b_m", p.camera_position_b_m, -2.0, 2.0);
    s.vec3("tilt_rpy_deg", p.camera_tilt_rpy_deg, -90.0, 90.0);
    s.number("timeshift_cam_imu_s", p.timeshift_cam_imu_s, -0.5, 0.5);
  });
  v.section("imu", [&](V& s) {
    s.number("gyro_rate_hz", p.gyro_rate_hz, 10.0, 1000.0);
    s.number("accel_rate_hz", p.accel_rate_hz, 10.0, 1000.0);
    s.boolean("intrinsics_enabled", p.imu_intrinsics_enabled);
    s.number("gyro_delay_s", p.gyro_delay_s, -0.1, 0.1);
    s.number("accel_delay_s", p.accel_delay_s, -0.1, 0.1);
    s.number("gyro_initial_bias_std_radps", p.gyro_initial_bias_std_radps, 0.0, 1.0);
    s.number("accel_initial_bias_std_mps2", p.accel_initial_bias_std_mps2, 0.0, 5.0);
    s.vec3("position_c_m", p.imu_position_c_m, -0.5, 0.5);
    s.vec3("rpy_c_deg", p.imu_rpy_c_deg, -180.0, 180.0);
  });
  v.section("clock", [&](V& s) {
    s.number("camera_offset_ms", p.camera_clock_offset_ms, -1e6, 1e6);
    s.number("camera_drift_ppm", p.camera_clock_drift_ppm, -1000.0, 1000.0);
    s.number("imu_offset_ms", p.imu_clock_offset_ms, -1e6, 1e6);
    s.number("imu_drift_ppm", p.imu_clock_drift_ppm, -1000.0, 1000.0);
    s.number("image_latency_ms", p.image_latency_ms, 0.0, 200.0);
    s.number("motion_latency_ms", p.motion_latency_ms, 0.0, 100.0);
    s.number("arrival_jitter_ms", p.arrival_jitter_ms, 0.0, 20.0);
  });
  v.section("texture", [&](V& s) {
    s.choice("kind", p.texture, {"procedural", "euroc_mosaic"});
    s.text("images", p.texture_images);
    s.number("texel_size_m", p.texel_size_m, 0.0005, 0.1);
    s.integer("size_texels", p.texture_size_texels, 256, 8192);
    s.integer("seed", p.texture_seed, 0, INT64_MAX);
  });
}

template <class S, class V>
void visit_motion(S& p, V& v) {
  v.choice("mode", p.mode, {"physics", "scripted"});
  v.text("mission", p.mission);
  v.number("start_hold_s", p.start_hold_s, 0.0, 600.0);
  v.number("end_hold_s", p.end_hold_s, 0.0, 600.0);
}

// One wall and one box of `world:`; the lists themselves are read by load_world / write_world.
constexpr double kWorldExtentM = 1000.0;  // |x|, |y|, |z| of anything in the world
template <class S, class V>
void visit_wall(S& p, V& v) {
  v.vec2("from_w_m", p.from_w_m, -kWorldExtentM, kWorldExtentM);
  v.vec2("to_w_m", p.to_w_m, -kWorldExtentM, kWorldExtentM);
  v.number("height_m", p.height_m, 0.01, 100.0);
}
template <class S, class V>
void visit_box(S& p, V& v) {
  v.vec3("center_w_m", p.center_w_m, -kWorldExtentM, kWorldExtentM);
  v.vec3("size_m", p.size_m, 0.01, 100.0);
  v.number("yaw_deg", p.yaw_deg, -360.0, 360.0);
}
constexpr double kMinWallLengthM = 0.01;

const std::set<std::string> kWindPresets = {"none", "calm", "fan", "outdoor", "custom"};

std::string fmt_number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  std::string s(buf);
  // Keep a decimal point so that the value reads back as a number of the same kind.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// ---- Range validation of a built scenario ----
class RangeCheck {
 public:
  explicit RangeCheck(std::string prefix) : prefix_(std::move(prefix)) {}
  void number(const char* key, double x, double lo, double hi) const {
    if (!(x >= lo && x <= hi)) fail(key, fmt_number(x), lo, hi);
  }
  void integer(const char* key, int64_t x, int64_t lo, int64_t hi) const {
    if (x < lo || x > hi) fail(key, std::to_string(x), static_cast<double>(lo), static_cast<double>(hi));
  }
  void integer(const char* key, int x, int64_t lo, int64_t hi) const { integer(key, int64_t{x}, lo, hi); }
  void integer(const char* key, uint64_t x, int64_t lo, int64_t hi) const {
    integer(key, static_cast<int64_t>(x), lo, hi);
  }
  void vec3(const char* key, const Eigen::Vector3d& x, double lo, double hi) const {
    for (int i = 0; i < 3; ++i) number(key, x[i], lo, hi);
  }
  void vec2(const char* key, const Eigen::Vector2d& x, double lo, double hi) const {
    for (int i = 0; i < 2; ++i) number(key, x[i], lo, hi);
  }
  void boolean(const char*, bool) const {}
  void mode(const char*, ModeSwitch) const {}
  void text(const char*, const std::string&) const {}
  void choice(const char* key, const std::string& x, const std::vector<std::string>& allowed) const {
    if (std::find(allowed.begin(), allowed.end(), x) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw std::invalid_argument(prefix_ + key + " = '" + x + "' is not one of " + list);
    }
  }
  template <class F>
  void section(const char* key, F&& f) const {
    RangeCheck sub(prefix_ + key + ".");
    f(sub);
  }

 private:
  [[noreturn]] void fail(const char* key, const std::string& value, double lo, double hi) const {
    throw std::invalid_argument(prefix_ + key + " = " + value + " is out of range [" +
                                fmt_number(lo) + ", " + fmt_number(hi) + "]");
  }
  std::string prefix_;
};

// ---- YAML writer ----
class YamlWriter {
 public:
  YamlWriter(std::ostringstream& out, int indent) : out_(out), indent_(indent) {}
  void number(const char* key, double x, double, double) { line(key) << fmt_number(x) << "\n"; }
  template <class I>
  void integer(const char* key, I x, int64_t, int64_t) { line(key) << x << "\n"; }
  void vec3(const char* key, const Eigen::Vector3d& x, double, double) {
    line(key) << "[" << fmt_number(x[0]) << ", " << fmt_number(x[1]) << ", " << fmt_number(x[2])
              << "]\n";
  }
  void vec2(const char* key, const Eigen::Vector2d& x, double, double) {
    line(key) << "[" << fmt_number(x[0]) << ", " << fmt_number(x[1]) << "]\n";
  }
  void boolean(const char* key, bool b) { line(key) << (b ? "true" : "false") << "\n"; }
  void mode(const char* key, ModeSwitch m) { line(key) << to_string(m) << "\n"; }
  // Quoted and escaped as the config writer does (a path may hold a backslash or a quote).
  void text(const char* key, const std::string& s) { line(key) << config::detail::format_string(s) << "\n"; }
  void choice(const char* key, const std::string& s, const std::vector<std::string>&) { text(key, s); }
  template <class F>
  void section(const char* key, F&& f) {
    out_ << std::string(static_cast<size_t>(indent_), ' ') << key << ":\n";
    YamlWriter sub(out_, indent_ + 2);
    f(sub);
  }

 private:
  std::ostringstream& line(const char* key) {
    out_ << std::string(static_cast<size_t>(indent_), ' ') << key << ": ";
    return out_;
  }
  std::ostringstream& out_;
  int indent_;
};

// ---- Loader over common/config (file:line:column: key.path: what) ----
const config::EnumNames<ModeSwitch> kModeNames = {
    {"F", ModeSwitch::kF}, {"P", ModeSwitch::kP}, {"A", ModeSwitch::kA}};

class ConfigLoader {
 public:
  // A missing key is remembered and reported only after the unknown keys of the whole file, so
  // that a misspelt key reads as "unknown key" rather than as the key it should have been.
  struct Pending {
    std::optional<config::Error> missing;
  };
  ConfigLoader(config::Reader r, bool required, Pending& pending)
      : r_(std::move(r)), required_(required), pending_(pending) {}

  void number(const char* key, double& out, double lo, double hi) {
    if (present(key)) out = r_.required<double>(key, config::Range{lo, hi});
  }
  template <class I>
  void integer(const char* key, I& out, int64_t lo, int64_t hi) {
    if (present(key)) {
      out = r_.required<I>(key, config::Range{static_cast<double>(lo), static_cast<double>(hi)});
    }
  }
  void vec3(const char* key, Eigen::Vector3d& out, double lo, double hi) {
    if (present(key)) out = r_.required<Eigen::Vector3d>(key, config::Range{lo, hi});
  }
  void vec2(const char* key, Eigen::Vector2d& out, double lo, double hi) {
    if (present(key)) out = r_.required<Eigen::Vector2d>(key, config::Range{lo, hi});
  }
  void boolean(const char* key, bool& out) {
    if (present(key)) out = r_.required<bool>(key);
  }
  void mode(const char* key, ModeSwitch& out) {
    if (present(key)) out = r_.required_enum<ModeSwitch>(key, kModeNames);
  }
  void text(const char* key, std::string& out) {
    if (present(key)) out = r_.required<std::string>(key);
  }
  void choice(const char* key, std::string& out, const std::vector<std::string>& allowed) {
    if (present(key)) out = r_.required<std::string>(key, config::OneOf{allowed});
  }
  template <class F>
  void section(const char* key, F&& f) {
    if (!present(key)) {
      if (!required_) return;
      // Missing section in a full file: still read it (empty) so that its keys are reported.
    }
    ConfigLoader sub(r_.optional_child(key), required_, pending_);
    f(sub);
  }
  bool has(const char* key) const { return r_.has(key); }
  void set_required(bool required) { required_ = required; }
  config::Reader& reader() { return r_; }

 private:
  bool present(const char* key) {
    if (r_.has(key)) return true;
    if (required_ && !pending_.missing) pending_.missing = r_.error(key, "missing key");
    return false;
  }
  config::Reader r_;
  bool required_;
  Pending& pending_;
};

template <class S, class V>
void visit_scenario_sections(S& s, V& v) {
  v.section("vehicle", [&](V& x) { visit_vehicle(s.vehicle, x); });
  v.section("battery", [&](V& x) { visit_battery(s.battery, x); });
  v.section("quirks", [&](V& x) { visit_quirks(s.quirks, x); });
  v.section("sensors", [&](V& x) { visit_sensors(s.sensors, x); });
  v.section("initial", [&](V& x) { visit_initial(s.initial, x); });
  v.section("n1", [&](V& x) { visit_n1(s.n1, x); });
  v.section("zr300", [&](V& x) { visit_zr300(s.zr300, x); });
  v.section("motion", [&](V& x) { visit_motion(s.motion, x); });
}

void load_wind(ConfigLoader& top, WindParams& wind) {
  top.section("wind", [&](ConfigLoader& w) {
    std::string preset = wind.preset;
    const bool preset_given = w.has("preset");
    w.text("preset", preset);  // required in a full file; an overlay may keep the base's
    if (!kWindPresets.count(preset)) {
      throw w.reader().error("preset", "unknown preset '" + preset +
                                           "' (none, calm, fan, outdoor or custom)");
    }
    if (preset != "custom") {
      if (preset_given) wind = wind_preset(preset);
      w.set_required(false);  // a preset's values may be overridden one by one
    }
    wind.preset = preset;
    visit_wind_fields(wind, w);
  });
}

// `world:` (optional in every file): a list given replaces the base's; every item lists all its
// keys.
void load_world(config::Reader& r, WorldParams& world) {
  if (!r.has("world")) return;
  config::Reader w = r.child("world");
  world.texture_seed = w.optional<uint64_t>("texture_seed", world.texture_seed,
                                            config::Range{0.0, static_cast<double>(INT64_MAX)});
  ConfigLoader::Pending pending;
  if (w.has("walls")) {
    world.walls.clear();
    for (config::Reader item : w.child_list("walls")) {
      WallParams wall;
      ConfigLoader l(item, /*required=*/true, pending);
      visit_wall(wall, l);
      if (pending.missing) throw *pending.missing;
      if ((wall.to_w_m - wall.from_w_m).norm() < kMinWallLengthM) {
        throw item.error("to_w_m", "the wall is shorter than " + fmt_number(kMinWallLengthM) +
                                       " m (to_w_m too close to from_w_m)");
      }
      world.walls.push_back(wall);
    }
  }
  if (w.has("boxes")) {
    world.boxes.clear();
    for (config::Reader item : w.child_list("boxes")) {
      BoxParams box;
      ConfigLoader l(item, /*required=*/true, pending);
      visit_box(box, l);
      if (pending.missing) throw *pending.missing;
      world.boxes.push_back(box);
    }
  }
}

void write_world(const WorldParams& world, std::ostringstream& out) {
  out << "world:\n  texture_seed: " << world.texture_seed << "\n";
  out << "  walls:" << (world.walls.empty() ? " []" : "") << "\n";
  for (const WallParams& wall : world.walls) {
    std::ostringstream item;
    YamlWriter y(item, 6);
    visit_wall(wall, y);
    std::string text = item.str();
    text.replace(4, 2, "- ");  // the first key opens the list item
    out << text;
  }
  out << "  boxes:" << (world.boxes.empty() ? " []" : "") << "\n";
  for (const BoxParams& box : world.boxes) {
    std::ostringstream item;
    YamlWriter y(item, 6);
    visit_box(box, y);
    std::string text = item.str();
    text.replace(4, 2, "- ");
    out << text;
  }
}

Scenario load_node(const std::function<config::Node()>& load, const std::string& path, int depth);

Scenario load_file(const std::string& path, int depth) {
  return load_node([&] { return config::load_file(path); }, path, depth);
}

// `path` names the text in messages; `extends` and relative paths are resolved from its folder.
Scenario load_node(const std::function<config::Node()>& load, const std::string& path, int depth) {
  if (depth > 8) throw ScenarioError(path + ": extends: chain deeper than 8 files (a cycle?)");
  try {
    const config::Node root = load();
    config::Reader r = root.reader();
    Scenario s;
    bool required = true;
    if (r.has("extends")) {
      const std::string base = r.required<std::string>("extends");
      const std::filesystem::path base_path =
          std::filesystem::path(path).parent_path() / std::filesystem::path(base);
      try {
        s = load_file(base_path.string(), depth + 1);
      } catch (const ScenarioError& e) {
        throw r.error("extends", std::string("in the base file: ") + e.what());
      }
      required = false;
    }
    ConfigLoader::Pending pending;
    ConfigLoader top(r, required, pending);
    s.source_file = path;
    top.text("name", s.name);
    top.integer("seed", s.seed, 0, INT64_MAX);
    visit_scenario_sections(s, top);
    load_wind(top, s.wind);
    load_world(r, s.world);
    // Paths in the file are relative to the file's folder.
    const auto resolve = [&](const char* section, const char* key, std::string& value) {
      if (!r.has(section) || value.empty()) return;
      config::Reader sec = r.optional_child(section);
      if (!sec.has(key)) return;
      const std::filesystem::path given(value);
      if (given.is_relative()) {
        value = std::filesystem::absolute(std::filesystem::path(path).parent_path() / given)
                    .lexically_normal()
                    .string();
      }
    };
    resolve("motion", "mission", s.motion.mission);
    if (r.has("zr300") && r.optional_child("zr300").has("texture")) {
      config::Reader z = r.optional_child("zr300");
      config::Reader t = z.optional_child("texture");
      if (t.has("images") && !s.zr300.texture_images.empty() &&
          std::filesystem::path(s.zr300.texture_images).is_relative()) {
        s.zr300.texture_images =
            std::filesystem::absolute(std::filesystem::path(path).parent_path() / s.zr300.texture_images)
                .lexically_normal()
                .string();
      }
    }
    if (s.motion.scripted() && s.motion.mission.empty()) {
      throw r.error("motion", "mode: scripted needs a mission file (motion.mission)");
    }
    r.finish();
    if (pending.missing) throw *pending.missing;
    try {
      s.validate();
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(path + ":1: " + e.what());
    }
    return s;
  } catch (const config::Error& e) {
    throw ScenarioError(e.what());
  }
}

}  // namespace

void VehicleParams::validate() const {
  RangeCheck c("vehicle.");
  visit_vehicle(*this, c);
}
void BatteryParams::validate() const {
  RangeCheck c("battery.");
  visit_battery(*this, c);
  if (cell_empty_V >= cell_full_V) {
    throw std::invalid_argument("battery.cell_empty_V must be below battery.cell_full_V");
  }
}
void QuirkParams::validate() const {
  RangeCheck c("quirks.");
  visit_quirks(*this, c);
}
void WindParams::validate() const {
  if (!kWindPresets.count(preset)) throw std::invalid_argument("wind.preset: unknown '" + preset + "'");
  RangeCheck c("wind.");
  visit_wind_fields(*this, c);
  if (fan_enabled && fan.direction_w.norm() < 0.1) {
    throw std::invalid_argument("wind.fan.direction_w must not be (close to) zero");
  }
}
void SensorNoiseParams::validate() const {
  RangeCheck c("sensors.");
  visit_sensors(*this, c);
}
void InitialState::validate() const {
  RangeCheck c("initial.");
  visit_initial(*this, c);
  if (position_w_m.z() < 0.0) throw std::invalid_argument("initial.position_w_m: z below the ground");
}
void Zr300Params::validate() const {
  RangeCheck c("zr300.");
  visit_zr300(*this, c);
}
void WorldParams::validate() const {
  for (size_t i = 0; i < walls.size(); ++i) {
    const std::string prefix = "world.walls[" + std::to_string(i) + "].";
    RangeCheck c(prefix);
    visit_wall(walls[i], c);
    if ((walls[i].to_w_m - walls[i].from_w_m).norm() < kMinWallLengthM) {
      throw std::invalid_argument(prefix + "to_w_m: the wall is shorter than " +
                                  fmt_number(kMinWallLengthM) + " m");
    }
  }
  for (size_t i = 0; i < boxes.size(); ++i) {
    RangeCheck c("world.boxes[" + std::to_string(i) + "].");
    visit_box(boxes[i], c);
  }
}
void MotionParams::validate() const {
  RangeCheck c("motion.");
  visit_motion(*this, c);
  if (scripted() && mission.empty()) throw std::invalid_argument("motion.mission: needed for mode scripted");
}
void N1Params::validate() const {
  RangeCheck c("n1.");
  visit_n1(*this, c);
}

void Scenario::validate() const {
  vehicle.validate();
  battery.validate();
  quirks.validate();
  wind.validate();
  sensors.validate();
  initial.validate();
  n1.validate();
  zr300.validate();
  motion.validate();
  world.validate();
  const double hover_thrust_N = vehicle.mass_kg * vehicle.gravity_mps2;
  if (hover_thrust_N >= vehicle.max_thrust_N) {
    throw std::invalid_argument("vehicle.max_thrust_N is below the hover thrust of vehicle.mass_kg");
  }
}

std::string Scenario::to_yaml() const {
  std::ostringstream out;
  YamlWriter w(out, 0);
  w.text("name", name);
  w.integer("seed", seed, 0, 0);
  visit_scenario_sections(*this, w);
  w.section("wind", [&](YamlWriter& x) {
    x.text("preset", wind.preset);
    visit_wind_fields(wind, x);
  });
  write_world(world, out);
  return out.str();
}

Scenario load_scenario(const std::string& path) { return load_file(path, 0); }

Scenario load_scenario_text(const std::string& text, const std::string& pseudo_path) {
  return load_node([&] { return config::load_string(text, pseudo_path); }, pseudo_path, 0);
}

WindParams wind_preset(const std::string& name) {
  WindParams w;
  w.preset = name;
  if (name == "none") {
    w.gust_std_mps.setZero();
  } else if (name == "calm") {
    // Indoor air: a few cm/s of slow draughts.
  } else if (name == "fan") {
    // 260 W, 300 m^3/min fan 2.5 m upwind of the hover point (0, 0, 1.2), blowing north.
    w.fan_enabled = true;
    w.gust_std_mps = Eigen::Vector3d(0.15, 0.1, 0.1);  // ~90 % of the time within 11-11.5 m/s
    w.gust_time_constant_s = 0.5;
  } else if (name == "outdoor") {
    // Gusty outdoor wind: 5.5 m/s mean from the south, 1 m/s gusts over ~2 s.
    w.mean_w_mps = Eigen::Vector3d(5.5, 0.0, 0.0);
    w.gust_std_mps = Eigen::Vector3d(1.0, 1.0, 0.4);
    w.gust_time_constant_s = 2.0;
  } else if (name == "custom") {
    w.gust_std_mps.setZero();
  } else {
    throw std::invalid_argument("unknown wind preset '" + name +
                                "' (none, calm, fan, outdoor, custom)");
  }
  return w;
}

const char* to_string(ModeSwitch mode) {
  switch (mode) {
    case ModeSwitch::kF: return "F";
    case ModeSwitch::kP: return "P";
    case ModeSwitch::kA: return "A";
  }
  return "?";
}

ModeSwitch parse_mode_switch(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::toupper(c); });
  if (t == "F") return ModeSwitch::kF;
  if (t == "P") return ModeSwitch::kP;
  if (t == "A") return ModeSwitch::kA;
  throw std::invalid_argument("mode switch must be F, P or A, not '" + text + "'");
}

}  // namespace kestrel::sim
