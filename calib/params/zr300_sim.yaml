# Kestrel sensor calibration of the SIMULATED ZR300 (sim/scenarios/default.yaml zr300 section:
# camera at (0.1, 0, 0.106) m in the body looking down, x_c = -y_b; the IMU 9 mm along x_c;
# intrinsics, IMU M/Ma and delays as zr300_raven.yaml, which the simulator plays).
# calib/sensor/sensor_calibration.h documents frames, units and the IMU model.
name: "zr300_sim"
source: "kestrel-sim zr300 defaults (sim/zr300/zr300_device.cc camera_mount_T_b_c, imu_mount_T_c_v)"
T_b_c: [[0.0, -1.0, 0.0, 0.1], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.106], [0.0, 0.0, 0.0, 1.0]]
cameras:
  - name: "cam0"
    model: "pinhole-equi"
    resolution_px: [640, 480]
    intrinsics_px: [276.76636868, 276.686324332, 315.428798139, 238.581093568]
    distortion: [-0.00188836892847, 0.00666532317733, -0.00225766408486, -0.000250205209952]
    T_c_v: [[1.0, 0.0, 0.0, 0.009], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    # Kalibr's t_imu = t_cam + shift: the simulator's sync stamp is the exposure start
    # (sim/scenarios/default.yaml zr300.camera.timeshift_cam_imu_s 0) and its image shows the middle
    # of the 5 ms exposure (one render at the midpoint), so the image's instant is the stamp +
    # exposure / 2, as the --export-euroc camchain says. (0 until 2026-12-23: every simulated
    # full-stack flight fused images 2.5 ms early.) A scenario with another exposure needs its own.
    timeshift_cam_imu_s: 0.0025
imu:
  rate_hz: 200.0
  accel_rate_hz: 250.0
  rostopic: "/imu/gyro_raw"
  gyroscope:
    noise_density: 0.0018685
    random_walk: 2.664e-05
    bandwidth_hz: 1000.0
    model: "scale-misalignment-gsensitivity"
    M: [[1.00126990453, 0.00871727578562, 0.000628594413718], [-0.00862136029208, 1.00397455412, 0.00380869127992], [-0.000361878871321, -0.0043705878082, 1.00006974921]]
    Ma: [[-3.11244659391e-05, 0.00076556080035, 0.000120758159389], [-0.000215407011169, -0.000451384770863, -8.37688674756e-05], [7.50146762877e-05, -0.000161838416777, 2.44519982667e-05]]
    b: [0.0, 0.0, 0.0]
    delay_s: -0.0114733844647
    range: 1000.0
  accelerometer:
    noise_density: 0.001865
    random_walk: 0.0004339
    bandwidth_hz: 1000.0
    model: "scale-misalignment"
    M: [[0.981100121868, 0.0, 0.0], [-0.0214868055182, 0.986605449243, 0.0], [0.00241560866803, -0.0288757670912, 0.985232915586]]
    b: [0.0, 0.0, 0.0]
    delay_s: -0.00707015599715
    range: 1000.0
