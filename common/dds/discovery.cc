#include "common/dds/discovery.h"

#include "common/dds/error.h"
#include "common/dds/names.h"

namespace kestrel::dds {
namespace {

std::string guid_hex(const dds_guid_t& guid) {
  constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : guid.v) {
    out.push_back(kHex[b >> 4]);
    out.push_back(kHex[b & 0xf]);
  }
  return out;
}

}  // namespace

PublicationWatcher::PublicationWatcher(const Participant& participant) {
  reader_ = check_entity(
      dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "dds_create_reader on DCPSPublication");
  waitset_ = check_entity(dds_create_waitset(participant.handle()),
                          "dds_create_waitset for DCPSPublication");
  condition_ = check_entity(dds_create_readcondition(reader_, DDS_ANY_STATE),
                            "dds_create_readcondition on DCPSPublication");
  check(dds_waitset_attach(waitset_, condition_, 0), "dds_waitset_attach on DCPSPublication");
}

PublicationWatcher::~PublicationWatcher() {
  if (waitset_ > 0) dds_delete(waitset_);
  if (condition_ > 0) dds_delete(condition_);
  if (reader_ > 0) dds_delete(reader_);
}

std::vector<Publication> PublicationWatcher::poll() {
  std::vector<Publication> news;
  constexpr std::uint32_t kBatch = 32;
  for (;;) {
    void* buffers[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n =
        check(dds_take(reader_, buffers, infos, kBatch, kBatch), "dds_take on DCPSPublication");
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(buffers[i]);
      const std::string key = guid_hex(ep->key);
      const bool alive = infos[i].valid_data && infos[i].instance_state == DDS_IST_ALIVE;
      if (alive) {
        Known k{ep->topic_name != nullptr ? ep->topic_name : "",
                ep->type_name != nullptr ? ep->type_name : ""};
        if (known_.find(key) == known_.end()) news.push_back({k.topic_name, k.type_name, true});
        known_[key] = std::move(k);
      } else if (auto it = known_.find(key); it != known_.end()) {
        news.push_back({it->second.topic_name, it->second.type_name, false});
        known_.erase(it);
      }
    }
    if (n > 0) dds_return_loan(reader_, buffers, n);
    if (n < static_cast<dds_return_t>(kBatch)) return news;
  }
}

std::vector<Publication> PublicationWatcher::poll(std::int64_t timeout_ns) {
  check(dds_waitset_wait(waitset_, nullptr, 0, timeout_ns < 0 ? DDS_INFINITY : timeout_ns),
        "dds_waitset_wait on DCPSPublication");
  return poll();
}

std::set<std::string> PublicationWatcher::vehicles_with(const std::string& suffix) const {
  std::set<std::string> out;
  for (const auto& [key, k] : known_) {
    if (auto parsed = parse_topic_name(k.topic_name); parsed && parsed->suffix == suffix)
      out.insert(parsed->vehicle);
  }
  return out;
}

}  // namespace kestrel::dds
