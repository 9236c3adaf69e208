# tests/sim: the simulated vehicle (model numbers, quirks, scenarios) and the kestrel-sim program.
kestrel_test(kestrel_sim_vehicle_test
  SOURCES vehicle_test.cc wind_battery_test.cc scenario_test.cc
  DEPS kestrel_sim_vehicle)
