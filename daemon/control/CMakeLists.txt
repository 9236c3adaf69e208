# daemon/control: the position controller (nonlinear MPC) and the disturbance observer.
# Pure libraries: no I/O, no threads; the daemon wires them to the bus.

# Strict YAML reading of the options files (shared by both libraries; until common/config).
kestrel_library(kestrel_control_yaml SOURCES yaml_fields.cc DEPS Eigen3::Eigen yaml-cpp)

kestrel_library(kestrel_nmpc
  SOURCES nmpc_model.cc care.cc riccati_box_qp.cc nmpc_options.cc nmpc.cc
  DEPS Eigen3::Eigen kestrel_control_yaml)

kestrel_benchmark(kestrel_nmpc_benchmark SOURCES nmpc_benchmark.cc DEPS kestrel_nmpc)

kestrel_library(kestrel_disturbance_observer
  SOURCES disturbance_observer.cc
  DEPS Eigen3::Eigen kestrel_control_yaml)
