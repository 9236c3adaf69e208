// Errors of the DDS layer: every failing Cyclone call becomes a kestrel::dds::Error that says what
// was attempted, on which topic, and Cyclone's own text for the code (dds_strretcode).
#pragma once

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace kestrel::dds {

class Error : public std::runtime_error {
 public:
  Error(std::string what, dds_return_t code);
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Throws Error("<what>: <dds_strretcode(rc)> (<rc>)") when rc < 0; returns rc otherwise.
dds_return_t check(dds_return_t rc, std::string_view what);

// Same for entity handles (negative handles are return codes).
inline dds_entity_t check_entity(dds_entity_t e, std::string_view what) {
  return static_cast<dds_entity_t>(check(static_cast<dds_return_t>(e), what));
}

}  // namespace kestrel::dds
