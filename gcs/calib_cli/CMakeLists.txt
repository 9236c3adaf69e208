# kestrel_calib_cli: `kestrel calib import-kalibr` (the logic; gcs/app's main registers it).
if(TARGET kestrel_kalibr)
  kestrel_library(kestrel_calib_cli SOURCES calib_cli.cc sysid_cli.cc procedures.cc sysid_report.cc show_cli.cc
    DEPS kestrel_gcs_client kestrel_dds kestrel_msgs kestrel_kalibr kestrel_sensor_calibration kestrel_sysid kestrel_log kestrel_log_export kestrel_vehicle_params kestrel_flight kestrel_calibration_age
         CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
