// Topic names of a vehicle, by the ROS 2 rules (so ROS 2 tools see them, see topics.h):
// topic_name("m100", "odometry") == "rt/m100/odometry".
//
// Rules checked (ROS 2 "Topic and Service name mapping" design, rcl's validation): a name is
// non-empty; tokens separated by single '/' hold only [A-Za-z0-9_]; no token starts with a digit;
// no "__"; no leading, trailing or repeated '/' (in the relative forms used here); the full DDS
// name stays within 255 characters. A vehicle name is a single token.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace kestrel::dds {

// Empty if `vehicle` is a valid vehicle name, else the reason (naming the character and position).
std::optional<std::string> vehicle_name_error(std::string_view vehicle);
// Empty if `suffix` is a valid relative topic name ("kestrel/status"), else the reason.
std::optional<std::string> topic_suffix_error(std::string_view suffix);

// "rt/<vehicle>/<suffix>"; throws std::invalid_argument with the reason if either part is invalid.
std::string topic_name(std::string_view vehicle, std::string_view suffix);

struct ParsedTopic {
  std::string vehicle;  // first token after "rt/"
  std::string suffix;   // the rest
};
// Splits "rt/<vehicle>/<suffix>"; nullopt if the name has not that shape.
std::optional<ParsedTopic> parse_topic_name(std::string_view dds_topic);

}  // namespace kestrel::dds
