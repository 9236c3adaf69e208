// The position-control stage of kestreld: odometry -> reference over the horizon -> disturbance
// observer + nonlinear MPC (daemon/control) -> trim and dead-zone compensation -> the attitude /
// thrust / yaw-rate setpoint the N1 driver streams with flag 0x2A. Pure logic: no I/O, no
// threads; the daemon's loop feeds odometry and calls step().
//
// Per control step (control_period_s of the NMPC options, 50 Hz):
//   1. the latest odometry must be younger than odometry_timeout_s, else nothing is produced and
//      odometry_fresh() is false: the supervisor hands the vehicle back to the autopilot's hold;
//   2. the observer predicts over the time between odometry samples with the command sent last
//      and corrects with the new sample; its F_ext [m/s^2] goes to the MPC;
//   3. the reference: N + 1 points at now + k * prediction_step_s from the hold point, or from the
//      goto's minimum-snap trajectory (missions/trajectory) followed by a hold at its end;
//   4. one warm-started RTI step of the MPC; its first input (roll, pitch, thrust per unit mass,
//      yaw rate) is converted to wire units (deg, thrust percent through the driver's thrust map
//      and mass, deg/s), compensated (actuator_calibration.h) and converted back to the driver's
//      AttitudeThrustSetpoint (rad, N), which maps it to exactly the compensated wire values.
// On engaging, the MPC's warm start is dropped and the observer restarts from the odometry with
// the hover-throttle calibration's force: F_ext,z = g - T_hover / m_model, where T_hover is the
// thrust of thrust_neutral_pct (the model mass is the driver's vehicle_mass_kg; a lighter model
// mass than the true one reads as a constant downward force, which the observer estimates).
//
// Implements the supervisor's PositionControl port.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "daemon/control/disturbance_observer.h"
#include "daemon/control/nmpc.h"
#include "daemon/flight/actuator_calibration.h"
#include "daemon/flight/flight_options.h"
#include "daemon/n1_driver/n1_driver_options.h"
#include "daemon/n1_driver/setpoint.h"
#include "daemon/supervisor/supervisor.h"
#include "missions/trajectory/trajectory.h"

namespace kestrel::flight {

/// One odometry sample: the body's pose and twist in the world frame w (north-west-up).
struct Odometry {
  int64_t stamp_ns = 0;  // time of the state (daemon clock domain)
  Eigen::Vector3d p_w_b_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w_b_mps = Eigen::Vector3d::Zero();  // in w
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_b_radps = Eigen::Vector3d::Zero();  // in b
};

enum class FlightMode : uint8_t { kOff, kHold, kTrajectory };
const char* flight_mode_name(FlightMode m);

/// What one control step produced.
struct FlightOutput {
  daemon::AttitudeThrustSetpoint setpoint;  // to the driver (compensated)
  control::NmpcCommand command;             // the MPC's (uncompensated) command
  WireCommand wire;                         // the compensated wire values
  WireCommand desired_wire;                 // the MPC's command in wire units, uncompensated
  int64_t odometry_stamp_ns = 0;            // the odometry sample it was computed from
  control::ReferencePoint reference;        // the reference at k = 0 (now)
  // The attitude the reference needs (the MPC's x_ref at k = 0: feed_forward() of the reference
  // acceleration under the estimated F_ext), roll, pitch, and the reference yaw [rad].
  Eigen::Vector3d reference_rpy_rad = Eigen::Vector3d::Zero();
  control::NmpcStatus nmpc_status = control::NmpcStatus::kInvalidInput;
  int64_t solve_time_ns = 0;
};

class PositionController final : public daemon::PositionControl {
 public:
  PositionController(const control::NmpcOptions& nmpc, const control::DisturbanceObserverOptions& observer,
                     const ActuatorCalibration& calibration, const FlightOptions& options,
                     const daemon::N1DriverOptions& driver);

