// The simulated vehicle's configuration: one Scenario per run, loaded from a YAML file in
// sim/scenarios/ (format in sim/scenarios/README.md) and validated strictly on load.
//
// Frames (see sim/vehicle/vehicle.h): w = world, x north, y west, z up (NWU; the N1's NED is w
// turned by pi about x); b = body, x forward, y left, z up (the paper's body frame; FRD is b turned by
// pi about x). Units are in the names.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace kestrel::sim {

/// The M100 airframe and its N1 inner loops as the simulator plays them ("true" values).
struct VehicleParams {
  double mass_kg = 3.62;         // flown mass of the paper (the controller's config says 2.895)
  double gravity_mps2 = 9.81;
  // Thrust map of the flown system: throttle_pct = offset + slope * thrust_N (facts file).
  double thrust_map_offset_pct = 8.945;
  double thrust_map_slope_pct_per_N = 0.7389;
  double max_thrust_N = 72.0;            // motor saturation (about 2x the 3.6 kg take-off weight)
  double thrust_time_constant_s = 0.05;  // first-order motor/propeller lag
  // Rotor drag against the relative air, per unit thrust, horizontal (paper's K_drag) [s/m].
  double drag_linear_per_thrust_spm = 0.01;
  // Air drag F = -c .* |v_rel| .* v_rel per world axis [N/(m/s)^2] (0.5 rho Cd A).
  Eigen::Vector3d drag_quadratic_Ns2pm2{0.025, 0.025, 0.05};
  // N1 attitude response, roll and pitch: second order (re-identification of the facts file).
  double attitude_natural_frequency_radps = 6.4;
  double attitude_damping = 0.62;
  double attitude_gain = 0.97;
  // N1 yaw-rate response: first order.
  double yaw_rate_time_constant_s = 0.224;
  double yaw_rate_gain = 0.987;
  double ground_friction = 0.8;  // Coulomb coefficient, landing gear on the floor

  void validate() const;  // throws std::invalid_argument naming the field
};

/// 6S 4500 mAh pack; power from momentum theory: P = T^1.5 / sqrt(2 rho A) / eta + P_avionics.
struct BatteryParams {
  double capacity_mAh = 4500.0;
  int cells = 6;
  double cell_full_V = 4.2;
  double cell_empty_V = 3.5;       // open-circuit voltage is linear in the state of charge
  double internal_resistance_ohm = 0.025;  // pack; gives the voltage sag under load
  double avionics_power_W = 15.0;  // N1, radio, onboard computer idle
  double rotor_disk_area_m2 = 0.342;  // four 13 in propellers
  double air_density_kgpm3 = 1.225;
  double propulsion_efficiency = 0.48;  // figure of merit x motor/ESC efficiency: ~12 min hover
  double initial_pct = 100.0;

  void validate() const;
};

/// The N1 quirks the paper calibrates (Sec. III-A). Both on by default.
struct QuirkParams {
  // Auto-trim: the N1's attitude hold settles with a constant tilt proportional to the
  // centre-of-gravity offset: roll_trim = -k * cog_y, pitch_trim = +k * cog_x (b frame, FLU: a
  // forward CoG tilts the nose down, i.e. drifts forward; a CoG to the left rolls left).
  bool auto_trim_enabled = true;
  Eigen::Vector2d cog_offset_b_m{0.02, -0.015};  // x forward, y left
  double trim_tilt_per_cog_offset_deg_per_m = 100.0;  // 1 deg per cm
  // Dead zone around the command neutral: a command within +-d of neutral is taken as neutral;
  // outside it passes unchanged. Defaults: 0.05 of each command's half range, half of the ETH
  // interface's normalised stick dead zone 0.1 (which that interface uses to stay clear of it):
  // roll/pitch 0.05 x 32 deg of full stick = 1.6 deg, yaw rate 0.05 x 100 = 5 deg/s, thrust
  // 0.05 x 45 % = 2.25 % around the hover throttle, velocity 0.05 x 2 m/s = 0.1 m/s.
  bool dead_zone_enabled = true;
  double dead_zone_roll_pitch_deg = 1.6;
  double dead_zone_yaw_rate_degps = 5.0;
  double dead_zone_thrust_pct = 2.25;  // around the true hover throttle
  double dead_zone_velocity_mps = 0.1;
  double dead_zone_stick = 0.05;  // remote sticks, normalised -1..1

