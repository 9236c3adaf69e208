#include "sim/vehicle/flight_controller.h"

#include <algorithm>
#include <cmath>

namespace kestrel::sim {

namespace {
constexpr double kDegToRad = M_PI / 180.0;
constexpr double kTouchHeightM = 0.02;          // the N1 considers itself on the ground below this
constexpr double kClimbStartMps = 0.2;          // a climb request above this starts the motors
constexpr double kStickStartThrottle = 0.3;     // remote throttle stick that starts the motors
constexpr double kHeightStartMarginM = 0.2;     // a height setpoint this far up starts the motors
constexpr double kTakeOffDoneHeightM = 0.1;
constexpr double kTakeOffDoneSpeedMps = 0.15;
constexpr double kTakeOffApproachM = 0.15;      // switch from constant climb to height hold
constexpr double kGoHomeReachedM = 0.5;
constexpr double kGoHomeSpeedMps = 3.0;
constexpr double kGoHomeGainPerS = 0.8;
constexpr double kMaxIntegralHorizontalMps2 = 2.0;
constexpr double kMaxIntegralVerticalMps2 = 3.0;
constexpr double kMinTiltCos = 0.5;

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }

bool horizontal_supported(uint8_t flag) { return ((flag >> 6) & 3) <= 1; }
bool vertical_supported(uint8_t flag) { return ((flag >> 4) & 3) <= 2; }
bool frame_supported(uint8_t flag) { return ((flag >> 1) & 3) <= 1; }

// Heading rotation from NED to the heading-aligned FRD frame and back (about z down).
Eigen::Vector2d ned_of_heading(const Eigen::Vector2d& v_h, double yaw_ned_rad) {
  const double c = std::cos(yaw_ned_rad), s = std::sin(yaw_ned_rad);
  return {c * v_h.x() - s * v_h.y(), s * v_h.x() + c * v_h.y()};
}
Eigen::Vector2d w_of_ned(const Eigen::Vector2d& v_ned) { return {v_ned.x(), -v_ned.y()}; }
}  // namespace

N1FlightController::N1FlightController(const VehicleParams& vehicle, const QuirkParams& quirks,
                                       const N1Params& n1)
    : vehicle_(vehicle), quirks_(quirks), n1_(n1), mode_switch_(n1.mode_switch) {
  vehicle_.validate();
  quirks_.validate();
  n1_.validate();
  hover_throttle_pct_ = vehicle_.thrust_map_offset_pct +
                        vehicle_.thrust_map_slope_pct_per_N * vehicle_.mass_kg * vehicle_.gravity_mps2;
  if (quirks_.auto_trim_enabled) {
    const double k_rad_per_m = quirks_.trim_tilt_per_cog_offset_deg_per_m * kDegToRad;
    trim_pitch_rad_ = k_rad_per_m * quirks_.cog_offset_b_m.x();
    trim_roll_rad_ = -k_rad_per_m * quirks_.cog_offset_b_m.y();
  }
}

void N1FlightController::set_mode_switch(ModeSwitch mode) {
  if (mode != ModeSwitch::kF && onboard_in_control_) {
    onboard_in_control_ = false;
    have_setpoint_ = false;
    task_ = Task::kNone;  // the pilot takes over
  }
  mode_switch_ = mode;
}

void N1FlightController::set_rc_sticks(const RcSticks& sticks) {
  sticks_.roll = std::clamp(sticks.roll, -1.0, 1.0);
  sticks_.pitch = std::clamp(sticks.pitch, -1.0, 1.0);
  sticks_.yaw = std::clamp(sticks.yaw, -1.0, 1.0);
  sticks_.throttle = std::clamp(sticks.throttle, -1.0, 1.0);
}

void N1FlightController::set_onboard_in_control(bool in_control) {
  const bool next = in_control && mode_switch_ == ModeSwitch::kF;
  if (!next) have_setpoint_ = false;
  onboard_in_control_ = next;
}

