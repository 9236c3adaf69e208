# common/n1: the N1 (DJI OPEN protocol) codec: CRCs, frames, streaming decoder, AES, typed
# commands, broadcast, session logic. No I/O.
kestrel_library(kestrel_n1
  SOURCES crc.cc frame.cc aes.cc commands.cc broadcast.cc session.cc
  DEPS OpenSSL::Crypto)

kestrel_benchmark(kestrel_n1_benchmark SOURCES n1_benchmark.cc DEPS kestrel_n1)
