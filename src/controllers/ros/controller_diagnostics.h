// The controller's /diagnostics report: counts and timings written on the hot paths (atomics,
// or a short lock), read and reset by a wall timer that publishes one status.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include <ros/ros.h>

namespace online_behavior_selection {

// Durations (s) of one kind of work since the last report.
class DurationStats {
 public:
  void add(double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    sum_ += seconds;
    max_ = std::max(max_, seconds);
    ++count_;
  }
  // mean, max (s) and count since the previous call
  std::tuple<double, double, uint64_t> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto out = std::make_tuple(count_ ? sum_ / count_ : 0.0, max_, count_);
    sum_ = max_ = 0.0;
    count_ = 0;
    return out;
  }

 private:
  std::mutex mutex_;
  double sum_ = 0.0, max_ = 0.0;
  uint64_t count_ = 0;
};

// Rejections of one input: counted, warned at most once a second per input.
struct RejectCounter {
  std::atomic<uint64_t> count{0};
  std::atomic<double> last_warning{-1e9};
};

// What the nodelet reports besides the counters (read by it when the timer fires).
struct DiagnosticsSnapshot {
  double now = 0.0;  // controller clock
  // messages received so far: joint_states, wrench, command, color_image, depth_image, balls
  std::array<uint64_t, 6> received{};
  std::vector<std::string> stale;  // inputs older than the core's timeouts
  bool waits_for_detections = false;
  uint64_t detection_wait_timeouts = 0;
  std::string active_controller, last_reconfigure;
  uint64_t reconfigures_accepted = 0, reconfigures_refused = 0;
};

class ControllerDiagnostics {
 public:
  // node_name: the status is "<node_name>: inputs and tick". now: the controller clock at start.
  ControllerDiagnostics(std::string node_name, ros::Publisher publisher, double now)
      : node_name_(std::move(node_name)), publisher_(std::move(publisher)), last_time_(now) {}

  // Counts a rejected message of `input` and warns (at most once a second per input).
  void reject(const char* input, RejectCounter* counter, const std::string& why);

  // One status on /diagnostics: rates per second of the controller clock since the last one.
  // Called from one thread (the report timer).
  void publish(const DiagnosticsSnapshot& snapshot);

  RejectCounter bad_joint_states, bad_wrenches, bad_images, bad_camera_infos;
  DurationStats tick_time, frame_time;

 private:
  const std::string node_name_;
  ros::Publisher publisher_;
  std::array<uint64_t, 6> last_counts_{};
  double last_time_;
  const std::chrono::steady_clock::time_point clock_zero_ = std::chrono::steady_clock::now();
};

}  // namespace online_behavior_selection
