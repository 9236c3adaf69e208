// QoS of Kestrel's topics (ROS 2 profiles, see msgs::QosProfile), always with the data
// representation pinned to XCDR1: the encoding rmw_cyclonedds and Fast DDS readers accept.
#pragma once

#include <dds/dds.h>

#include "common/msgs/topics.h"

namespace kestrel::dds {

// Owns a dds_qos_t.
class Qos {
 public:
  Qos();
  ~Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;

  dds_qos_t* get() { return qos_; }
  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

// kDefault: reliable (max blocking 100 ms), keep last 10, volatile.
// kSensorData: best effort, keep last 5, volatile.
// kLatched: reliable, keep last 1, transient local.
// All: data representation XCDR1 only.
Qos make_qos(msgs::QosProfile profile);

const char* to_string(msgs::QosProfile profile);

}  // namespace kestrel::dds
