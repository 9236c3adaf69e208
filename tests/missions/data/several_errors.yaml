name: several_errors
frame: world
takeoff_height_m: 1.0
limits:
  max_speed_mps: 1.0
  max_accel_mps2: -2.0
  max_yaw_rate_dps: 30
geofence:
  max_height_m: 3.0
  max_distance_m: 10.0
  breach_action: explode
waypoints:
  - {x: 1.0, y: 0.0, z: .inf}
  - {x: 12.0, y: 0.0, z: 1.0}
  - {x: 1.0, y: [1], z: 1.0}
  - {y: 1.0, z: 1.0, yaw_deg: 400}
repeat: 2.5
