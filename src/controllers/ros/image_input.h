// The camera inputs of the controller: camera_info, colour and depth images paired by stamp and
// checked, the joint state at each image's stamp, and the hand-over of a frame to the image
// thread (newest wins).
//
// The pairing is by hand rather than message_filters' synchronizers, because of the lockstep
// frame acks (doc/interfaces.md): the simulator waits until every colour frame has been acked
// before it renders the next one, so each colour frame must come out of here exactly once,
// paired or not, as soon as it can. ApproximateTime emits a set only once a later message on
// every topic confirms it is the best match: the frame k would wait for frame k+1, which the
// simulator does not render before frame k is acked. ExactTime emits at once but pairs equal
// stamps only (this pairs within image_pair_tolerance, as a real camera's aligned depth may
// need), and says nothing of a colour frame whose depth never comes until its queue overflows.
// Here a colour frame whose depth is not there yet waits for it (cameras and the simulator
// publish colour first) and is done with when the next colour frame comes without its depth;
// every rejection is also the end of a frame.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <cv_bridge/cv_bridge.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "input_slots.h"
#include "online_behavior_selection/controllers/types.h"

namespace online_behavior_selection {

class ImageInput {
 public:
  struct Frame {
    cv::Mat bgr, depth_m;  // CV_8UC3, CV_32F metres
    ros::Time stamp;
    std::string frame_id;
    obs_controllers::CameraIntrinsics camera;
    Eigen::VectorXd q;  // joint state nearest the image stamp
  };
  // A colour frame is done with here (stamp): rejected, unpaired, or not wanted (no view).
  using DoneFn = std::function<void(const ros::Time& stamp)>;
  // An input rejected: which ("colour image", "depth image", "camera_info") and why.
  using RejectFn = std::function<void(const char* input, const std::string& why)>;
  // clock: the controller clock (timer mode's image times).
  ImageInput(double pair_tolerance, bool lockstep, std::function<double()> clock, DoneFn done,
             RejectFn reject);

  // ROS callbacks (any callback thread).
  void onCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg);
  void onColor(const sensor_msgs::Image::ConstPtr& msg);
  void onDepth(const sensor_msgs::Image::ConstPtr& msg);
  // Every accepted joint state (chain order): the camera pose at an image's stamp.
  void addJointState(const ros::Time& stamp, const Eigen::VectorXd& q);

  // The view the image thread tracks (the running IBVS's, -1: none): without one a paired
  // frame is done with at once, no SIFT work.
  void setActiveView(int view) { active_view_.store(view); }
  int activeView() const { return active_view_.load(); }

  // Image thread: the newest pending frame, waiting at most `timeout` (null: none).
  std::shared_ptr<Frame> waitFrame(std::chrono::milliseconds timeout);
  // Ends the image thread's wait (at shutdown).
  void stop() {
    stopped_ = true;
    frame_ready_.notify_all();
  }

  // For the tick: the intrinsics, and the time of the newest valid pair.
  std::shared_ptr<const obs_controllers::CameraIntrinsics> camera() const { return camera_.get(); }
  std::shared_ptr<const double> imageTime() const { return image_time_.get(); }
  uint64_t colorReceived() const { return color_received_.load(); }
  uint64_t depthReceived() const { return depth_received_.load(); }

 private:
  // Pairs and checks a colour frame (received, or waiting for its depth).
  void process(const sensor_msgs::Image::ConstPtr& msg);
  void rejectColor(const sensor_msgs::Image::ConstPtr& msg, const std::string& why);
  bool nearestJoints(const ros::Time& stamp, Eigen::VectorXd* q);

  const double pair_tolerance_;
  const bool lockstep_;
  const std::function<double()> clock_;
  const DoneFn done_;
  const RejectFn reject_;
  LatestSlot<obs_controllers::CameraIntrinsics> camera_;
  LatestSlot<double> image_time_;
  std::atomic<int> active_view_{-1};
  std::atomic<uint64_t> color_received_{0}, depth_received_{0};

  std::mutex depth_mutex_;  // callbacks only
  std::deque<cv_bridge::CvImageConstPtr> depth_queue_;
  // A colour image whose depth had not arrived yet: paired when that depth comes.
  sensor_msgs::Image::ConstPtr unpaired_color_;

  std::mutex frame_mutex_;  // callbacks <-> image thread only
  std::condition_variable frame_ready_;
  std::shared_ptr<Frame> pending_frame_;
  std::atomic<bool> stopped_{false};

  // Joint-state history (0.4 s at 500 Hz) for the camera pose at the image time; not tick data.
  std::mutex history_mutex_;
  std::deque<std::pair<ros::Time, Eigen::VectorXd>> history_;
};

}  // namespace online_behavior_selection
