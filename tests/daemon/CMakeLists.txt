# tests/daemon: the serial port on a real pty, the N1 driver against a scripted N1 peer.
if(TARGET kestrel_serial)
  kestrel_test(daemon_serial_port_test SOURCES serial_port_test.cc DEPS kestrel_serial util)
endif()