void N1FlightController::movement_control(uint8_t flag, float x, float y, float z, float yaw,
                                          int64_t t_ns) {
  if (!onboard_in_control_) return;
  if (!horizontal_supported(flag) || !vertical_supported(flag) || !frame_supported(flag)) {
    ++unsupported_setpoints_;  // still applied: unsupported parts are held at zero velocity
  }
  have_setpoint_ = true;
  sp_flag_ = flag;
  sp_x_ = x;
  sp_y_ = y;
  sp_z_ = z;
  sp_yaw_ = yaw;
  sp_t_ns_ = t_ns;
}

bool N1FlightController::start_task(TaskKind task, int64_t /*t_ns*/, const RigidBodyState& s,
                                    bool /*resting*/) {
  const bool on_ground = !motors_on_ || s.p_w_b_m.z() <= kTouchHeightM;
  switch (task) {
    case TaskKind::kTakeOff:
      if (!on_ground || task_ != Task::kNone) return false;
      task_ = Task::kTakeOff;
      home_w_m_ = s.p_w_b_m.head<2>();
      if (!motors_on_) start_motors();
      return true;
    case TaskKind::kLand:
      if (on_ground) return false;
      task_ = Task::kLand;
      return true;
    case TaskKind::kGoHome:
      if (on_ground) return false;
      task_ = n1_.gps_available ? Task::kGoHome : Task::kLand;
      return true;
  }
  return false;
}

double N1FlightController::dead_zone(double value, double neutral, double width) const {
  if (!quirks_.dead_zone_enabled) return value;
  return std::abs(value - neutral) < width ? neutral : value;
}

double N1FlightController::thrust_N_of_pct(double pct) const {
  return (pct - vehicle_.thrust_map_offset_pct) / vehicle_.thrust_map_slope_pct_per_N;
}

void N1FlightController::start_motors() {
  motors_on_ = true;
  integ_h_mps2_.setZero();
  integ_z_mps2_ = 0.0;
  rest_time_s_ = 0.0;
  no_lift_time_s_ = 0.0;
  finish_landing_left_s_ = 0.0;
}

void N1FlightController::start_airborne() {
  start_motors();
  airborne_since_start_ = true;
}

void N1FlightController::add_trim(ActuatorInput& u) const {
  u.roll_target_rad += trim_roll_rad_ / vehicle_.attitude_gain;
  u.pitch_target_rad += trim_pitch_rad_ / vehicle_.attitude_gain;
}

bool N1FlightController::lift_requested(const RigidBodyState&) const {
  if (thrust_mode_active_) return requested_throttle_pct_ > n1_.motor_start_throttle_pct;
  return requested_vz_up_mps_ > kClimbStartMps;
}

ActuatorInput N1FlightController::velocity_loop(const VelocityRequest& r, double dt_s,
                                                const RigidBodyState& s, bool resting,
                                                bool horizontal_active) {
  ActuatorInput u;
  const double g = vehicle_.gravity_mps2;
  // Horizontal: PI on velocity -> acceleration -> tilt in the heading frame.
  const Eigen::Vector2d e = r.v_w_mps - s.v_w_b_mps.head<2>();
  if (!resting && horizontal_active) {
    integ_h_mps2_ += n1_.velocity_integral_gain_per_s2 * e * dt_s;
    if (integ_h_mps2_.norm() > kMaxIntegralHorizontalMps2) {
      integ_h_mps2_ *= kMaxIntegralHorizontalMps2 / integ_h_mps2_.norm();
    }
  }
  Eigen::Vector2d a = n1_.velocity_gain_per_s * e + integ_h_mps2_;
  const double a_max = g * std::tan(n1_.max_tilt_deg * kDegToRad);
  if (a.norm() > a_max) a *= a_max / a.norm();
  const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
  const double ax_f = c * a.x() + sn * a.y();    // forward
  const double ay_l = -sn * a.x() + c * a.y();   // left
  u.pitch_target_rad = std::atan2(ax_f, g);      // nose down accelerates forward
  u.roll_target_rad = std::atan2(-ay_l, g);      // right side down accelerates right (-y)
  // Vertical: PI on vertical speed -> thrust with tilt compensation; idles on the ground.
  const double idle_N = thrust_N_of_pct(N1Limits::kMinThrustPct);
  if (s.p_w_b_m.z() <= kTouchHeightM && r.vz_up_mps <= kClimbStartMps) {
    u.thrust_target_N = idle_N;
  } else {
    const double ez = r.vz_up_mps - s.v_w_b_mps.z();
    if (!resting) {
      integ_z_mps2_ = std::clamp(integ_z_mps2_ + n1_.vertical_integral_gain_per_s2 * ez * dt_s,
                                 -kMaxIntegralVerticalMps2, kMaxIntegralVerticalMps2);
    }
    const double az = n1_.vertical_velocity_gain_per_s * ez + integ_z_mps2_;
    const double tilt_cos = std::max(std::cos(s.roll_rad) * std::cos(s.pitch_rad), kMinTiltCos);
    u.thrust_target_N =
        std::clamp(vehicle_.mass_kg * (g + az) / tilt_cos, idle_N, vehicle_.max_thrust_N);
  }
  u.yaw_rate_target_radps = r.yaw_rate_flu_radps;
  requested_vz_up_mps_ = r.vz_up_mps;
  return u;
}

