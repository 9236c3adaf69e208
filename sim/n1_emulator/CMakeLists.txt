# sim/n1_emulator: the simulated N1's serial-protocol side (no I/O), against AutopilotPort.
kestrel_library(kestrel_n1_emulator SOURCES n1_emulator.cc DEPS kestrel_n1 Eigen3::Eigen)