  /// The latest odometry (older samples than the last are ignored).
  void on_odometry(const Odometry& odometry);
  /// One control step when due (every control_period_s) and engaged with fresh odometry.
  std::optional<FlightOutput> step(int64_t now_ns);
  /// One control step now, due or not (the odometry holds a fresh camera pose): the periodic
  /// steps continue one control_period_s after it; the MPC's warm start is shifted by the time
  /// since the previous step. Nothing when off or the odometry is not fresh.
  std::optional<FlightOutput> step_now(int64_t now_ns);
  /// Follows a trajectory starting at `start_ns` (then holds at its end).
  void follow(missions::Trajectory trajectory, int64_t start_ns);

  // daemon::PositionControl
  bool odometry_fresh(int64_t now_ns) const override;
  std::optional<Eigen::Vector3d> position_w_m() const override;
  double yaw_w_rad() const override;
  void hold_at(const Eigen::Vector3d& p_w_m, double yaw_w_rad, int64_t now_ns) override;
  bool go_to(const Eigen::Vector3d& p_w_m, double yaw_w_rad, int64_t now_ns,
             std::string* why) override;
  std::optional<std::string> check_goal(const Eigen::Vector3d& p_w_m) const override;
  void disengage() override;
  bool engaged() const override { return mode_ != FlightMode::kOff; }
  bool goal_reached(int64_t now_ns) const override;

  FlightMode mode() const { return mode_; }
  const std::optional<Odometry>& odometry() const { return odometry_; }
  /// The observer's external force as a force on the model mass [N, w] (zero before a step).
  Eigen::Vector3d external_force_w_N() const;
  Eigen::Vector3d external_accel_w_mps2() const;
  /// The reference at k = 0 of the last step.
  const control::ReferencePoint& reference() const { return reference_.front(); }
  const Eigen::Vector3d& goal_w_m() const { return goal_p_w_m_; }
  double model_mass_kg() const { return driver_.vehicle_mass_kg; }
  const FlightOptions& options() const { return options_; }
  const ActuatorCalibration& calibration() const { return compensator_.calibration(); }
  /// Replaces the trim / dead-zone compensation from the next step on (calibration procedures:
  /// daemon/calibration); the modulators restart. Throws std::invalid_argument if invalid.
  void set_calibration(const ActuatorCalibration& calibration);
  /// A calibration manoeuvre sent `sent` (wire units, after compensation) instead of this step's
  /// output: the observer predicts with it (compensation undone into the model's units), so the
  /// manoeuvre does not read as an external force.
  void replace_sent(const WireCommand& sent);
  /// Wire values (deg, thrust %, deg/s) to the driver's setpoint that maps to exactly them.
  daemon::AttitudeThrustSetpoint setpoint_of_wire(const WireCommand& w) const { return from_wire(w); }
  uint64_t steps() const { return steps_; }

 private:
  void engage(int64_t now_ns);
  void build_reference(int64_t now_ns);
  WireCommand to_wire(const control::NmpcCommand& c) const;
  daemon::AttitudeThrustSetpoint from_wire(const WireCommand& w) const;

  FlightOptions options_;
  daemon::N1DriverOptions driver_;
  control::NonlinearMpc mpc_;
  control::DisturbanceObserver observer_;
  ActuatorCompensator compensator_;
  int64_t period_ns_;
  int64_t prediction_step_ns_;

  std::optional<Odometry> odometry_;
  FlightMode mode_ = FlightMode::kOff;
  Eigen::Vector3d goal_p_w_m_ = Eigen::Vector3d::Zero();
  double goal_yaw_rad_ = 0.0;
  missions::Trajectory trajectory_;
  int64_t trajectory_start_ns_ = 0;
  double trajectory_yaw_offset_rad_ = 0.0;  // goal yaw minus the trajectory's (unwrapped) end yaw
  std::vector<control::ReferencePoint> reference_;
  std::optional<FlightOutput> control_step(int64_t now_ns);
  int64_t next_step_ns_ = -1;
  int64_t last_step_ns_ = -1;  // the previous control step (the MPC's warm-start shift)
  int64_t last_measurement_ns_ = -1;
  control::ObserverInput last_input_;
  int64_t within_since_ns_ = -1;  // goal tolerances met continuously since
  uint64_t steps_ = 0;
};

}  // namespace kestrel::flight