ActuatorInput N1FlightController::onboard_setpoint(double dt_s, const RigidBodyState& s,
                                                   bool resting) {
  const int64_t hold_ns = static_cast<int64_t>(n1_.setpoint_hold_s * 1e9);
  const bool fresh = have_setpoint_ && now_ns_ - sp_t_ns_ <= hold_ns;
  if (!fresh) {
    activity_ = "onboard hover (setpoint timeout)";
    return velocity_loop(VelocityRequest{}, dt_s, s, resting);
  }
  activity_ = "onboard setpoint";
  control_mode_ = sp_flag_;
  const int horizontal = (sp_flag_ >> 6) & 3;
  const int vertical = (sp_flag_ >> 4) & 3;
  const bool yaw_is_rate = (sp_flag_ & 0x08) != 0;
  const bool body = ((sp_flag_ >> 1) & 3) == 1;
  const double yaw_ned_rad = -s.yaw_rad;

  VelocityRequest r;
  // Yaw.
  if (yaw_is_rate) {
    const double rate_degps =
        std::clamp(dead_zone(sp_yaw_, 0.0, quirks_.dead_zone_yaw_rate_degps),
                   -N1Limits::kMaxYawRateDegps, N1Limits::kMaxYawRateDegps);
    r.yaw_rate_flu_radps = -rate_degps * kDegToRad;
  } else {
    const double err_rad = wrap_pi(sp_yaw_ * kDegToRad - yaw_ned_rad);
    const double max_radps = N1Limits::kMaxYawRateDegps * kDegToRad;
    r.yaw_rate_flu_radps = -std::clamp(n1_.yaw_angle_gain_per_s * err_rad, -max_radps, max_radps);
  }
  // Vertical.
  double thrust_N = 0.0;
  if (vertical == 2) {
    const double pct = std::clamp(dead_zone(sp_z_, hover_throttle_pct_, quirks_.dead_zone_thrust_pct),
                                  N1Limits::kMinThrustPct, N1Limits::kMaxThrustPct);
    thrust_N = thrust_N_of_pct(pct);
    requested_throttle_pct_ = pct;
    thrust_mode_active_ = true;
  } else if (vertical == 0) {
    r.vz_up_mps = std::clamp(dead_zone(sp_z_, 0.0, quirks_.dead_zone_velocity_mps),
                             -N1Limits::kMaxVerticalVelocityMps, N1Limits::kMaxVerticalVelocityMps);
  } else if (vertical == 1) {
    r.vz_up_mps = std::clamp(n1_.height_gain_per_s * (sp_z_ - s.p_w_b_m.z()),
                             -N1Limits::kMaxVerticalVelocityMps, N1Limits::kMaxVerticalVelocityMps);
  }
  // Horizontal.
  double roll_flu = 0.0, pitch_flu = 0.0;
  if (horizontal == 0) {
    const double lim = N1Limits::kMaxAngleDeg;
    const double dz = quirks_.dead_zone_roll_pitch_deg;
    double roll_deg = std::clamp(dead_zone(sp_x_, 0.0, dz), -lim, lim);
    double pitch_deg = std::clamp(dead_zone(sp_y_, 0.0, dz), -lim, lim);
    if (!body) {
      // Ground frame (inference): (x, y) tilt about north and east, turned into the body by yaw.
      const double c = std::cos(yaw_ned_rad), sn = std::sin(yaw_ned_rad);
      const double rb = c * roll_deg + sn * pitch_deg;
      const double pb = -sn * roll_deg + c * pitch_deg;
      roll_deg = rb;
      pitch_deg = pb;
    }
    roll_flu = roll_deg * kDegToRad;
    pitch_flu = -pitch_deg * kDegToRad;  // FRD pitch up = FLU pitch negative
  } else if (horizontal == 1) {
    const double lim = N1Limits::kMaxHorizontalVelocityMps;
    const double dz = quirks_.dead_zone_velocity_mps;
    const Eigen::Vector2d v_cmd(std::clamp(dead_zone(sp_x_, 0.0, dz), -lim, lim),
                                std::clamp(dead_zone(sp_y_, 0.0, dz), -lim, lim));
    const Eigen::Vector2d v_ned = body ? ned_of_heading(v_cmd, yaw_ned_rad) : v_cmd;
    r.v_w_mps = w_of_ned(v_ned);
  }
  // The N1's loops do whatever is not commanded directly.
  ActuatorInput u = velocity_loop(r, dt_s, s, resting, horizontal != 0);
  if (horizontal == 0) {
    u.roll_target_rad = roll_flu;
    u.pitch_target_rad = pitch_flu;
  }
  if (vertical == 2) {
    u.thrust_target_N = thrust_N;
    requested_vz_up_mps_ = 0.0;
  }
  return u;
}

