// Reader<T>: takes samples of a generated type from one topic.
//
//   kestrel::dds::Reader<kestrel::msgs::CommandAck> acks(participant, topic_name("m100",
//   topics::kCommandAck)); if (auto ack = acks.take(500'000'000)) {   // wait up to 0.5 s
//     std::printf("%llu %u\n", (unsigned long long)(*ack)->request_id, (*ack)->state);
//   }
//
// take() copies into an owned Sample<T>; take_each() hands loaned samples to a callback (no copy).
// Only samples with valid data are returned (dispose/unregister notifications are skipped).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "common/dds/endpoint.h"
#include "common/dds/error.h"
#include "common/dds/sample.h"
#include "common/msgs/types.h"

namespace kestrel::dds {

template <msgs::GeneratedType T>
class Reader {
 public:
  Reader(const Participant& participant, std::string topic_name,
         msgs::QosProfile profile = msgs::QosProfile::kDefault,
         const dds_topic_descriptor_t* descriptor = msgs::descriptor<T>())
      : endpoint_(participant, std::move(topic_name), descriptor, profile, EndpointKind::kReader) {}

  // The next valid sample, without waiting; nullopt if none.
  std::optional<Sample<T>> take() { return take_one(nullptr); }
  // The next valid sample, waiting up to timeout_ns (negative: forever); nullopt on timeout.
  std::optional<Sample<T>> take(std::int64_t timeout_ns) {
    if (auto s = take_one(nullptr)) return s;
    if (!endpoint_.wait_for_data(timeout_ns)) return std::nullopt;
    return take_one(nullptr);
  }
  // Same, also returning the sample info (source timestamp, publication handle ...).
  std::optional<Sample<T>> take_with_info(dds_sample_info_t& info) { return take_one(&info); }

  // Takes every available sample (loaned, no copy) and calls f(const T&, const dds_sample_info_t&)
  // for each valid one; returns how many.
  template <class F>
  std::size_t take_each(F&& f) {
    constexpr std::uint32_t kBatch = 16;
    std::size_t count = 0;
    for (;;) {
      void* buffers[kBatch] = {};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = check(dds_take(endpoint_.handle(), buffers, infos, kBatch, kBatch),
                                   "dds_take on " + endpoint_.topic_name());
      for (dds_return_t i = 0; i < n; ++i) {
        if (infos[i].valid_data) {
          f(*static_cast<const T*>(buffers[i]), infos[i]);
          ++count;
        }
      }
      if (n > 0) dds_return_loan(endpoint_.handle(), buffers, n);
      if (n < static_cast<dds_return_t>(kBatch)) return count;
    }
  }

  bool wait_for_data(std::int64_t timeout_ns) const { return endpoint_.wait_for_data(timeout_ns); }
  std::uint32_t matched_writers() const { return endpoint_.matched(); }
  bool wait_for_writers(std::uint32_t count, std::int64_t timeout_ns) const {
    return endpoint_.wait_matched(count, timeout_ns);
  }

  const std::string& topic_name() const { return endpoint_.topic_name(); }
  dds_entity_t handle() const { return endpoint_.handle(); }
  const Endpoint& endpoint() const { return endpoint_; }

 private:
  std::optional<Sample<T>> take_one(dds_sample_info_t* info_out) {
    for (;;) {
      Sample<T> sample(endpoint_.descriptor());
      void* buffers[1] = {sample.get()};
      dds_sample_info_t info;
      const dds_return_t n = check(dds_take(endpoint_.handle(), buffers, &info, 1, 1),
                                   "dds_take on " + endpoint_.topic_name());
      if (n == 0) return std::nullopt;
      if (!info.valid_data) continue;
      if (info_out != nullptr) *info_out = info;
      return sample;
    }
  }

  Endpoint endpoint_;
};

}  // namespace kestrel::dds
