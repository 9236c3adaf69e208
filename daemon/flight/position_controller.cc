#include "daemon/flight/position_controller.h"

#include <algorithm>
#include <cmath>

#include "common/math/so3.h"
#include "common/time/clock.h"
#include "missions/trajectory/planner.h"

namespace kestrel::flight {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;

double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

Eigen::Vector3d rpy_of(const Eigen::Quaterniond& q) {
  const math::EulerZyx e = math::euler_from_quat(q);
  return {e.roll_rad, e.pitch_rad, e.yaw_rad};
}

}  // namespace

const char* flight_mode_name(FlightMode m) {
  switch (m) {
    case FlightMode::kOff: return "off";
    case FlightMode::kHold: return "hold";
    case FlightMode::kTrajectory: return "trajectory";
  }
  return "unknown";
}

PositionController::PositionController(const control::NmpcOptions& nmpc,
                                       const control::DisturbanceObserverOptions& observer,
                                       const ActuatorCalibration& calibration,
                                       const FlightOptions& options,
                                       const daemon::N1DriverOptions& driver)
    : options_(options),
      driver_(driver),
      mpc_(nmpc),
      observer_(observer),
      compensator_(calibration),
      period_ns_(time::from_s(nmpc.control_period_s)),
      prediction_step_ns_(time::from_s(nmpc.prediction_step_s)),
      reference_(static_cast<size_t>(nmpc.horizon_steps) + 1) {
  options_.validate();
}

void PositionController::on_odometry(const Odometry& odometry) {
  if (odometry_ && odometry.stamp_ns <= odometry_->stamp_ns) return;
  odometry_ = odometry;
}

bool PositionController::odometry_fresh(int64_t now_ns) const {
  return odometry_ && now_ns - odometry_->stamp_ns <= time::from_s(options_.odometry_timeout_s);
}

std::optional<Eigen::Vector3d> PositionController::position_w_m() const {
  if (!odometry_) return std::nullopt;
  return odometry_->p_w_b_m;
}

double PositionController::yaw_w_rad() const {
  return odometry_ ? rpy_of(odometry_->q_w_b).z() : 0.0;
}

std::optional<std::string> PositionController::check_goal(const Eigen::Vector3d& p) const {
  char why[160];
  if (!p.allFinite()) return std::string("goal is not finite");
  if (p.z() < options_.geofence_min_height_m || p.z() > options_.geofence_max_height_m) {
    std::snprintf(why, sizeof why, "goal height %.2f m is outside the geofence [%.2f, %.2f] m", p.z(),
                  options_.geofence_min_height_m, options_.geofence_max_height_m);
    return std::string(why);
  }
  const double d = p.head<2>().norm();
  if (d > options_.geofence_max_distance_m) {
    std::snprintf(why, sizeof why, "goal is %.2f m from the origin, beyond the geofence's %.2f m", d,
                  options_.geofence_max_distance_m);
    return std::string(why);
  }
  return std::nullopt;
}

void PositionController::engage(int64_t now_ns) {
  if (mode_ != FlightMode::kOff) return;
  mpc_.reset();
  observer_.reset();
  compensator_.reset();
  last_measurement_ns_ = -1;
  next_step_ns_ = now_ns;
  last_step_ns_ = -1;
  within_since_ns_ = -1;
}

void PositionController::hold_at(const Eigen::Vector3d& p, double yaw, int64_t now_ns) {
  engage(now_ns);
  mode_ = FlightMode::kHold;
  goal_p_w_m_ = p;
  goal_yaw_rad_ = wrap_pi(yaw);
  trajectory_ = missions::Trajectory();
  within_since_ns_ = -1;
}

bool PositionController::go_to(const Eigen::Vector3d& p, double yaw, int64_t now_ns,
                               std::string* why) {
  if (auto bad = check_goal(p)) {
    if (why) *why = *bad;
    return false;
  }
  if (!odometry_fresh(now_ns)) {
    if (why) *why = "no fresh odometry";
    return false;
  }
  const double yaw_now = yaw_w_rad();
  const double yaw_goal = std::isfinite(yaw) ? wrap_pi(yaw) : yaw_now;
  // From where the vehicle is (or the current hold point, when close) to the goal, at rest.
  const Eigen::Vector3d from = odometry_->p_w_b_m;
  missions::Waypoint a, b;
  a.p_w_m = from;
  a.yaw_rad = yaw_now;
  b.p_w_m = p;
  b.yaw_rad = yaw_now + wrap_pi(yaw_goal - yaw_now);  // the short way round
  missions::PlannerOptions po;
  po.limits.max_speed_mps = options_.goto_max_speed_mps;
  po.limits.max_accel_mps2 = options_.goto_max_accel_mps2;
  po.limits.max_yaw_rate_radps = options_.goto_max_yaw_rate_radps;
  po.yaw_mode = missions::YawMode::kGiven;
  const bool moves = (p - from).norm() > 1e-3 || std::abs(wrap_pi(yaw_goal - yaw_now)) > 1e-3;
  engage(now_ns);
  goal_p_w_m_ = p;
  goal_yaw_rad_ = yaw_goal;
  within_since_ns_ = -1;
  if (!moves) {
    mode_ = FlightMode::kHold;
    trajectory_ = missions::Trajectory();
    return true;
  }
  missions::PlanResult plan = missions::plan_trajectory({a, b}, po);
  if (plan.trajectory.empty()) {
    mode_ = FlightMode::kHold;
    trajectory_ = missions::Trajectory();
    return true;
  }
  follow(std::move(plan.trajectory), now_ns);
  return true;
}

