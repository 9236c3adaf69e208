# tests/sim: the simulated vehicle (model numbers, quirks, scenarios) and the kestrel-sim program.
kestrel_test(kestrel_sim_vehicle_test
  SOURCES vehicle_test.cc wind_battery_test.cc scenario_test.cc
  DEPS kestrel_sim_vehicle)

kestrel_test(kestrel_sim_emulator_test
  SOURCES vehicle_emulator_test.cc
  DEPS kestrel_sim_vehicle kestrel_n1_emulator kestrel_n1)

kestrel_test(kestrel_sim_app_test
  SOURCES sim_app_test.cc
  DEPS kestrel_n1 kestrel_time nlohmann_json::nlohmann_json
  TIMEOUT 120)
add_dependencies(kestrel_sim_app_test kestrel-sim)

if(TARGET kestrel_sysid)
  kestrel_test(kestrel_sim_pilot_test
    SOURCES pilot_test.cc
    DEPS kestrel_sim_pilot kestrel_sysid kestrel_sim_vehicle nlohmann_json::nlohmann_json
    LABELS calib)
endif()
