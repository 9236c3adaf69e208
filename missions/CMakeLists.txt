# missions/: mission format, trajectory generation, example missions.
kestrel_optional_subdirectory(format)
kestrel_optional_subdirectory(trajectory)
