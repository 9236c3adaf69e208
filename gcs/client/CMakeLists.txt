# kestrel_gcs_client: the ground station's logic (vehicle status, commands with acks, running the
# simulated vehicle, the take-off/hold/land demo, mission files); gcs/app's main only parses the
# command line.
kestrel_library(kestrel_gcs_client
  SOURCES names.cc status.cc command.cc interrupt.cc process.cc sim_runner.cc sim_fleet.cc demo.cc mission_cli.cc mission_transfer.cc heartbeat.cc sim_control.cc preflight.cc
  DEPS kestrel_dds kestrel_msgs kestrel_mission_format kestrel_mission_upload kestrel_command_auth CLI11::CLI11 nlohmann_json::nlohmann_json)
# kestrel_campaign: the paper's control campaign in process on the simulator (campaign.h).
# kestrel_pair_cli: `kestrel pair` (keys of ground stations and vehicles, common/auth).
kestrel_library(kestrel_pair_cli SOURCES pair_cli.cc
  DEPS kestrel_auth CLI11::CLI11 nlohmann_json::nlohmann_json)
kestrel_library(kestrel_campaign SOURCES campaign.cc
  DEPS kestrel_flight kestrel_sim_truth kestrel_sim_vehicle kestrel_mission_format kestrel_math
       nlohmann_json::nlohmann_json)
target_compile_definitions(kestrel_campaign PRIVATE KESTREL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# kestrel_flight_campaign: the paper's campaign through the real programs (flight_campaign.h).
kestrel_library(kestrel_flight_campaign SOURCES flight_campaign.cc
  DEPS kestrel_gcs_client kestrel_recorder kestrel_review kestrel_mission_format kestrel_dds kestrel_msgs
       kestrel_log kestrel_time nlohmann_json::nlohmann_json)
