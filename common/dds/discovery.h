// Seeing which vehicles and topics exist on the domain, without wildcards: a reader of the DDS
// builtin topic DCPSPublication lists every writer (local and remote) with its topic and type name.
// `kestrel status` uses it to find every "rt/<vehicle>/kestrel/status" and then subscribes to each.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/dds/participant.h"

namespace kestrel::dds {

struct Publication {
  std::string topic_name;  // DDS topic name, e.g. "rt/m100/kestrel/status"
  std::string type_name;   // DDS type name, e.g. "kestrel_msgs::msg::dds_::VehicleStatus_"
  bool alive = true;       // false once the writer is gone
};

class PublicationWatcher {
 public:
  explicit PublicationWatcher(const Participant& participant);
  ~PublicationWatcher();
  PublicationWatcher(const PublicationWatcher&) = delete;
  PublicationWatcher& operator=(const PublicationWatcher&) = delete;

  // Publications discovered (or gone) since the last call; does not wait.
  std::vector<Publication> poll();
  // Waits up to timeout_ns for discovery news, then polls.
  std::vector<Publication> poll(std::int64_t timeout_ns);

  // Vehicle names seen so far that publish `suffix` (e.g. msgs::topics::kStatus).
  std::set<std::string> vehicles_with(const std::string& suffix) const;

 private:
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t condition_ = 0;
  struct Known {
    std::string topic_name;
    std::string type_name;
  };
  std::map<std::string, Known> known_;  // by writer GUID (hex), alive writers only
};

}  // namespace kestrel::dds
