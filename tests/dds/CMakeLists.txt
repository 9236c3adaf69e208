# Tests of common/msgs and common/dds on real DDS over loopback.

# A stand-in vehicle process (publishes status/link/autopilot state, answers commands) used by the
# DDS and ground-station tests; lands beside the tests, not in bin/.
add_executable(kestrel_test_vehicle test_vehicle.cc)
target_link_libraries(kestrel_test_vehicle PRIVATE kestrel_dds)
set_target_properties(kestrel_test_vehicle PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
kestrel_target_defaults(kestrel_test_vehicle)

kestrel_test(kestrel_dds_test SOURCES dds_test.cc DEPS kestrel_dds LABELS dds TIMEOUT 120)
add_dependencies(kestrel_dds_test kestrel_test_vehicle)

# Foxglove's decoders read our CDR given only our .msg texts (node/npm; installs into the build folder).
kestrel_test(kestrel_dds_foxglove_test SOURCES foxglove_test.cc DEPS kestrel_dds nlohmann_json::nlohmann_json
  LABELS interop TIMEOUT 600)
target_compile_definitions(kestrel_dds_foxglove_test PRIVATE
  KESTREL_DDS_FOXGLOVE_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/foxglove")