void PositionController::follow(missions::Trajectory trajectory, int64_t start_ns) {
  engage(start_ns);
  trajectory_ = std::move(trajectory);
  trajectory_start_ns_ = start_ns;
  const missions::TrajectorySample end = trajectory_.sample(trajectory_.duration_s());
  goal_p_w_m_ = end.p_w_m;
  goal_yaw_rad_ = wrap_pi(end.yaw_rad);
  trajectory_yaw_offset_rad_ = 0.0;
  mode_ = FlightMode::kTrajectory;
  within_since_ns_ = -1;
}

void PositionController::disengage() {
  mode_ = FlightMode::kOff;
  trajectory_ = missions::Trajectory();
  within_since_ns_ = -1;
}

bool PositionController::goal_reached(int64_t now_ns) const {
  return mode_ != FlightMode::kOff && within_since_ns_ >= 0 &&
         now_ns - within_since_ns_ >= time::from_s(options_.settle_s);
}

Eigen::Vector3d PositionController::external_accel_w_mps2() const {
  return observer_.initialized() ? observer_.external_accel_w_mps2() : Eigen::Vector3d::Zero();
}

Eigen::Vector3d PositionController::external_force_w_N() const {
  return external_accel_w_mps2() * driver_.vehicle_mass_kg;
}

void PositionController::build_reference(int64_t now_ns) {
  const bool on_trajectory = mode_ == FlightMode::kTrajectory && !trajectory_.empty();
  for (size_t k = 0; k < reference_.size(); ++k) {
    control::ReferencePoint& r = reference_[k];
    const int64_t t_ns = now_ns + static_cast<int64_t>(k) * prediction_step_ns_;
    const double t_s = time::to_s(t_ns - trajectory_start_ns_);
    if (on_trajectory && t_s < trajectory_.duration_s()) {
      const missions::TrajectorySample s = trajectory_.sample(std::max(0.0, t_s));
      r.p_w_m = s.p_w_m;
      r.v_w_mps = s.v_w_mps;
      r.a_w_mps2 = s.a_w_mps2;
      r.yaw_rad = wrap_pi(s.yaw_rad);
      r.yaw_rate_radps = s.yaw_rate_radps;
    } else {
      r.p_w_m = goal_p_w_m_;
      r.v_w_mps.setZero();
      r.a_w_mps2.setZero();
      r.yaw_rad = goal_yaw_rad_;
      r.yaw_rate_radps = 0.0;
    }
  }
  if (on_trajectory && time::to_s(now_ns - trajectory_start_ns_) >= trajectory_.duration_s()) {
    mode_ = FlightMode::kHold;  // the trajectory is over: hold at its end
    trajectory_ = missions::Trajectory();
  }
}

WireCommand PositionController::to_wire(const control::NmpcCommand& c) const {
  WireCommand w;
  w.roll_deg = c.roll_cmd_rad * kDegPerRad;
  w.pitch_deg = c.pitch_cmd_rad * kDegPerRad;
  w.thrust_pct = daemon::thrust_pct_from_N(c.thrust_mps2 * driver_.vehicle_mass_kg, driver_);
  w.yaw_rate_degps = c.yaw_rate_cmd_radps * kDegPerRad;
  return w;
}

daemon::AttitudeThrustSetpoint PositionController::from_wire(const WireCommand& w) const {
  daemon::AttitudeThrustSetpoint sp;
  sp.roll_rad = w.roll_deg / kDegPerRad;
  sp.pitch_rad = w.pitch_deg / kDegPerRad;
  sp.thrust_N = (w.thrust_pct - driver_.thrust_offset_pct) / driver_.thrust_gain_pct_per_N;
  sp.yaw_rate_radps = w.yaw_rate_degps / kDegPerRad;
  return sp;
}

void PositionController::set_calibration(const ActuatorCalibration& calibration) {
  compensator_ = ActuatorCompensator(calibration);
}

