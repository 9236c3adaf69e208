# kestrel_command_gate: the authentication of ground-station commands (command_gate.h).
kestrel_library(kestrel_command_gate SOURCES command_gate.cc
  DEPS kestrel_command_auth kestrel_auth kestrel_msgs kestrel_dds CLI11::CLI11)
kestrel_library(kestrel_daemon_bridge SOURCES dds_bridge.cc retransmissions.cc
  DEPS kestrel_dds kestrel_msgs kestrel_n1_driver kestrel_supervisor kestrel_mission_executor kestrel_command_gate kestrel_time)
kestrel_library(kestrel_vi_sensor_node SOURCES vi_sensor_node.cc
  DEPS kestrel_vi_sensor kestrel_vi_stream kestrel_camera kestrel_dds kestrel_msgs)
kestrel_library(kestrel_estimation_node SOURCES estimation_node.cc estimation_replay.cc
  DEPS kestrel_vi_sensor_node kestrel_estimation kestrel_flight kestrel_sim_truth_odometry kestrel_dds
       kestrel_msgs kestrel_time kestrel_dataset CLI11::CLI11)
kestrel_program(kestreld SOURCES kestreld_main.cc setpoint_publisher.cc
  DEPS kestrel_calibration_service kestrel_calibration_age kestrel_vehicle_params kestrel_daemon_bridge kestrel_vi_sensor_node kestrel_estimation_node kestrel_safety_stage kestrel_flight kestrel_sim_truth_odometry kestrel_onboard_log kestrel_serial kestrel_n1_driver kestrel_supervisor kestrel_time
       kestrel_dds CLI11::CLI11)
