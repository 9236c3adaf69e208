# Step responses: the reference jumps to goals chosen to excite every axis (x, y, z and yaw at
# once), each held long enough for the response to settle (the paper's step task, Sec. VI-C).
#
# The paper gives neither its goals nor its hold times, and a step task's RMS grows with the jump
# (it includes the transient). The jumps here follow the paper's per-axis figures (indoor: x 0.155,
# y 0.125, z 0.122 m, yaw 3.66 deg; outdoor z 0.049 m): the root-sum-square of the jumps is largest
# in x (2.1 m), then y (1.9 m), z (0.9 m); yaw jumps are 5-20 deg (root-sum-square 33 deg). Every
# goal is within 1.2 m of the take-off point horizontally and between 1.0 and 1.5 m high.
name: step_response
description: Position and yaw steps exciting all axes, 10 s each.
frame: world
takeoff_height_m: 1.0
reference: step
limits:
  max_speed_mps: 1.0
  max_accel_mps2: 2.0
  max_yaw_rate_degps: 45
geofence:
  max_height_m: 3.0
  max_distance_m: 5.0
  breach_action: land
waypoints:
  - {x: 0.0, y: 0.0, z: 1.0, yaw_deg: 0, hold_s: 5}
  - {x: 1.0, y: 0.6, z: 1.5, yaw_deg: 15, hold_s: 10}
  - {x: 0.0, y: 0.0, z: 1.0, yaw_deg: 0, hold_s: 10}
  - {x: -1.0, y: 0.8, z: 1.4, yaw_deg: -15, hold_s: 10}
  - {x: 0.2, y: -0.6, z: 1.0, yaw_deg: 5, hold_s: 10}
  - {x: 0.0, y: 0.0, z: 1.0, yaw_deg: 0, hold_s: 10}
end_action: land
