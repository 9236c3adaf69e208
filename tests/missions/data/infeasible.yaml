name: infeasible
frame: world
takeoff_height_m: 1.0
limits:
  max_speed_mps: 8.0
  max_accel_mps2: 9.0
geofence:
  max_height_m: 5.0
  max_distance_m: 20.0
  breach_action: land
waypoints:
  - {x: 0.0, y: 0.0, z: 1.0, hold_s: 1}
  - {x: 4.0, y: 0.0, z: 1.0}
end_action: land