ActuatorInput N1FlightController::remote(double dt_s, const RigidBodyState& s, bool resting) {
  const double dz = quirks_.dead_zone_stick;
  const double roll = dead_zone(sticks_.roll, 0.0, dz);
  const double pitch = dead_zone(sticks_.pitch, 0.0, dz);
  const double yaw = dead_zone(sticks_.yaw, 0.0, dz);
  const double throttle = dead_zone(sticks_.throttle, 0.0, dz);
  VelocityRequest r;
  r.vz_up_mps = throttle * n1_.stick_max_climb_mps;
  r.yaw_rate_flu_radps = -yaw * n1_.stick_full_yaw_rate_degps * kDegToRad;
  if (mode_switch_ == ModeSwitch::kA) {
    activity_ = "remote A";
    ActuatorInput u = velocity_loop(r, dt_s, s, resting, false);
    u.roll_target_rad = roll * n1_.stick_full_attitude_deg * kDegToRad;
    u.pitch_target_rad = pitch * n1_.stick_full_attitude_deg * kDegToRad;
    return u;
  }
  activity_ = mode_switch_ == ModeSwitch::kF ? "remote F" : "remote P";
  const Eigen::Vector2d v_heading(pitch * n1_.stick_max_velocity_mps,
                                  roll * n1_.stick_max_velocity_mps);  // FRD forward, right
  r.v_w_mps = w_of_ned(ned_of_heading(v_heading, -s.yaw_rad));
  return velocity_loop(r, dt_s, s, resting);
}

