# tests/control: the nonlinear MPC and the disturbance observer.
kestrel_test(kestrel_nmpc_test
  SOURCES nmpc_model_test.cc care_test.cc riccati_box_qp_test.cc nmpc_test.cc nmpc_options_test.cc
  DEPS kestrel_nmpc kestrel_math yaml-cpp
  LABELS control)

kestrel_test(kestrel_disturbance_observer_test
  SOURCES disturbance_observer_test.cc
  DEPS kestrel_disturbance_observer kestrel_math yaml-cpp
  LABELS control)

kestrel_test(kestrel_nmpc_with_observer_test
  SOURCES nmpc_with_observer_test.cc
  DEPS kestrel_nmpc kestrel_disturbance_observer
  LABELS control)
