// A DDS domain participant on ROS_DOMAIN_ID, using Kestrel's loopback configuration by default.
//
// Configuration: Cyclone reads CYCLONEDDS_URI when the first participant of the process is created.
// If CYCLONEDDS_URI is unset, the Participant sets it to config/cyclonedds-loopback.xml, looked up
//   1. relative to the running executable: <dir of /proc/self/exe>/../../config/ (build/bin/kestrel
//      -> <repo>/config; also build/tests/<test> -> <repo>/config), then
//   2. at the source tree's path compiled in (KESTREL_DDS_SOURCE_CONFIG), so a build folder outside
//      the repository still works.
// The executable-relative path wins so that a moved checkout keeps working. If neither file exists,
// CYCLONEDDS_URI stays unset (Cyclone's defaults) and a warning is printed once on stderr. A user's
// own CYCLONEDDS_URI is never overridden.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <optional>
#include <string>

namespace kestrel::dds {

struct ParticipantOptions {
  // DDS domain; nullopt: ROS_DOMAIN_ID from the environment, or 0 when unset.
  std::optional<std::uint32_t> domain_id;
  // Sets CYCLONEDDS_URI to the loopback config if it is unset (see above).
  bool default_loopback_config = true;
};

// The domain from ROS_DOMAIN_ID (0 if unset); throws std::invalid_argument if it is not an integer
// in 0..232 (ROS 2's range).
std::uint32_t domain_id_from_environment();

// The loopback configuration file found by the rules above, or "" if none exists.
std::string default_config_path();

// Applies the rule above; returns the CYCLONEDDS_URI in effect ("" if none).
std::string ensure_default_config();

class Participant {
 public:
  explicit Participant(const ParticipantOptions& options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&& other) noexcept;
  Participant& operator=(Participant&& other) noexcept;

  dds_entity_t handle() const { return handle_; }
  std::uint32_t domain_id() const { return domain_id_; }

 private:
  dds_entity_t handle_ = 0;
  std::uint32_t domain_id_ = 0;
};

}  // namespace kestrel::dds
