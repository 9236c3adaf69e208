# tests/n1: the N1 codec (common/n1) and the simulated autopilot's protocol side (sim/n1_emulator).
kestrel_test(kestrel_n1_test
  SOURCES crc_frame_test.cc commands_test.cc broadcast_test.cc decoder_test.cc session_test.cc
  DEPS kestrel_n1 kestrel_time LABELS n1)
if(TARGET kestrel_n1_emulator)
  kestrel_test(kestrel_n1_emulator_test SOURCES n1_emulator_test.cc
    DEPS kestrel_n1_emulator kestrel_n1 LABELS n1 sim)
endif()
