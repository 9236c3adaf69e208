# daemon/calibration: the daemon side of the guided calibration procedures and identification
# flights (operations of Command_ kind KIND_CALIBRATION; calibration_service.h).
kestrel_library(kestrel_calibration_service SOURCES calibration_service.cc
  DEPS kestrel_flight kestrel_sysid_excitation kestrel_n1_driver kestrel_supervisor
       nlohmann_json::nlohmann_json Eigen3::Eigen)
# The identified vehicle model (kestrel calib sysid -o) applied to the NMPC, observer and driver.
kestrel_library(kestrel_vehicle_params SOURCES vehicle_params.cc
  DEPS kestrel_nmpc kestrel_disturbance_observer kestrel_flight kestrel_n1_driver kestrel_config)
# Whether the calibration is current (its age, how it was written): pre-arm and calib show.
kestrel_library(kestrel_calibration_age SOURCES calibration_age.cc DEPS kestrel_flight)
