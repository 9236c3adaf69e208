name: syntax
frame: world
takeoff_height_m: 1.0
waypoints:
  - {x: 0.0, y: 0.0, z: 1.0
end_action: land
