# Tests of `kestrel mission validate | plan | import-plan`: the real `kestrel` program run as a child
# process on the example missions, the broken files of tests/missions/data and the sample .plan.
kestrel_test(kestrel_gcs_mission_test SOURCES gcs_mission_test.cc
  DEPS kestrel_gcs_client kestrel_mission_format nlohmann_json::nlohmann_json LABELS gcs
  TIMEOUT 300)
add_dependencies(kestrel_gcs_mission_test kestrel)
