# The attitude-step integration test: the default vehicle with the N1 quirks off and still air, so
# that the simulated attitude can be compared with the configured second-order model alone.
extends: ../../../sim/scenarios/default.yaml
name: attitude_step
seed: 7
quirks:
  auto_trim:
    enabled: false
  dead_zone:
    enabled: false
wind:
  preset: none
