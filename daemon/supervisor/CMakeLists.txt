kestrel_library(kestrel_supervisor SOURCES supervisor.cc DEPS kestrel_n1_driver kestrel_time Eigen3::Eigen)