  void validate() const;
};

/// Jet of a fan: centreline speed U(x) = U_ref * b(x_ref) / b(x), radial profile exp(-(r/b)^2),
/// half width b(x) = outlet_radius + spread_rate * x, zero behind the fan (x <= 0).
struct FanField {
  Eigen::Vector3d position_w_m{-2.5, 0.0, 1.2};
  Eigen::Vector3d direction_w{1.0, 0.0, 0.0};  // blowing direction (normalised on use)
  double speed_at_reference_mps = 11.25;       // paper: 11-11.5 m/s at the hover point
  double reference_distance_m = 2.5;
  double outlet_radius_m = 0.5;
  double spread_rate = 0.1;
};

/// Wind = mean + fan field (optional) + gusts (Ornstein-Uhlenbeck per world axis, std and time
/// constant as given).
struct WindParams {
  std::string preset = "calm";  // calm, fan, outdoor, none, custom
  Eigen::Vector3d mean_w_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d gust_std_mps{0.05, 0.05, 0.02};
  double gust_time_constant_s = 5.0;
  bool fan_enabled = false;
  FanField fan;

  void validate() const;
};
/// The named presets: "none" (still air), "calm" (indoor), "fan" (indoor fan, 11-11.5 m/s at the
/// hover point (0, 0, 1.2)), "outdoor" (5.5 m/s mean, 1 m/s gusts: 3.6-7.4 m/s within +-1.9 sigma).
/// Throws std::invalid_argument for an unknown name.
WindParams wind_preset(const std::string& name);

/// Noise on the N1's own broadcast (white, per sample) and, for the sensor simulation that comes
/// later, the ZR300 IMU's noise model (facts file); the latter is loaded and kept, not yet used.
struct SensorNoiseParams {
  double n1_accel_std_mps2 = 0.02;
  double n1_gyro_std_radps = 0.002;
  double n1_velocity_std_mps = 0.01;
  double n1_attitude_std_rad = 0.0005;
  double zr300_gyro_noise_density = 0.0018685;     // rad/s/sqrt(Hz)
  double zr300_gyro_bias_random_walk = 2.664e-5;   // rad/s^2/sqrt(Hz)
  double zr300_accel_noise_density = 0.001865;     // m/s^2/sqrt(Hz)
  double zr300_accel_bias_random_walk = 4.339e-4;  // m/s^3/sqrt(Hz)

  void validate() const;
};

enum class ModeSwitch { kF, kP, kA };
const char* to_string(ModeSwitch mode);
/// "F", "P" or "A" (case-insensitive); throws std::invalid_argument otherwise.
ModeSwitch parse_mode_switch(const std::string& text);

