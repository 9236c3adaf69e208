// Writer<T>: publishes samples of a generated type on one topic.
//
//   kestrel::dds::Participant participant;
//   kestrel::dds::Writer<kestrel::msgs::VehicleStatus> writer(
//       participant, kestrel::dds::topic_name("m100", kestrel::msgs::topics::kStatus),
//       kestrel::msgs::QosProfile::kLatched);
//   kestrel::dds::Sample<kestrel::msgs::VehicleStatus> status;
//   kestrel::dds::set_string(status->vehicle, "m100");
//   writer.write(*status);
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "common/dds/endpoint.h"
#include "common/dds/error.h"
#include "common/msgs/types.h"

namespace kestrel::dds {

template <msgs::GeneratedType T>
class Writer {
 public:
  // `descriptor` is the generated T's descriptor (pkg_msg_dds__Name__desc); the default is it.
  Writer(const Participant& participant, std::string topic_name,
         msgs::QosProfile profile = msgs::QosProfile::kDefault,
         const dds_topic_descriptor_t* descriptor = msgs::descriptor<T>())
      : endpoint_(participant, std::move(topic_name), descriptor, profile, EndpointKind::kWriter) {}

  // Publishes (source timestamp: now). Throws Error naming the topic.
  void write(const T& sample) {
    check(dds_write(endpoint_.handle(), &sample), "dds_write on " + endpoint_.topic_name());
  }
  // Publishes with the given source timestamp, ns since the Unix epoch (or the simulator's clock).
  void write(const T& sample, std::int64_t source_time_ns) {
    check(dds_write_ts(endpoint_.handle(), &sample, source_time_ns),
          "dds_write_ts on " + endpoint_.topic_name());
  }

  std::uint32_t matched_readers() const { return endpoint_.matched(); }
  bool wait_for_readers(std::uint32_t count, std::int64_t timeout_ns) const {
    return endpoint_.wait_matched(count, timeout_ns);
  }

  const std::string& topic_name() const { return endpoint_.topic_name(); }
  dds_entity_t handle() const { return endpoint_.handle(); }
  const Endpoint& endpoint() const { return endpoint_; }

 private:
  Endpoint endpoint_;
};

}  // namespace kestrel::dds
