# System identification against non-default hidden vehicle parameters (tests/calib_procedures):
# the N1's attitude, yaw-rate and thrust response differ from the defaults (and from what the
# controller's configuration assumes); quirks off, so the logged commands are what the N1 acts on.
extends: hover_indoor.yaml
name: sysid_hidden
seed: 23
vehicle:
  mass_kg: 3.3
  thrust_map:
    offset_pct: 10.2
    slope_pct_per_N: 0.70
  attitude:
    natural_frequency_radps: 7.1
    damping: 0.55
    gain: 0.95
  yaw_rate:
    time_constant_s: 0.30
    gain: 0.97
initial:
  position_w_m: [0.0, 0.0, 1.5]
quirks:
  auto_trim:
    enabled: false
  dead_zone:
    enabled: false
n1:
  remote:
    stick_full_attitude_deg: 27.5    # the N1's hidden stick scale in A (nominal 30)
    stick_full_yaw_rate_degps: 90.0  # (nominal 100)
