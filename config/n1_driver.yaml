# N1 driver of kestreld (daemon/n1_driver, N1DriverOptions). Every key is required; times are
# in seconds (keys ending in _s). Values of the flown system (Sa et al. 2018, ETH mav_dji_ros_interface
# "raven" config in ../shared/data/calib/zr300_raven/dji_interface_params.yaml) and of
# ../shared/docs/n1-protocol.md / vehicle-and-sensor-facts.md.

# --- Identity (00/01 activate)
app_id: 1040678
app_key_hex: "a41335b074411eb3408029cd0955324df2d3b84e5c0d80ed8344ae5c34e05cb2"
api_level: 2
activation_firmware_version: 50399744   # 0x03010A00, M100 firmware 3.1.10.0
bundle_id: ""
encryption: false                       # the ETH fork builds with encryption off

# --- Thrust map: thrust_pct = 8.945 + 0.7389 * thrust_N (hover ~28.4 N, 30-34 %)
thrust_offset_pct: 8.945
thrust_gain_pct_per_N: 0.7389
vehicle_mass_kg: 2.895                  # the NMPC's mass, for mass-normalised thrust

# --- The autopilot's limits
max_tilt_deg: 30
max_yaw_rate_dps: 100
min_thrust_pct: 10
max_thrust_pct: 100
max_horizontal_speed_mps: 10
max_vertical_speed_mps: 4

# --- Rates
setpoint_rate_hz: 50                    # 100 Hz failed on the real link
# A setpoint computed on a fresh camera pose goes out at once (kestreld: flight.yaml
# step_on_new_pose) and the stream continues a period after it, never two frames closer than this.
setpoint_min_interval_s: 0.01
# 00/10 codes per item: 0 off, 1 = 1 Hz, 2 = 10 Hz, 3 = 50 Hz, 4 = 100 Hz, 5 unchanged.
# Items 0-11 at 50 Hz (the ETH config used lower rates for GPS, RC and status; the daemon wants
# all of them for the estimator, the status and the authority logic).
broadcast_frequency_codes: [3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 0, 0, 0, 0]
expected_broadcast_rate_hz: 50
health_window_s: 1

# --- Timeouts and retries (reliable sessions; the protocol's minimum timeout is 20 ms)
version_timeout_s: 0.2
version_sends: 3
activation_timeout_s: 0.5
activation_sends: 3
activation_retry_period_s: 2  # after a refusal such as code 3
frequency_timeout_s: 0.2
frequency_sends: 3
authority_timeout_s: 0.5         # obtain/release: 500 ms x 2 sends (DJI SDK, ETH code)
authority_sends: 2
authority_in_progress_limit: 5
authority_retry_period_s: 2
task_timeout_s: 0.5
task_sends: 2
handshake_retry_period_s: 1
link_loss_timeout_s: 0.5         # no broadcast for 25 periods: link lost
reacquire_delay_s: 0.5
control_device_grace_s: 1

# --- Behaviour
obtain_control_on_start: true
reacquire_on_mode_f: true
setpoint_stale_s: 0.1            # 5 setpoint periods; then the stream stops and the N1 holds
