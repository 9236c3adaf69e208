# kestrel_gcs_client: the ground station's logic (vehicle status, commands with acks, running the
# simulated vehicle, the take-off/hold/land demo, mission files); gcs/app's main only parses the
# command line.
kestrel_library(kestrel_gcs_client
  SOURCES names.cc status.cc command.cc interrupt.cc process.cc sim_runner.cc demo.cc mission_cli.cc
  DEPS kestrel_dds kestrel_msgs kestrel_mission_format CLI11::CLI11 nlohmann_json::nlohmann_json)
