# Per-target settings for the project's own code (no global flags, see ../shared/STYLE.md #17).

# kestrel_target_defaults(<target>): warnings as errors, sanitizers, debug-time NaN initialisation.
function(kestrel_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  target_compile_definitions(${target} PRIVATE $<$<CONFIG:Debug>:EIGEN_INITIALIZE_MATRICES_BY_NAN>)
  if(KESTREL_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${KESTREL_SANITIZE} -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=${KESTREL_SANITIZE})
  endif()
endfunction()

# kestrel_library(<name> SOURCES ... [DEPS ...]): a library of one concern.
# Headers are included by their path from the repository root: #include "common/math/so3.h".
function(kestrel_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  kestrel_target_defaults(${name})
endfunction()

# kestrel_program(<name> SOURCES ... [DEPS ...]): a thin program in build/bin.
function(kestrel_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  kestrel_target_defaults(${name})
endfunction()

# kestrel_test(<name> SOURCES ... [DEPS ...] [LABELS ...] [TIMEOUT s] [PROPERTIES k v ...]): a
# GoogleTest suite run by ctest (PROPERTIES: more ctest properties of every test, e.g.
# FIXTURES_REQUIRED). Tests run from the build folder; KESTREL_SHARED_DIR and KESTREL_SOURCE_DIR are
# in the environment.
function(kestrel_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS;PROPERTIES" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    KESTREL_SHARED_DIR="${KESTREL_SHARED_DIR}" KESTREL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    KESTREL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  kestrel_target_defaults(${name})
  # Flight logs of the daemons a test starts go to the build tree, not the user's log folder.
  set(props TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml"
    ENVIRONMENT_MODIFICATION "KESTREL_LOG_DIR=set:${CMAKE_BINARY_DIR}/test-logs")
  if(ARG_LABELS)
    list(APPEND props LABELS "${ARG_LABELS}")
  endif()
  if(ARG_PROPERTIES)
    list(APPEND props ${ARG_PROPERTIES})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

# kestrel_benchmark(<name> SOURCES ... [DEPS ...]): a Google Benchmark program in build/bench.
function(kestrel_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT KESTREL_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  kestrel_target_defaults(${name})
endfunction()

# kestrel_optional_subdirectory(<dir>): add a folder once it has a CMakeLists.txt.
macro(kestrel_optional_subdirectory dir)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endmacro()
