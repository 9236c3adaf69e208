# daemon/control: the position controller (nonlinear MPC) and the disturbance observer.
# Pure libraries: no I/O (options files aside), no threads; the daemon wires them to the bus.

kestrel_library(kestrel_nmpc
  SOURCES nmpc_model.cc care.cc riccati_box_qp.cc nmpc_options.cc nmpc.cc
  DEPS Eigen3::Eigen kestrel_config)

kestrel_library(kestrel_disturbance_observer
  SOURCES disturbance_observer.cc
  DEPS Eigen3::Eigen kestrel_config)

kestrel_benchmark(kestrel_nmpc_benchmark SOURCES nmpc_benchmark.cc DEPS kestrel_nmpc)
