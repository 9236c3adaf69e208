# kestrel_recorder: `kestrel record` (DDS -> MCAP, ROS 2 profile, CDR bytes straight from DDS) and
# the inspection behind `kestrel log info`.
kestrel_library(kestrel_recorder
  SOURCES recorder.cc log_info.cc
  DEPS kestrel_dds kestrel_msgs kestrel_log kestrel_time nlohmann_json::nlohmann_json)
target_compile_definitions(kestrel_recorder PRIVATE KESTREL_VERSION="${PROJECT_VERSION}")
# The kestrel program (gcs/app, added after this folder) gets the recorder once it is defined: a
# deferred call at the end of gcs/CMakeLists.txt.
function(kestrel_recorder_link_app)
  if(TARGET kestrel)
    target_link_libraries(kestrel PRIVATE kestrel_recorder)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/.. CALL kestrel_recorder_link_app)
