# tests/calib_procedures: `kestrel calib trim | deadzone | excite` and `calib sysid` on the recorded
# log, against kestrel-sim + kestreld in lockstep over DDS (hidden non-default parameters).
kestrel_test(kestrel_calibration_file_test SOURCES calibration_file_test.cc DEPS kestrel_flight
  LABELS calib)
kestrel_test(kestrel_calibration_age_test SOURCES calibration_age_test.cc
  DEPS kestrel_calibration_age kestrel_gcs_client LABELS calib)
if(TARGET kestrel_sysid)
  kestrel_test(kestrel_vehicle_params_test SOURCES vehicle_params_test.cc
    DEPS kestrel_vehicle_params kestrel_sysid kestrel_config LABELS calib)
endif()
if(TARGET kestrel_calib_cli)
  kestrel_test(kestrel_calib_show_test SOURCES calib_show_test.cc DEPS kestrel_calib_cli kestrel_flight
    nlohmann_json::nlohmann_json LABELS calib)
  kestrel_test(kestrel_calib_procedures_test SOURCES calib_procedures_test.cc
    DEPS kestrel_calib_cli kestrel_sysid kestrel_vehicle_params kestrel_flight_campaign kestrel_flight kestrel_gcs_client kestrel_dds_recorder
         kestrel_sim_truth_page kestrel_sim_vehicle kestrel_dds kestrel_msgs
         nlohmann_json::nlohmann_json Threads::Threads
    LABELS calib closedloop integration TIMEOUT 600)
  add_dependencies(kestrel_calib_procedures_test kestrel kestrel-sim kestreld)
endif()