void PositionController::replace_sent(const WireCommand& sent) {
  const ActuatorCalibration& c = compensator_.calibration();
  last_input_.roll_cmd_rad = (sent.roll_deg + c.trim_roll_deg) / c.attitude_scale_roll / kDegPerRad;
  last_input_.pitch_cmd_rad = (sent.pitch_deg + c.trim_pitch_deg) / c.attitude_scale_pitch / kDegPerRad;
  last_input_.thrust_mps2 = from_wire(sent).thrust_N / driver_.vehicle_mass_kg;
  last_input_.yaw_rate_cmd_radps = sent.yaw_rate_degps / kDegPerRad;
}

std::optional<FlightOutput> PositionController::step(int64_t now_ns) {
  if (mode_ == FlightMode::kOff || !odometry_fresh(now_ns)) return std::nullopt;
  if (next_step_ns_ >= 0 && now_ns < next_step_ns_) return std::nullopt;
  // The next step one period on; a late call re-anchors instead of bunching steps.
  next_step_ns_ = (next_step_ns_ >= 0 && now_ns - next_step_ns_ < period_ns_) ? next_step_ns_ + period_ns_
                                                                            : now_ns + period_ns_;
  return control_step(now_ns);
}

std::optional<FlightOutput> PositionController::step_now(int64_t now_ns) {
  if (mode_ == FlightMode::kOff || !odometry_fresh(now_ns)) return std::nullopt;
  next_step_ns_ = now_ns + period_ns_;
  return control_step(now_ns);
}

std::optional<FlightOutput> PositionController::control_step(int64_t now_ns) {
  const double since_last_s = last_step_ns_ >= 0 ? time::to_s(now_ns - last_step_ns_) : time::to_s(period_ns_);
  last_step_ns_ = now_ns;
  const Odometry& o = *odometry_;
  const Eigen::Vector3d rpy = rpy_of(o.q_w_b);
  control::ObserverMeasurement z;
  z.p_w_m = o.p_w_b_m;
  z.v_w_mps = o.v_w_b_mps;
  z.rpy_rad = rpy;
  if (!observer_.initialized() || last_measurement_ns_ < 0) {
    // The hover throttle of the calibration, as the model sees it (see the header).
    Eigen::Vector3d f0 = Eigen::Vector3d::Zero();
    const double neutral = compensator_.calibration().thrust_neutral_pct;
    if (neutral > 0.0) {
      const double hover_N = (neutral - driver_.thrust_offset_pct) / driver_.thrust_gain_pct_per_N;
      f0.z() = observer_.options().gravity_mps2 - hover_N / driver_.vehicle_mass_kg;
    }
    observer_.initialize(z, f0);
    const double hover_mps2 = observer_.options().gravity_mps2 - f0.z();
    last_input_ = control::ObserverInput{0.0, 0.0, hover_mps2, 0.0};
  } else if (o.stamp_ns > last_measurement_ns_) {
    const double dt_s = time::to_s(o.stamp_ns - last_measurement_ns_);
    if (observer_.step(last_input_, z, dt_s) != control::ObserverStatus::kOk) observer_.initialize(z);
  }
  last_measurement_ns_ = o.stamp_ns;

  build_reference(now_ns);
  control::StateVector x0;
  x0 << o.p_w_b_m, o.v_w_b_mps, rpy;
  const control::NmpcResult res = mpc_.solve(x0, reference_, observer_.external_accel_w_mps2(), since_last_s);
  last_input_ = control::ObserverInput{res.command.roll_cmd_rad, res.command.pitch_cmd_rad,
                                       res.command.thrust_mps2, res.command.yaw_rate_cmd_radps};

  // Done tracking: within the tolerances at the goal (after the trajectory).
  const bool at_goal = mode_ == FlightMode::kHold &&
                       (o.p_w_b_m - goal_p_w_m_).norm() <= options_.position_tolerance_m &&
                       std::abs(wrap_pi(rpy.z() - goal_yaw_rad_)) * kDegPerRad <= options_.yaw_tolerance_deg;
  if (!at_goal) within_since_ns_ = -1;
  else if (within_since_ns_ < 0) within_since_ns_ = now_ns;

  FlightOutput out;
  out.command = res.command;
  out.desired_wire = to_wire(res.command);
  out.wire = compensator_.apply(out.desired_wire);
  out.setpoint = from_wire(out.wire);
  out.odometry_stamp_ns = o.stamp_ns;
  out.reference = reference_.front();
  {
    const control::ReferencePoint& r0 = reference_.front();
    const control::FeedForward ff = control::feed_forward(
        r0.a_w_mps2, r0.v_w_mps, r0.yaw_rad,
        mpc_.options().model_params(observer_.external_accel_w_mps2(), r0.yaw_rate_radps));
    out.reference_rpy_rad = {ff.roll_rad, ff.pitch_rad, r0.yaw_rad};
  }
  out.nmpc_status = res.status;
  out.solve_time_ns = res.solve_time_ns;
  ++steps_;
  return out;
}

}  // namespace kestrel::flight
