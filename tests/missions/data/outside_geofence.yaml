name: outside_geofence
frame: world
takeoff_height_m: 1.0
limits:
  max_speed_mps: 1.0
  max_accel_mps2: 1.0
geofence:
  max_height_m: 5.0
  max_distance_m: 10.0
  breach_action: return
waypoints:
  - {x: 1.0, y: 0.0, z: 1.0}
  - {x: 2.0, y: 0.0, z: 8.0}
  - {x: 1.0, y: 0.0, z: 1.0}
end_action: land
