// How inputs reach the tick: each written by a callback, read by the tick without waiting on it.
#pragma once

#include <atomic>
#include <memory>
#include <utility>

#include <ros/time.h>

namespace online_behavior_selection {

// Latest value of one input: an immutable snapshot swapped in and out atomically (shared_ptr
// atomic store/load); the reader keeps its copy alive for as long as it uses it (one tick).
template <typename T>
class LatestSlot {
 public:
  void put(std::shared_ptr<const T> value) { std::atomic_store(&value_, std::move(value)); }
  std::shared_ptr<const T> get() const { return std::atomic_load(&value_); }

 private:
  std::shared_ptr<const T> value_;
};

template <typename T>
struct Stamped {
  T value;
  double time;  // receipt time on the controller clock (lockstep: the message's stamp)
  ros::Time stamp = ros::Time(0);  // the message's header stamp
};

}  // namespace online_behavior_selection
