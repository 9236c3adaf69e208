kestrel_test(time_test SOURCES clock_test.cc lockstep_test.cc DEPS kestrel_time)
