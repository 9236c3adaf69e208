# sim/vehicle: the simulated M100 and its N1 flight controller (no I/O).
kestrel_library(kestrel_sim_vehicle
  SOURCES scenario.cc wind.cc battery.cc dynamics.cc flight_controller.cc vehicle.cc
  DEPS Eigen3::Eigen kestrel_config kestrel_n1)

kestrel_benchmark(sim_benchmark SOURCES sim_benchmark.cc DEPS kestrel_sim_vehicle kestrel_time Threads::Threads)