/// The N1 flight-controller model's options.
struct N1Params {
  ModeSwitch mode_switch = ModeSwitch::kF;  // remote's switch at power-up
  double setpoint_hold_s = 0.5;   // keeps the last onboard setpoint this long, then hovers
  double takeoff_height_m = 1.2;
  double takeoff_climb_mps = 0.8;
  double landing_descent_mps = 0.7;
  double landed_confirm_s = 0.5;  // at rest on the ground this long = landed
  double motor_off_delay_s = 2.0;  // landed and no lift commanded this long = motors off
  double finish_landing_s = 1.0;   // flight status 5 this long after a landing, then 1
  double motor_start_throttle_pct = 15.0;  // an onboard thrust command above this starts motors
  // The N1's own loops (velocity modes, tasks, hover, remote in P).
  double velocity_gain_per_s = 1.8;
  double velocity_integral_gain_per_s2 = 0.6;
  double vertical_velocity_gain_per_s = 3.0;
  double vertical_integral_gain_per_s2 = 1.5;
  double height_gain_per_s = 1.2;  // vertical position mode
  double yaw_angle_gain_per_s = 2.0;
  double max_tilt_deg = 25.0;      // tilt limit of the N1's velocity loop
  double stick_max_velocity_mps = 5.0;   // remote in P/F: full stick horizontal speed
  double stick_max_climb_mps = 3.0;
  // Remote in A: full stick commands this attitude and yaw rate (the N1's hidden stick scale;
  // the protocol doc's nominal +-30 deg, +-100 deg/s; calib sysid identifies it from a log).
  double stick_full_attitude_deg = 30.0;
  double stick_full_yaw_rate_degps = 100.0;
  bool gps_available = false;  // indoors: no GPS, go home = land here
  double home_latitude_deg = 47.3769;
  double home_longitude_deg = 8.5417;
  double home_altitude_m = 408.0;

  void validate() const;
};

/// Initial state: on the ground (or in the air, hovering, motors on, if position z > 0).
struct InitialState {
  Eigen::Vector3d position_w_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_w_mps = Eigen::Vector3d::Zero();
  double yaw_deg = 0.0;  // heading, w frame (counter-clockwise from north seen from above)

  void validate() const;
};

/// The simulated Intel ZR300 (sim/zr300/, sim/scenarios/README.md "zr300"): a down-facing fisheye
/// camera and an uncalibrated IMU with their own clocks. Frames: c camera (x right, y down, z along
/// the optical axis), v the ZR300's IMU, b body. Noise densities are in the `sensors.zr300` section.
struct Zr300Params {
  bool enabled = false;
  // Camera.
  double fps = 30.0;                 // frame rate on the camera clock (30 or up to 60)
  double exposure_ms = 5.0;          // exposure time; the stamp is the exposure start
  double image_noise_std = 2.0;      // Gaussian image noise [grey levels of 255]
  int blur_samples = 1;              // sub-exposure renders averaged (1: no motion blur)
  double brightness_gain = 1.0;      // multiplies the rendered grey levels
  // Mounting T_b_c: the camera looks straight down (z_c = -z_b), x_c = -y_b (image up = forward),
  // then turned by tilt_rpy_deg (roll, pitch, yaw about the camera's own x, y, z axes).
  Eigen::Vector3d camera_position_b_m{0.1, 0.0, 0.106};  // 0.106 m above ground when landed
  Eigen::Vector3d camera_tilt_rpy_deg = Eigen::Vector3d::Zero();
  double timeshift_cam_imu_s = 0.0;  // Kalibr's: t_imu = t_sync_stamp + shift (0: none emulated)
  // IMU.
  double gyro_rate_hz = 200.0;
  double accel_rate_hz = 250.0;
  bool imu_intrinsics_enabled = true;  // apply realsense.yaml's M (and gyro Ma) to the raw samples
  double gyro_delay_s = -0.0114733844647;  // realsense.yaml: true instant = stamp + delay
  double accel_delay_s = -0.00707015599715;
  double gyro_initial_bias_std_radps = 0.002;
  double accel_initial_bias_std_mps2 = 0.03;
  // T_c_v: the IMU in the camera frame (near identity, ~9 mm lever arm).
  Eigen::Vector3d imu_position_c_m{0.009, 0.0, 0.0};
  Eigen::Vector3d imu_rpy_c_deg = Eigen::Vector3d::Zero();
  // Device clocks against the host (simulator) clock: device = host + offset + drift * elapsed.
  double camera_clock_offset_ms = -37.25;
  double camera_clock_drift_ppm = -40.0;
  double imu_clock_offset_ms = 1234.5;
  double imu_clock_drift_ppm = 25.0;
  double image_latency_ms = 8.0;     // exposure end -> host arrival
  double motion_latency_ms = 1.0;    // sample -> host arrival
  double arrival_jitter_ms = 0.5;    // uniform [0, jitter) added to every arrival
  // Ground texture.
  std::string texture = "procedural";  // procedural | euroc_mosaic (+ procedural where no image)
  std::string texture_images;          // euroc_mosaic: a folder of PNGs (relative: to the file)
  double texel_size_m = 0.004;
  int texture_size_texels = 4096;      // square tile, repeated (4096 x 4 mm = 16.4 m)
  uint64_t texture_seed = 1;           // the world; the noise streams follow the scenario seed

