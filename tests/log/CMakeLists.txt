# Tests of kestrel_log (MCAP writer, readers, recovery, interoperability with Foxglove's decoders).
kestrel_test(log_mcap_test SOURCES mcap_test.cc DEPS kestrel_log)
kestrel_test(log_mcap_robustness_test SOURCES mcap_robustness_test.cc DEPS kestrel_log TIMEOUT 600)

# Reads our files with Foxglove's npm decoders; installs them into the build folder on first run.
kestrel_test(log_mcap_foxglove_test SOURCES mcap_foxglove_test.cc DEPS kestrel_log
  LABELS interop TIMEOUT 600)
target_compile_definitions(log_mcap_foxglove_test PRIVATE
  KESTREL_LOG_FOXGLOVE_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/foxglove")
