# tests/: the test suites, one folder per area; integration tests run the real programs.
kestrel_optional_subdirectory(common)
kestrel_optional_subdirectory(n1)
kestrel_optional_subdirectory(sim)
kestrel_optional_subdirectory(daemon)
kestrel_optional_subdirectory(dds)
kestrel_optional_subdirectory(gcs)
kestrel_optional_subdirectory(log)
kestrel_optional_subdirectory(integration)
