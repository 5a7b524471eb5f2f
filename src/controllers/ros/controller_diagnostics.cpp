#include "controller_diagnostics.h"

#include <diagnostic_msgs/DiagnosticArray.h>

#include <sstream>

namespace online_behavior_selection {

void ControllerDiagnostics::reject(const char* input, RejectCounter* counter,
                                   const std::string& why) {
  const uint64_t n = ++counter->count;
  const double now =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_zero_).count();
  double last = counter->last_warning.load();
  if (now - last < 1.0 || !counter->last_warning.compare_exchange_strong(last, now)) return;
  ROS_WARN_NAMED(node_name_, "controller: rejected %s (%lu so far): %s", input,
                 static_cast<unsigned long>(n), why.c_str());
}

void ControllerDiagnostics::publish(const DiagnosticsSnapshot& s) {
  static const std::array<const char*, 6> kInputs = {"joint_states", "wrench",      "command",
                                                     "color_image",  "depth_image", "balls"};
  const double dt = std::max(s.now - last_time_, 1e-9);
  last_time_ = s.now;
  diagnostic_msgs::DiagnosticStatus status;
  status.name = node_name_ + ": inputs and tick";
  status.hardware_id = "online_behavior_selection/controller";
  auto add = [&status](const std::string& key, const std::string& value) {
    diagnostic_msgs::KeyValue kv;
    kv.key = key;
    kv.value = value;
    status.values.push_back(kv);
  };
  auto number = [](double v, int precision) {
    std::ostringstream text;
    text.setf(std::ios::fixed);
    text.precision(precision);
    text << v;
    return text.str();
  };
  for (size_t i = 0; i < kInputs.size(); ++i) {
    const double rate = static_cast<double>(s.received[i] - last_counts_[i]) / dt;
    last_counts_[i] = s.received[i];
    add(std::string(kInputs[i]) + " rate (Hz)", number(rate, 1));
  }
  std::string stale_text;
  for (const auto& name : s.stale) stale_text += (stale_text.empty() ? "" : ", ") + name;
  add("stale inputs", stale_text.empty() ? "none" : stale_text);
  add("joint_states rejected (total)", std::to_string(bad_joint_states.count.load()));
  add("wrench rejected (total)", std::to_string(bad_wrenches.count.load()));
  add("images rejected (total)", std::to_string(bad_images.count.load()));
  add("camera_info rejected (total)", std::to_string(bad_camera_infos.count.load()));
  if (s.waits_for_detections)
    add("frame acks sent without detections (total)", std::to_string(s.detection_wait_timeouts));
  const auto [tick_mean, tick_max, ticks] = tick_time.take();
  add("ticks", std::to_string(ticks));
  add("tick time mean (ms)", number(1e3 * tick_mean, 3));
  add("tick time max (ms)", number(1e3 * tick_max, 3));
  const auto [frame_mean, frame_max, frames] = frame_time.take();
  add("ibvs frames", std::to_string(frames));
  add("ibvs frame time mean (ms)", number(1e3 * frame_mean, 1));
  add("ibvs frame time max (ms)", number(1e3 * frame_max, 1));
  add("active controller", s.active_controller);
  add("last reconfigure", s.last_reconfigure);
  add("reconfigures accepted (total)", std::to_string(s.reconfigures_accepted));
  add("reconfigures refused (total)", std::to_string(s.reconfigures_refused));
  status.level = s.stale.empty() ? diagnostic_msgs::DiagnosticStatus::OK
                                 : diagnostic_msgs::DiagnosticStatus::WARN;
  status.message = s.stale.empty() ? "inputs fresh" : "stale: " + stale_text;
  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  array.status.push_back(status);
  publisher_.publish(array);
}

}  // namespace online_behavior_selection
