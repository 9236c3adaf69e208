# tests/daemon: the serial port on a real pty, the N1 driver against a scripted N1 peer.
if(TARGET kestrel_serial)
  kestrel_test(daemon_serial_port_test SOURCES serial_port_test.cc DEPS kestrel_serial util)
endif()
if(TARGET kestrel_n1_driver)
  kestrel_test(daemon_n1_driver_test
    SOURCES n1_driver_test.cc setpoint_test.cc n1_driver_options_test.cc
    DEPS kestrel_n1_driver kestrel_n1 kestrel_time)
endif()
if(TARGET kestrel_n1_driver AND TARGET kestrel_serial AND TARGET kestrel_n1_emulator)
  kestrel_test(daemon_n1_driver_emulator_test
    SOURCES n1_driver_emulator_test.cc
    DEPS kestrel_n1_driver kestrel_serial kestrel_n1_emulator kestrel_time util)
endif()
if(TARGET kestrel_n1_link AND TARGET kestrel_n1_emulator)
  kestrel_test(daemon_n1_link_test
    SOURCES n1_link_test.cc
    DEPS kestrel_n1_link kestrel_n1_emulator kestrel_time Threads::Threads util)
endif()
