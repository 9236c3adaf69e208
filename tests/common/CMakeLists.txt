# tests/common/: the common libraries (math, config).
kestrel_test(common_math_test
  SOURCES so3_test.cc se3_test.cc frames_test.cc numeric_jacobian_test.cc
  DEPS kestrel_math LABELS unit)
if(TARGET kestrel_config)
  kestrel_test(common_config_test SOURCES config_test.cc DEPS kestrel_config LABELS unit)
endif()
