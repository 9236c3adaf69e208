#include "common/dds/error.h"

namespace kestrel::dds {

Error::Error(std::string what, dds_return_t code)
    : std::runtime_error(std::move(what)), code_(code) {}

dds_return_t check(dds_return_t rc, std::string_view what) {
  if (rc < 0) {
    throw Error(std::string(what) + ": " + dds_strretcode(rc) + " (" + std::to_string(rc) + ")",
                rc);
  }
  return rc;
}

}  // namespace kestrel::dds
