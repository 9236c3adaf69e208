// The ROS 2 .msg text of every message type of common/msgs, in the concatenated form of MCAP's
// "ros2msg" schema encoding (what rosbag2 writes): the type's own definition, then for each nested
// type (transitively, each once) a line of 80 '=', a line "MSG: pkg/Name" and its definition.
// Nested types are written fully qualified ("std_msgs/Header header").
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace kestrel::msgs {

// Concatenated definition of `ros_type`, given as "pkg/msg/Name" (or "pkg/Name").
// Throws std::invalid_argument naming the type if it is not one of ours.
std::string ros2_msg_definition(std::string_view ros_type);

// The type's own .msg text only (no nested sections); same lookup and errors.
std::string_view ros2_msg_own_definition(std::string_view ros_type);

// Every type of the table, as "pkg/msg/Name".
std::vector<std::string> ros2_msg_types();

}  // namespace kestrel::msgs
