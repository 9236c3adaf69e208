# daemon/n1_driver: the N1 autopilot driver (state machine, setpoint stream, telemetry), no I/O.
kestrel_library(kestrel_n1_driver
  SOURCES n1_driver.cc n1_driver_options.cc setpoint.cc
  DEPS kestrel_n1 kestrel_math kestrel_time kestrel_config Eigen3::Eigen)

# The read-tick-write pump between a SerialPort and the driver, with the lockstep byte barrier.
kestrel_library(kestrel_n1_link SOURCES n1_link.cc DEPS kestrel_n1_driver kestrel_serial kestrel_time)