ActuatorInput N1FlightController::task_step(double dt_s, const RigidBodyState& s, bool resting) {
  VelocityRequest r;
  const double z = s.p_w_b_m.z();
  switch (task_) {
    case Task::kTakeOff: {
      activity_ = "take-off";
      const double target = n1_.takeoff_height_m;
      r.vz_up_mps = z < target - kTakeOffApproachM
                        ? n1_.takeoff_climb_mps
                        : std::clamp(n1_.height_gain_per_s * (target - z), -n1_.takeoff_climb_mps,
                                     n1_.takeoff_climb_mps);
      // Keep requesting lift until well clear of the ground.
      if (z < kHeightStartMarginM) r.vz_up_mps = std::max(r.vz_up_mps, n1_.takeoff_climb_mps);
      if (std::abs(target - z) < kTakeOffDoneHeightM &&
          std::abs(s.v_w_b_mps.z()) < kTakeOffDoneSpeedMps) {
        task_ = Task::kNone;
      }
      break;
    }
    case Task::kLand:
      activity_ = "land";
      r.vz_up_mps = -n1_.landing_descent_mps;
      break;
    case Task::kGoHome: {
      activity_ = "go home";
      const Eigen::Vector2d to_home = home_w_m_ - s.p_w_b_m.head<2>();
      if (to_home.norm() < kGoHomeReachedM) {
        task_ = Task::kLand;
      } else {
        r.v_w_mps = kGoHomeGainPerS * to_home;
        if (r.v_w_mps.norm() > kGoHomeSpeedMps) r.v_w_mps *= kGoHomeSpeedMps / r.v_w_mps.norm();
      }
      break;
    }
    case Task::kNone:
      break;
  }
  return velocity_loop(r, dt_s, s, resting);
}

ActuatorInput N1FlightController::update(int64_t t_ns, double dt_s, const RigidBodyState& s,
                                         bool resting) {
  now_ns_ = t_ns;
  control_mode_ = 0;
  thrust_mode_active_ = false;
  requested_throttle_pct_ = 0.0;
  requested_vz_up_mps_ = 0.0;
  if (finish_landing_left_s_ > 0.0) finish_landing_left_s_ = std::max(0.0, finish_landing_left_s_ - dt_s);

  if (!motors_on_) {
    bool start = false;
    const int64_t hold_ns = static_cast<int64_t>(n1_.setpoint_hold_s * 1e9);
    if (onboard_in_control_ && have_setpoint_ && t_ns - sp_t_ns_ <= hold_ns) {
      const int vertical = (sp_flag_ >> 4) & 3;
      start = (vertical == 2 && sp_z_ > n1_.motor_start_throttle_pct) ||
              (vertical == 0 && sp_z_ > kClimbStartMps) ||
              (vertical == 1 && sp_z_ > s.p_w_b_m.z() + kHeightStartMarginM);
    } else if (!onboard_in_control_) {
      start = sticks_.throttle > kStickStartThrottle;
    }
    if (!start) {
      activity_ = "motors off";
      return ActuatorInput{};
    }
    start_motors();
  }

  ActuatorInput u;
  if (task_ != Task::kNone) {
    u = task_step(dt_s, s, resting);
  } else if (onboard_in_control_) {
    u = onboard_setpoint(dt_s, s, resting);
  } else {
    u = remote(dt_s, s, resting);
  }

  // Landed detection and motor stop.
  if (resting) {
    rest_time_s_ += dt_s;
  } else {
    rest_time_s_ = 0.0;
    if (s.p_w_b_m.z() > kHeightStartMarginM) airborne_since_start_ = true;
  }
  no_lift_time_s_ = resting && !lift_requested(s) ? no_lift_time_s_ + dt_s : 0.0;
  const bool land_done = task_ == Task::kLand && rest_time_s_ >= n1_.landed_confirm_s;
  const bool idle_done = no_lift_time_s_ >= n1_.landed_confirm_s + n1_.motor_off_delay_s;
  if (land_done || idle_done) {
    motors_on_ = false;
    task_ = Task::kNone;
    if (airborne_since_start_) finish_landing_left_s_ = n1_.finish_landing_s;
    airborne_since_start_ = false;
    activity_ = "motors off";
    return ActuatorInput{};
  }
  add_trim(u);
  return u;
}

FlightStatus N1FlightController::flight_status() const {
  if (!motors_on_) {
    return finish_landing_left_s_ > 0.0 ? FlightStatus::kFinishLanding : FlightStatus::kStandby;
  }
  switch (task_) {
    case Task::kTakeOff: return FlightStatus::kTakeOff;
    case Task::kLand: return FlightStatus::kLanding;
    default: return FlightStatus::kInAir;
  }
}

}  // namespace kestrel::sim
