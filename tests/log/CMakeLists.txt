# Tests of kestrel_log (MCAP writer, readers, recovery, interoperability with Foxglove's decoders).
kestrel_test(log_mcap_test SOURCES mcap_test.cc DEPS kestrel_log)
kestrel_test(log_mcap_robustness_test SOURCES mcap_robustness_test.cc DEPS kestrel_log TIMEOUT 600)
