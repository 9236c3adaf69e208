// The C types idlc generates from common/msgs/idl/*.idl, with C++ names and their topic
// descriptors.
//
// C type of DDS type pkg::msg::dds_::Name_ is pkg_msg_dds__Name_, its descriptor
// pkg_msg_dds__Name__desc. Strings are char* and sequences {_maximum, _length, _buffer, _release}:
// use kestrel::dds::Sample<T> and the helpers of common/dds/sample.h to own and fill them.
// kestrel::msgs::descriptor<T>() gives the descriptor of a generated type, so that
// kestrel::dds::Writer<T> / Reader<T> can be made without naming it.
#pragma once

#include "builtin_interfaces.h"
#include "diagnostic_msgs.h"
#include "geometry_msgs.h"
#include "kestrel_msgs.h"
#include "nav_msgs.h"
#include "sensor_msgs.h"
#include "std_msgs.h"

namespace kestrel::msgs {

// Primary template: only the generated types below have a descriptor.
template <class T>
struct TypeTraits;

template <class T>
concept GeneratedType = requires {
  TypeTraits<T>::kDescriptor;
};

template <GeneratedType T>
constexpr const dds_topic_descriptor_t* descriptor() {
  return TypeTraits<T>::kDescriptor;
}
// The ROS 2 type name, "pkg/msg/Name".
template <GeneratedType T>
constexpr const char* ros_type_name() {
  return TypeTraits<T>::kRosName;
}

#define KESTREL_MSGS_TYPE(alias, pkg, name)                                                      \
  using alias = pkg##_msg_dds__##name##_;                                                        \
  template <>                                                                                    \
  struct TypeTraits<alias> {                                                                     \
    static constexpr const dds_topic_descriptor_t* kDescriptor = &pkg##_msg_dds__##name##__desc; \
    static constexpr const char* kRosName = #pkg "/msg/" #name;                                  \
  };

KESTREL_MSGS_TYPE(Time, builtin_interfaces, Time)
KESTREL_MSGS_TYPE(Duration, builtin_interfaces, Duration)
KESTREL_MSGS_TYPE(Header, std_msgs, Header)
KESTREL_MSGS_TYPE(String, std_msgs, String)
KESTREL_MSGS_TYPE(Vector3, geometry_msgs, Vector3)
KESTREL_MSGS_TYPE(Point, geometry_msgs, Point)
KESTREL_MSGS_TYPE(Quaternion, geometry_msgs, Quaternion)
KESTREL_MSGS_TYPE(Pose, geometry_msgs, Pose)
KESTREL_MSGS_TYPE(PoseStamped, geometry_msgs, PoseStamped)
KESTREL_MSGS_TYPE(PointStamped, geometry_msgs, PointStamped)
KESTREL_MSGS_TYPE(Vector3Stamped, geometry_msgs, Vector3Stamped)
KESTREL_MSGS_TYPE(Twist, geometry_msgs, Twist)
KESTREL_MSGS_TYPE(TwistStamped, geometry_msgs, TwistStamped)
KESTREL_MSGS_TYPE(Accel, geometry_msgs, Accel)
KESTREL_MSGS_TYPE(PoseWithCovariance, geometry_msgs, PoseWithCovariance)
KESTREL_MSGS_TYPE(PoseWithCovarianceStamped, geometry_msgs, PoseWithCovarianceStamped)
KESTREL_MSGS_TYPE(TwistWithCovariance, geometry_msgs, TwistWithCovariance)
KESTREL_MSGS_TYPE(Wrench, geometry_msgs, Wrench)
KESTREL_MSGS_TYPE(WrenchStamped, geometry_msgs, WrenchStamped)
KESTREL_MSGS_TYPE(Transform, geometry_msgs, Transform)
KESTREL_MSGS_TYPE(TransformStamped, geometry_msgs, TransformStamped)
KESTREL_MSGS_TYPE(Odometry, nav_msgs, Odometry)
KESTREL_MSGS_TYPE(Path, nav_msgs, Path)
KESTREL_MSGS_TYPE(Imu, sensor_msgs, Imu)
KESTREL_MSGS_TYPE(BatteryState, sensor_msgs, BatteryState)
KESTREL_MSGS_TYPE(Image, sensor_msgs, Image)
KESTREL_MSGS_TYPE(CompressedImage, sensor_msgs, CompressedImage)
KESTREL_MSGS_TYPE(RegionOfInterest, sensor_msgs, RegionOfInterest)
KESTREL_MSGS_TYPE(CameraInfo, sensor_msgs, CameraInfo)
KESTREL_MSGS_TYPE(PointField, sensor_msgs, PointField)
KESTREL_MSGS_TYPE(PointCloud2, sensor_msgs, PointCloud2)
KESTREL_MSGS_TYPE(KeyValue, diagnostic_msgs, KeyValue)
KESTREL_MSGS_TYPE(DiagnosticStatus, diagnostic_msgs, DiagnosticStatus)
KESTREL_MSGS_TYPE(DiagnosticArray, diagnostic_msgs, DiagnosticArray)
KESTREL_MSGS_TYPE(VehicleStatus, kestrel_msgs, VehicleStatus)
KESTREL_MSGS_TYPE(ViSensorStatus, kestrel_msgs, ViSensorStatus)
KESTREL_MSGS_TYPE(EstimatorHealth, kestrel_msgs, EstimatorHealth)
KESTREL_MSGS_TYPE(LinkHealth, kestrel_msgs, LinkHealth)
KESTREL_MSGS_TYPE(AutopilotState, kestrel_msgs, AutopilotState)
KESTREL_MSGS_TYPE(CommandAuth, kestrel_msgs, CommandAuth)
KESTREL_MSGS_TYPE(Command, kestrel_msgs, Command)
KESTREL_MSGS_TYPE(CommandAck, kestrel_msgs, CommandAck)
KESTREL_MSGS_TYPE(MissionChunk, kestrel_msgs, MissionChunk)
KESTREL_MSGS_TYPE(MissionProgress, kestrel_msgs, MissionProgress)
KESTREL_MSGS_TYPE(N1Setpoint, kestrel_msgs, N1Setpoint)

#undef KESTREL_MSGS_TYPE

}  // namespace kestrel::msgs
