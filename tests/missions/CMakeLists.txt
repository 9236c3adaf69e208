# Tests of the mission libraries: trajectory generation and the mission file format.
kestrel_test(trajectory_test SOURCES trajectory_test.cc DEPS kestrel_trajectory)
kestrel_test(mission_format_test SOURCES mission_format_test.cc DEPS kestrel_mission_format)
