// wam_msgs/RTJointVel spoken without the barrett packages: a message with the same definition
// (float32[] velocities), the same type name and the same MD5 as the driver's.
#pragma once

#include <ros/message_traits.h>
#include <ros/serialization.h>
#include <boost/shared_ptr.hpp>

#include <vector>

namespace online_behavior_selection {

struct WamRTJointVel {
  std::vector<float> velocities;
  using Ptr = boost::shared_ptr<WamRTJointVel>;
  using ConstPtr = boost::shared_ptr<const WamRTJointVel>;
};

}  // namespace online_behavior_selection

namespace ros {
namespace message_traits {

template <>
struct IsMessage<online_behavior_selection::WamRTJointVel> : TrueType {};
template <>
struct IsMessage<const online_behavior_selection::WamRTJointVel> : TrueType {};

template <>
struct MD5Sum<online_behavior_selection::WamRTJointVel> {
  static const char* value() { return "9b1dee67c9ae4d5adf87be09d4bf02ef"; }
  static const char* value(const online_behavior_selection::WamRTJointVel&) { return value(); }
  static const uint64_t static_value1 = 0x9b1dee67c9ae4d5aULL;
  static const uint64_t static_value2 = 0xdf87be09d4bf02efULL;
};

template <>
struct DataType<online_behavior_selection::WamRTJointVel> {
  static const char* value() { return "wam_msgs/RTJointVel"; }
  static const char* value(const online_behavior_selection::WamRTJointVel&) { return value(); }
};

template <>
struct Definition<online_behavior_selection::WamRTJointVel> {
  static const char* value() { return "float32[] velocities\n"; }
  static const char* value(const online_behavior_selection::WamRTJointVel&) { return value(); }
};

}  // namespace message_traits

namespace serialization {

template <>
struct Serializer<online_behavior_selection::WamRTJointVel> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.velocities);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};

}  // namespace serialization
}  // namespace ros
