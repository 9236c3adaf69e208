# Failsafes, pre-arm checks and their actions of kestreld's safety stage (daemon/safety,
# `kestreld --safety-config`). Every key is optional (these are the built-in defaults); unknown keys
# are errors. Actions: report (log and status only), hold, return (the autopilot's go-home task;
# without GPS the N1 lands where it is), land (the autopilot's landing task, on its own estimate).
# A failsafe engages only in the air, only ever escalates (hold < return < land), and is reported
# with its reason in `kestrel status`/`watch` and on rt/<vehicle>/kestrel/status.

# Ground-station link: heartbeats from `kestrel watch` (or any CommandClient that keeps the link).
# Armed by the first heartbeat; a station that exits cleanly disarms it. When the link returns,
# the vehicle keeps what the failsafe did until the operator sends a command (the confirmation).
gcs_link:
  enabled: true
  hold_after_s: 3.0      # no heartbeat this long: hold
  land_after_s: 30.0     # no heartbeat this long: land

# The odometry source's health (EstimatorHealth, daemon/safety/estimator_health.h). Unhealthy
# (stale, tracking lost, too uncertain): hold on the fused state at most hold_s, then land.
# Diverged: land at once on the autopilot's own estimate (the position controller stops).
estimator:
  enabled: true
  max_age_s: 0.2
  max_position_std_m: 0.5
  diverged_position_std_m: 3.0
  max_innovation_ratio: 10.0   # normalised innovation over its chi-square gate
  hold_s: 3.0

# N1 link silent or control authority lost (remote out of F): the position controller stops
# streaming, the loss is reported; the driver re-acquires (link handshake, authority when the
# switch is back in F) and the vehicle then holds on the autopilot until the operator commands.
autopilot:
  enabled: true

battery:
  enabled: true
  low_pct: 30
  low_action: return
  critical_pct: 15
  critical_action: land

# A cylinder around the take-off point (world frame).
geofence:
  enabled: true
  max_height_m: 10.0
  max_distance_m: 30.0
  action: land

attitude:
  enabled: true
  max_tilt_deg: 35.0     # roll or pitch beyond this ...
  for_s: 0.5             # ... this long
  action: land

# |position - reference| while the position controller flies.
tracking:
  enabled: true
  max_error_m: 1.5
  for_s: 2.0
  action: hold

# Take-off is refused, with every reason listed, unless these pass (and the N1 link streams,
# the geofence is valid and no battery / geofence / divergence condition holds).
prearm:
  require_calibration: true      # with position control: an actuator calibration (--calibration)
  require_estimator: true        # with position control: estimator initialised and healthy
  min_broadcast_rate_hz: 40.0    # N1 telemetry (nominal 50 Hz)
  min_battery_pct: 40.0
  max_calibration_age_days: 90.0         # the calibration or identified model older: redo it (<= 0: off)
  require_procedure_calibration: false   # true: shipped / hand-made calibration values are refused
