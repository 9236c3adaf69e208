#include "common/dds/qos.h"

#include <utility>

namespace kestrel::dds {
namespace {
constexpr std::int32_t kDefaultDepth = 10;    // ROS default profile
constexpr std::int32_t kSensorDataDepth = 5;  // ROS sensor data profile
constexpr std::int32_t kLatchedDepth = 1;
constexpr dds_duration_t kMaxBlocking =
    DDS_MSECS(100);  // reliable write blocking bound (Cyclone default)
}  // namespace

Qos::Qos() : qos_(dds_create_qos()) {}
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}
Qos::Qos(const Qos& other) : qos_(dds_create_qos()) { dds_copy_qos(qos_, other.qos_); }
Qos& Qos::operator=(const Qos& other) {
  if (this != &other) dds_copy_qos(qos_, other.qos_);
  return *this;
}
Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
Qos& Qos::operator=(Qos&& other) noexcept {
  std::swap(qos_, other.qos_);
  return *this;
}

Qos make_qos(msgs::QosProfile profile) {
  Qos qos;
  dds_qos_t* q = qos.get();
  switch (profile) {
    case msgs::QosProfile::kDefault:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, kMaxBlocking);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, kDefaultDepth);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case msgs::QosProfile::kSensorData:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, kSensorDataDepth);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case msgs::QosProfile::kLatched:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, kMaxBlocking);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, kLatchedDepth);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
  }
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return qos;
}

const char* to_string(msgs::QosProfile profile) {
  switch (profile) {
    case msgs::QosProfile::kDefault:
      return "default (reliable, keep last 10, volatile)";
    case msgs::QosProfile::kSensorData:
      return "sensor data (best effort, keep last 5, volatile)";
    case msgs::QosProfile::kLatched:
      return "latched (reliable, keep last 1, transient local)";
  }
  return "unknown";
}

}  // namespace kestrel::dds
