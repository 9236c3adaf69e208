# kestrel_gcs_client: the ground station's logic (vehicle status, commands with acks, running the
# simulated vehicle, the take-off/hold/land demo); gcs/app's main only parses the command line.
kestrel_library(kestrel_gcs_client
  SOURCES names.cc status.cc command.cc interrupt.cc process.cc sim_runner.cc demo.cc
  DEPS kestrel_dds kestrel_msgs nlohmann_json::nlohmann_json)
