# common/: math and frames, time, configuration, the N1 protocol codec, DDS types and layer, log format.
kestrel_optional_subdirectory(math)
kestrel_optional_subdirectory(time)
kestrel_optional_subdirectory(config)
kestrel_optional_subdirectory(n1)
kestrel_optional_subdirectory(msgs)
kestrel_optional_subdirectory(dds)
kestrel_optional_subdirectory(log)
