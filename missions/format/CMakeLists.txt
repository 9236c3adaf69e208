# kestrel_mission_format: the YAML mission format, its validation, planning and .plan import.
kestrel_library(kestrel_mission_format
  SOURCES mission_yaml.cc mission_check.cc qgc_plan.cc
  DEPS kestrel_trajectory kestrel_config yaml-cpp nlohmann_json::nlohmann_json Eigen3::Eigen)
