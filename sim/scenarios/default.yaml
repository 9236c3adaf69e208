# The simulated Matrice 100 as flown in the paper, indoors in still air. Every key is listed here;
# the other scenarios extend this file and change only what differs. Format: README.md.
name: default
seed: 1
vehicle:
  mass_kg: 3.62                  # flown mass (the NMPC config of the paper's vehicle says 2.895)
  gravity_mps2: 9.81
  max_thrust_N: 72.0             # motor saturation, total
  thrust_time_constant_s: 0.05   # motor/propeller lag
  thrust_map:                    # throttle_pct = offset_pct + slope_pct_per_N * thrust_N
    offset_pct: 8.945
    slope_pct_per_N: 0.7389
  drag:
    linear_per_thrust_spm: 0.01          # paper's K_drag: rotor drag T * k * v_air, horizontal
    quadratic_Ns2pm2: [0.025, 0.025, 0.05]  # air drag c |v_air| v_air per world axis
  attitude:                      # N1 roll/pitch hold: second order
    natural_frequency_radps: 6.4
    damping: 0.62
    gain: 0.97
  yaw_rate:                      # N1 yaw-rate hold: first order
    time_constant_s: 0.224
    gain: 0.987
  ground_friction: 0.8
battery:                         # 6S 4500 mAh; about 12 min of hover at 3.62 kg
  capacity_mAh: 4500.0
  cells: 6
  cell_full_V: 4.2
  cell_empty_V: 3.5
  internal_resistance_ohm: 0.025
  avionics_power_W: 15.0
  rotor_disk_area_m2: 0.342      # four 13 in propellers
  air_density_kgpm3: 1.225
  propulsion_efficiency: 0.48    # figure of merit x motor efficiency
  initial_pct: 100.0
quirks:
  auto_trim:                     # attitude hold settles with tilt = k * CoG offset
    enabled: true
    cog_offset_b_m: [0.02, -0.015]   # x forward, y left: pitch +2.0 deg (nose down), roll +1.5 deg (right down)
    tilt_per_cog_offset_deg_per_m: 100.0
  dead_zone:                     # 0.05 of each half range (half the ETH stick dead zone 0.1)
    enabled: true
    roll_pitch_deg: 1.6
    yaw_rate_degps: 5.0
    thrust_pct: 2.25             # around the true hover throttle
    velocity_mps: 0.1
    stick: 0.05
sensors:
  n1:                            # white noise on the N1's broadcast
    accel_std_mps2: 0.02
    gyro_std_radps: 0.002
    velocity_std_mps: 0.01
    attitude_std_rad: 0.0005
  zr300:                         # for the VI-sensor simulation (facts file); not used yet
    gyro_noise_density: 0.0018685
    gyro_bias_random_walk: 2.664e-05
    accel_noise_density: 0.001865
    accel_bias_random_walk: 0.0004339
initial:
  position_w_m: [0.0, 0.0, 0.0]  # w: x north, y west, z up; z = 0 stands on the floor
  velocity_w_mps: [0.0, 0.0, 0.0]
  yaw_deg: 0.0
n1:
  mode_switch: F
  setpoint_hold_s: 0.5           # last onboard setpoint held this long, then the N1 hovers
  takeoff_height_m: 1.2
  takeoff_climb_mps: 0.8
  landing_descent_mps: 0.7
  landed_confirm_s: 0.5
  motor_off_delay_s: 2.0
  finish_landing_s: 1.0
  motor_start_throttle_pct: 15.0
  velocity_loop:
    gain_per_s: 1.8
    integral_gain_per_s2: 0.6
    vertical_gain_per_s: 3.0
    vertical_integral_gain_per_s2: 1.5
    height_gain_per_s: 1.2
    yaw_angle_gain_per_s: 2.0
    max_tilt_deg: 25.0
  remote:
    stick_max_velocity_mps: 5.0
    stick_max_climb_mps: 3.0
    stick_full_attitude_deg: 30.0    # remote in A: full stick = this attitude (hidden stick scale)
    stick_full_yaw_rate_degps: 100.0 # and this yaw rate
  gps:
    available: false             # indoors: go home lands where it is
    home_latitude_deg: 47.3769
    home_longitude_deg: 8.5417
    home_altitude_m: 408.0
wind:
  preset: calm                   # none, calm, fan, outdoor, or custom (then list every wind key)
zr300:                           # the simulated Intel ZR300 (fisheye + IMU, own clocks); README.md
  enabled: false
  camera:
    fps: 30.0                    # camera clock; up to 60
    exposure_ms: 5.0             # stamps are the exposure start
    noise_std: 2.0               # Gaussian image noise, grey levels
    blur_samples: 1              # sub-exposure renders averaged; 1: no motion blur
    brightness_gain: 1.0
    position_b_m: [0.1, 0.0, 0.106]   # T_b_c translation: 0.106 m above the floor when landed
    tilt_rpy_deg: [0.0, 0.0, 0.0]     # on top of straight down with x_c = -y_b (image up = forward)
    timeshift_cam_imu_s: 0.0     # Kalibr's t_imu = t_cam + shift, emulated on the sync stamps
  imu:
    gyro_rate_hz: 200.0
    accel_rate_hz: 250.0
    intrinsics_enabled: true     # raw = M true (+ Ma f for the gyro), M/Ma of realsense.yaml
    gyro_delay_s: -0.0114733844647   # realsense.yaml: true instant = stamp + delay
    accel_delay_s: -0.00707015599715
    gyro_initial_bias_std_radps: 0.002
    accel_initial_bias_std_mps2: 0.03
    position_c_m: [0.009, 0.0, 0.0]  # T_c_v: IMU in the camera frame
    rpy_c_deg: [0.0, 0.0, 0.0]
  clock:                         # device = host + offset + drift * (host - start)
    camera_offset_ms: -37.25
    camera_drift_ppm: -40.0
    imu_offset_ms: 1234.5
    imu_drift_ppm: 25.0
    image_latency_ms: 8.0        # exposure end -> host arrival
    motion_latency_ms: 1.0
    arrival_jitter_ms: 0.5       # uniform [0, jitter) on every arrival
  texture:
    kind: procedural             # procedural | euroc_mosaic (images: a folder of PNGs)
    images: ""
    texel_size_m: 0.004
    size_texels: 4096            # square tile, repeated: 16.4 m
    seed: 1                      # the world; noise streams follow the scenario seed
motion:
  mode: physics                  # physics | scripted (follow motion.mission's trajectory exactly)
  mission: ""
  start_hold_s: 2.0
  end_hold_s: 2.0
