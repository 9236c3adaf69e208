name: missing_field
frame: world
takeoff_height_m: 1.0
limits:
  max_speed_mps: 1.0
  max_accel_mps2: 1.0
geofence:
  max_distance_m: 10.0
  breach_action: land
waypoints:
  - {x: 1.0, y: 0.0, z: 1.0}
end_action: land
