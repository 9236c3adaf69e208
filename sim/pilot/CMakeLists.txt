# sim/pilot: the simulated remote-control pilot (pilot.h): flies the identification excitation
# (calib/sysid/excitation.h) on the remote's sticks in mode A, as a person would for `kestrel calib
# sysid`, while keeping the vehicle near where it began.
kestrel_library(kestrel_sim_pilot SOURCES pilot.cc
  DEPS kestrel_sim_vehicle kestrel_sysid_excitation nlohmann_json::nlohmann_json)
