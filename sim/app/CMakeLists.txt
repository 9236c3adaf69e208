# sim/app: the kestrel-sim program (pty, control socket, clocks) around sim/vehicle and the N1 emulator.
kestrel_library(kestrel_sim_io
  SOURCES pty_link.cc control_server.cc control_commands.cc
  DEPS kestrel_sim_vehicle kestrel_n1_emulator nlohmann_json::nlohmann_json)
kestrel_program(kestrel-sim SOURCES main.cc
  DEPS kestrel_sim_io kestrel_sim_faults kestrel_sim_pilot kestrel_sim_vehicle kestrel_n1_emulator kestrel_sim_truth kestrel_time CLI11::CLI11
       kestrel_zr300_service kestrel_zr300_export)
