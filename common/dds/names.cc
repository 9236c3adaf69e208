#include "common/dds/names.h"

#include <stdexcept>

#include "common/msgs/topics.h"

namespace kestrel::dds {
namespace {

// DDS topic names are limited by rmw to 255 characters (including "rt/").
constexpr std::size_t kMaxTopicNameLength = 255;

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string show_char(char c) {
  if (c == ' ') return "' ' (space)";
  if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) {
    constexpr char kHex[] = "0123456789abcdef";
    const auto u = static_cast<unsigned char>(c);
    return std::string("byte 0x") + kHex[u >> 4] + kHex[u & 0xf];
  }
  return std::string("'") + c + "'";
}

// Validates a name of one or more tokens; `what` names the thing for messages.
std::optional<std::string> name_error(std::string_view name, std::string_view what,
                                      bool allow_slash) {
  const std::string quoted = std::string(what) + " '" + std::string(name) + "'";
  if (name.empty()) return std::string(what) + " is empty";
  if (name.front() == '/')
    return quoted + " must not start with '/' (give it relative to the vehicle namespace)";
  if (name.back() == '/') return quoted + " must not end with '/'";
  bool token_start = true;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const std::string at = " at position " + std::to_string(i);
    if (c == '/') {
      if (!allow_slash)
        return quoted + ": " + show_char(c) + at + " is not allowed in a single name token";
      if (token_start) return quoted + ": repeated '/'" + at;
      token_start = true;
      continue;
    }
    if (!is_name_char(c)) {
      return quoted + ": character " + show_char(c) + at +
             " is not allowed (ROS 2 names use A-Z a-z 0-9 _ and /)";
    }
    if (token_start && is_digit(c))
      return quoted + ": a name token must not start with a digit" + at;
    if (c == '_' && i > 0 && name[i - 1] == '_')
      return quoted + ": repeated '_'" + at + " is not allowed";
    token_start = false;
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> vehicle_name_error(std::string_view vehicle) {
  return name_error(vehicle, "vehicle name", false);
}

std::optional<std::string> topic_suffix_error(std::string_view suffix) {
  return name_error(suffix, "topic name", true);
}

std::string topic_name(std::string_view vehicle, std::string_view suffix) {
  if (auto e = vehicle_name_error(vehicle)) throw std::invalid_argument(*e);
  if (auto e = topic_suffix_error(suffix)) throw std::invalid_argument(*e);
  std::string out;
  out.reserve(msgs::kRosTopicPrefix.size() + vehicle.size() + 1 + suffix.size());
  out.append(msgs::kRosTopicPrefix);
  out.append(vehicle);
  out.push_back('/');
  out.append(suffix);
  if (out.size() > kMaxTopicNameLength) {
    throw std::invalid_argument("topic name '" + out + "' is " + std::to_string(out.size()) +
                                " characters long, more than the " +
                                std::to_string(kMaxTopicNameLength) + " allowed");
  }
  return out;
}

std::optional<ParsedTopic> parse_topic_name(std::string_view dds_topic) {
  if (dds_topic.substr(0, msgs::kRosTopicPrefix.size()) != msgs::kRosTopicPrefix)
    return std::nullopt;
  const std::string_view rest = dds_topic.substr(msgs::kRosTopicPrefix.size());
  const std::size_t slash = rest.find('/');
  if (slash == std::string_view::npos || slash == 0 || slash + 1 >= rest.size())
    return std::nullopt;
  ParsedTopic out{std::string(rest.substr(0, slash)), std::string(rest.substr(slash + 1))};
  if (vehicle_name_error(out.vehicle) || topic_suffix_error(out.suffix)) return std::nullopt;
  return out;
}

}  // namespace kestrel::dds
