// Text for the numeric codes of kestrel_msgs (link, authority, flight status ...), as shown by
// `kestrel status` and in its JSON. Unknown codes give "unknown(<n>)".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace kestrel::gcs {

std::string link_state_name(std::uint8_t code);  // "down", "connecting", "up", "lost"
std::string authority_state_name(
    std::uint8_t code);  // "unknown", "released", "requesting", "obtained", "refused", "lost"
std::string flight_status_name(std::uint8_t code);  // "unknown", "standby", "taking_off", "in_air",
                                                    // "landing", "finished_landing"
std::string control_device_name(std::uint8_t code);  // "remote", "mobile", "onboard", "unknown"
std::string mode_switch_name(std::uint8_t code);     // "unknown", "F", "A", "P"
std::string ack_state_name(std::uint8_t code);  // "none", "accepted", "rejected", "done", "failed"
std::string command_kind_name(std::uint8_t code);  // "takeoff", "land", "hold", "goto", ...
// "takeoff" -> KIND_TAKEOFF; nullopt if unknown.
std::optional<std::uint8_t> command_kind_from_name(std::string_view name);

}  // namespace kestrel::gcs
