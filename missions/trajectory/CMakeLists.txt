# kestrel_trajectory: minimum-snap trajectories, time allocation, yaw, feasibility (no I/O).
kestrel_library(kestrel_trajectory
  SOURCES polynomial.cc min_derivative.cc trajectory.cc planner.cc feasibility.cc
  DEPS Eigen3::Eigen)
