# daemon/serial: a raw, non-blocking serial port (real tty or pty) for the N1 link.
kestrel_library(kestrel_serial SOURCES serial_port.cc baud_linux.cc DEPS kestrel_time)
