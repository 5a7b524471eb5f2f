#include "lockstep_client.h"

#include <algorithm>

namespace online_behavior_selection {

LockstepClient::LockstepClient(std::string node_name, std::string detections_from,
                               double detection_wait_timeout, ros::Publisher tick_ack,
                               ros::Publisher frame_ack)
    : node_name_(std::move(node_name)),
      detections_from_(std::move(detections_from)),
      detection_wait_timeout_(detection_wait_timeout),
      tick_ack_pub_(std::move(tick_ack)),
      frame_ack_pub_(std::move(frame_ack)) {}

void LockstepClient::ackTick(const ros::Time& stamp) {
  std_msgs::Header ack;
  ack.stamp = stamp;
  ack.frame_id = node_name_;
  // the simulator applies the step only once the messages published so far have arrived
  ack.seq = static_cast<uint32_t>(messages_published_.load());
  tick_ack_pub_.publish(ack);
}

void LockstepClient::frameDone(const ros::Time& stamp) {
  got_frame_ = true;
  if (waitsForDetections()) {
    std::lock_guard<std::mutex> lock(mutex_);
    unacked_.emplace_back(stamp, ros::WallTime::now());
    releaseLocked(false);
    return;
  }
  publishFrameAck(stamp);
}

void LockstepClient::detectionsReceived() {
  if (!waitsForDetections()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++detections_received_;
  releaseLocked(false);
}

void LockstepClient::onFrameAck(const std_msgs::Header& msg) {
  if (msg.frame_id != detections_from_) return;
  heard_detector_ = true;
  if (msg.stamp.isZero()) return;  // its "ready"
  std::lock_guard<std::mutex> lock(mutex_);
  detector_acked_ = std::max(detector_acked_, msg.stamp);
  // A restarted detector counts from zero again: take its count as received (a set of it still
  // on its way is then not waited for, once).
  if (msg.seq < detections_announced_) detections_received_ = msg.seq;
  detections_announced_ = msg.seq;
  releaseLocked(false);
}

void LockstepClient::checkDetectionWait() {
  std::lock_guard<std::mutex> lock(mutex_);
  releaseLocked(true);
}

void LockstepClient::releaseLocked(bool timed_out) {
  while (!unacked_.empty()) {
    const auto& [stamp, since] = unacked_.front();
    const bool detected = detector_acked_ >= stamp && detections_received_ >= detections_announced_;
    if (!detected) {
      if (!timed_out || (ros::WallTime::now() - since).toSec() < detection_wait_timeout_) return;
      // The detector never acked it, or a set it announced never came (published before this
      // node connected): stop waiting for those.
      ++detection_wait_timeouts_;
      detections_received_ = std::max(detections_received_, detections_announced_);
      ROS_WARN_THROTTLE_NAMED(5.0, node_name_,
                              "controller: frame %.3f acked without the detections of %s after "
                              "%.2f s (%lu so far)",
                              stamp.toSec(), detections_from_.c_str(), detection_wait_timeout_,
                              static_cast<unsigned long>(detection_wait_timeouts_.load()));
    }
    publishFrameAck(stamp);
    unacked_.pop_front();
  }
}

void LockstepClient::publishFrameAck(const ros::Time& stamp) {
  std_msgs::Header ack;
  ack.stamp = stamp;
  ack.frame_id = node_name_;
  frame_ack_pub_.publish(ack);
}

bool LockstepClient::announceReady(bool images_connected, bool detections_connected) {
  if (got_frame_) return false;
  if (!images_connected) return true;
  // The detections of the first frame, and the detector's ack of it, must not be published
  // before they can arrive here: connected to its detections, and heard on lockstep_frame_ack
  // (it says "ready" there until its first frame; the frame ack publishers include this node).
  if (waitsForDetections() && (!detections_connected || !heard_detector_)) return true;
  publishFrameAck(ros::Time(0));
  return true;
}

}  // namespace online_behavior_selection
