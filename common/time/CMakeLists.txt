kestrel_library(kestrel_time SOURCES clock.cc lockstep.cc DEPS Threads::Threads)
