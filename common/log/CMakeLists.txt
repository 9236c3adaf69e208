# kestrel_log: the flight log format (MCAP, ROS 2 profile): writer, validating readers, recovery.
kestrel_library(kestrel_log
  SOURCES crc32.cc mcap_records.cc mcap_writer.cc mcap_reader.cc
  DEPS PkgConfig::ZSTD)

kestrel_benchmark(mcap_benchmark SOURCES mcap_benchmark.cc DEPS kestrel_log)