  void validate() const;
};

/// A wall of the simulated world (`world.walls[i]`): a vertical rectangle standing on the floor
/// z = 0 of w, from the foot point `from_w_m` to `to_w_m` (x, y in w), `height_m` tall, seen from
/// both sides, textured like the ground.
struct WallParams {
  Eigen::Vector2d from_w_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d to_w_m{1.0, 0.0};
  double height_m = 2.5;
};

/// A box of the simulated world (`world.boxes[i]`): centred at `center_w_m`, edges `size_m`
/// (along its own x, y, z), turned by `yaw_deg` about z_w (counter-clockwise seen from above).
struct BoxParams {
  Eigen::Vector3d center_w_m{0.0, 0.0, 0.25};
  Eigen::Vector3d size_m{0.5, 0.5, 0.5};
  double yaw_deg = 0.0;
};

/// Walls and objects that the ZR300's camera sees above the ground (sim/zr300/world_objects.h).
/// Optional in every scenario file (none by default); an `extends` overlay that gives `walls` or
/// `boxes` replaces the base's list. The faces are textured with the ground's procedural tile
/// (or mosaic), each face at its own offset into the tile drawn from `texture_seed`.
struct WorldParams {
  std::vector<WallParams> walls;
  std::vector<BoxParams> boxes;
  uint64_t texture_seed = 2;  // where in the tile each face's texture starts

  void validate() const;
  bool empty() const { return walls.empty() && boxes.empty(); }
};

/// How the body moves: by the physics and the N1 model ("physics"), or along a planned mission
/// trajectory that it follows exactly ("scripted": no controller needed; the attitude follows from
/// differential flatness, thrust along acceleration + gravity, yaw from the trajectory).
struct MotionParams {
  std::string mode = "physics";  // physics | scripted
  std::string mission;           // scripted: mission file (relative: to the scenario file)
  double start_hold_s = 2.0;     // scripted: at rest at the start this long before moving
  double end_hold_s = 2.0;       // scripted: at rest at the end this long (export duration)

  void validate() const;
  bool scripted() const { return mode == "scripted"; }
};

struct Scenario {
  std::string name = "default";
  std::string source_file;  // empty for the built-in default
  uint64_t seed = 1;
  VehicleParams vehicle;
  BatteryParams battery;
  QuirkParams quirks;
  WindParams wind;
  SensorNoiseParams sensors;
  InitialState initial;
  N1Params n1;
  Zr300Params zr300;
  MotionParams motion;
  WorldParams world;

  void validate() const;
  /// The effective configuration as YAML (the same format load_scenario reads).
  std::string to_yaml() const;
};

/// A scenario file error: "FILE:LINE: KEY: what".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads and validates a scenario file. A file either lists every key, or starts with
/// `extends: OTHER.yaml` (relative to its own folder) and then lists only the keys it changes.
/// Throws ScenarioError for unknown keys, missing keys, wrong types and out-of-range values.
Scenario load_scenario(const std::string& path);
/// The same for scenario text in memory; `pseudo_path` names it in messages, and `extends` and
/// relative paths are resolved from its folder.
Scenario load_scenario_text(const std::string& text, const std::string& pseudo_path = "<string>");

}  // namespace kestrel::sim
