# Tests of the ground station: the real `kestrel` program against kestrel_test_vehicle processes
# (tests/dds) over real DDS on loopback, and stand-in kestrel-sim/kestreld scripts for process handling.
kestrel_test(kestrel_gcs_test SOURCES gcs_test.cc DEPS kestrel_gcs_client LABELS gcs TIMEOUT 300)
add_dependencies(kestrel_gcs_test kestrel kestrel_test_vehicle)
