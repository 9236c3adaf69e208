# kestrel_msgs: the IDL of every topic (ROS 2 standard types under their rmw_cyclonedds names, and
# Kestrel's own kestrel_msgs types), compiled by Cyclone's idlc into C types and topic descriptors,
# plus the topic-name table (topics.h) and the ROS 2 .msg texts for logs (ros2_msg_definitions.h).
set(KESTREL_MSGS_IDL
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/builtin_interfaces.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/std_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/geometry_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/nav_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/sensor_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/diagnostic_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/kestrel_msgs.idl)

# Generated <family>.h / <family>.c land flat in this build folder (the IDL includes each other by
# file name, and so do the generated headers). Include them through common/msgs/types.h.
idlc_generate(TARGET kestrel_msgs_idl FILES ${KESTREL_MSGS_IDL}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/idl
  DEFAULT_EXTENSIBILITY final)
get_target_property(KESTREL_MSGS_GENERATED kestrel_msgs_idl INTERFACE_SOURCES)
list(FILTER KESTREL_MSGS_GENERATED INCLUDE REGEX "\\.c$")

kestrel_library(kestrel_msgs
  SOURCES ${KESTREL_MSGS_GENERATED} topics.cc ros2_msg_definitions.cc
  DEPS CycloneDDS::ddsc)
add_dependencies(kestrel_msgs kestrel_msgs_idl_generate)
target_include_directories(kestrel_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
