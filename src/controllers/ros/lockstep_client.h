// The controller's side of the lockstep protocol (doc/interfaces.md, Lockstep): the simulator
// publishes the joint state of sim time t and waits until every lockstep node has acked it, and
// renders a camera frame and waits until every node has acked that frame, before it steps on.
//  - tick acks (lockstep_ack): one per joint state, after the tick's command; its seq is the
//    number of messages this node published so far, so the simulator also waits for those still
//    on their way;
//  - frame acks (lockstep_frame_ack): one per colour frame, once done with it (features
//    published, rejected, or nothing to do); stamp 0 = "ready" until the first frame. With a
//    detector to wait for (lockstep_detections_from), a frame's ack waits until the detector
//    has acked it and every detection set it announced (its ack's seq) has arrived here;
//  - inputs by stamp (StampedHistory): a tick at t uses only the other nodes' messages stamped
//    before t.
// The nodelet owns the topics (its publishers are handed in) and calls in from its callbacks,
// the image thread and its timers; every method is thread-safe and none blocks for long.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <ros/ros.h>
#include <std_msgs/Header.h>

#include "input_slots.h"

namespace online_behavior_selection {

// The inputs another node publishes while it processes the samples of sim time t (the
// supervisor's wrench and command) may reach this node before or after its own joint state of
// t. A tick at t therefore uses only messages stamped before t, which were published before the
// simulator advanced to t: the same messages whatever the load.
template <typename T>
class StampedHistory {
 public:
  void put(const std::shared_ptr<const Stamped<T>>& value) {
    std::lock_guard<std::mutex> lock(mutex_);
    items_.push_back(value);
    while (items_.size() > 16) items_.pop_front();
  }
  // The one with the newest stamp before `before`; of equal stamps the last received, or with
  // `rank` (e.g. the command sequence) the highest rank. Receipt order alone is not enough: a
  // repeat of an older message may arrive after a newer one.
  template <typename Rank>
  std::shared_ptr<const Stamped<T>> before(const ros::Time& before, Rank rank) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::shared_ptr<const Stamped<T>> best;
    for (const auto& item : items_) {
      if (!(item->stamp < before)) continue;
      if (!best || item->stamp > best->stamp ||
          (item->stamp == best->stamp && rank(item->value) >= rank(best->value)))
        best = item;
    }
    return best;
  }

 private:
  mutable std::mutex mutex_;
  std::deque<std::shared_ptr<const Stamped<T>>> items_;
};

class LockstepClient {
 public:
  // node_name: this node's resolved name (the acks' frame_id). detections_from: the detector's
  // global node name, or empty for none. detection_wait_timeout: wall s, then a frame is acked
  // without its detections (counted).
  LockstepClient(std::string node_name, std::string detections_from, double detection_wait_timeout,
                 ros::Publisher tick_ack, ros::Publisher frame_ack);

  bool waitsForDetections() const { return !detections_from_.empty(); }

  // Every message the simulator must have received before it applies the step (commands, the
  // hand inflation): counted into the next tick ack's seq.
  void messagePublished() { ++messages_published_; }
  // After the tick on the joint state stamped `stamp` (also one rejected: the simulator waits
  // for an ack either way).
  void ackTick(const ros::Time& stamp);

  // This node is done with the colour frame stamped `stamp`.
  void frameDone(const ros::Time& stamp);
  // A detection set arrived (call after storing it, so that a released ack finds it there).
  void detectionsReceived();
  // A message on lockstep_frame_ack (any node's; only the detector's count).
  void onFrameAck(const std_msgs::Header& msg);
  // Acks the frames waited for longer than detection_wait_timeout (a wall timer calls it).
  void checkDetectionWait();
  // "Ready" (a frame ack stamped 0) while no frame has come yet, once this node would not miss
  // one: images_connected (colour and depth publishers, camera_info), and with a detector, its
  // detections connected and the detector heard on lockstep_frame_ack. False once a frame has
  // come (the caller stops asking).
  bool announceReady(bool images_connected, bool detections_connected);

  uint64_t detectionWaitTimeouts() const { return detection_wait_timeouts_.load(); }

 private:
  // Acks the frames whose detections have all arrived, and (timed_out) those waited for longer
  // than detection_wait_timeout. Caller holds mutex_.
  void releaseLocked(bool timed_out);
  void publishFrameAck(const ros::Time& stamp);

  const std::string node_name_, detections_from_;
  const double detection_wait_timeout_;
  ros::Publisher tick_ack_pub_, frame_ack_pub_;
  std::atomic<uint64_t> messages_published_{0};
  std::atomic<bool> got_frame_{false};

  // The detector acks a frame (on lockstep_frame_ack) after publishing its detections, with
  // Header.seq = the detection sets it has published so far; they travel on a connection of
  // their own and can arrive after the simulator has stepped on (the next tick would not see
  // them). So this node's own ack of a frame waits for both.
  std::mutex mutex_;                                         // callbacks, image thread, wait timer
  std::deque<std::pair<ros::Time, ros::WallTime>> unacked_;  // done here, not yet acked
  ros::Time detector_acked_;                                 // newest frame the detector acked
  uint64_t detections_announced_ = 0;                        // its latest ack's seq
  uint64_t detections_received_ = 0;
  std::atomic<uint64_t> detection_wait_timeouts_{0};
  // the detector was heard on lockstep_frame_ack: its acks will reach this node
  std::atomic<bool> heard_detector_{false};
};

}  // namespace online_behavior_selection
