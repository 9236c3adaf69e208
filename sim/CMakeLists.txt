# sim/: kestrel-sim, the hardware stand-in (M100 dynamics, wind, the N1 over a pty).
kestrel_optional_subdirectory(vehicle)
kestrel_optional_subdirectory(n1_emulator)
kestrel_optional_subdirectory(truth)
kestrel_optional_subdirectory(zr300)
kestrel_optional_subdirectory(faults)
kestrel_optional_subdirectory(pilot)
kestrel_optional_subdirectory(app)
