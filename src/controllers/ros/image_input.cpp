#include "image_input.h"

#include <cmath>

#include <sensor_msgs/image_encodings.h>

namespace online_behavior_selection {

namespace oc = obs_controllers;
namespace enc = sensor_msgs::image_encodings;

ImageInput::ImageInput(double pair_tolerance, bool lockstep, std::function<double()> clock,
                       DoneFn done, RejectFn reject)
    : pair_tolerance_(pair_tolerance),
      lockstep_(lockstep),
      clock_(std::move(clock)),
      done_(std::move(done)),
      reject_(std::move(reject)) {}

void ImageInput::onCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg) {
  auto c = std::make_shared<oc::CameraIntrinsics>();
  c->fx = msg->K[0];
  c->fy = msg->K[4];
  c->cx = msg->K[2];
  c->cy = msg->K[5];
  c->width = static_cast<int>(msg->width);
  c->height = static_cast<int>(msg->height);
  if (!c->valid() || !std::isfinite(c->cx) || !std::isfinite(c->cy)) {
    reject_("camera_info", "zero size or non-positive focal length");
    return;
  }
  camera_.put(c);
}

void ImageInput::addJointState(const ros::Time& stamp, const Eigen::VectorXd& q) {
  std::lock_guard<std::mutex> lock(history_mutex_);
  history_.emplace_back(stamp, q);
  while (history_.size() > 200) history_.pop_front();
}

bool ImageInput::nearestJoints(const ros::Time& stamp, Eigen::VectorXd* q) {
  std::lock_guard<std::mutex> lock(history_mutex_);
  double best = 1e9;
  for (const auto& entry : history_) {
    const double d = std::abs((entry.first - stamp).toSec());
    if (d < best) best = d, *q = entry.second;
  }
  return best < 0.1;
}

void ImageInput::onDepth(const sensor_msgs::Image::ConstPtr& msg) {
  ++depth_received_;
  if (msg->encoding != enc::TYPE_16UC1 && msg->encoding != enc::TYPE_32FC1 &&
      msg->encoding != enc::MONO16) {
    reject_("depth image", "encoding '" + msg->encoding + "' (16UC1 or 32FC1)");
    return;
  }
  cv_bridge::CvImageConstPtr depth;
  try {
    depth = cv_bridge::toCvShare(msg);
  } catch (const cv_bridge::Exception& e) {
    reject_("depth image", e.what());
    return;
  }
  sensor_msgs::Image::ConstPtr color;
  {
    std::lock_guard<std::mutex> lock(depth_mutex_);
    depth_queue_.push_back(depth);
    while (depth_queue_.size() > 4) depth_queue_.pop_front();
    if (unpaired_color_ &&
        std::abs((unpaired_color_->header.stamp - msg->header.stamp).toSec()) <= pair_tolerance_)
      color.swap(unpaired_color_);
  }
  if (color) process(color);  // outside the lock: process takes it again to pair
}

void ImageInput::onColor(const sensor_msgs::Image::ConstPtr& msg) {
  ++color_received_;
  process(msg);
}

void ImageInput::rejectColor(const sensor_msgs::Image::ConstPtr& msg, const std::string& why) {
  reject_("colour image", why);
  done_(msg->header.stamp);
}

void ImageInput::process(const sensor_msgs::Image::ConstPtr& msg) {
  const auto camera = camera_.get();
  if (!camera) return rejectColor(msg, "no camera_info received yet");
  if (msg->encoding != enc::BGR8 && msg->encoding != enc::RGB8)
    return rejectColor(msg, "encoding '" + msg->encoding + "' (bgr8 or rgb8)");
  if (static_cast<int>(msg->width) != camera->width ||
      static_cast<int>(msg->height) != camera->height) {
    return rejectColor(msg, "size " + std::to_string(msg->width) + "x" +
                                std::to_string(msg->height) + " differs from camera_info " +
                                std::to_string(camera->width) + "x" +
                                std::to_string(camera->height));
  }
  cv_bridge::CvImageConstPtr depth;
  {
    std::lock_guard<std::mutex> lock(depth_mutex_);
    double best = pair_tolerance_;
    for (const auto& d : depth_queue_) {
      const double dt = std::abs((d->header.stamp - msg->header.stamp).toSec());
      if (dt <= best) best = dt, depth = d;
    }
  }
  if (!depth) {  // depth for this frame not here yet: not an error, onDepth pairs it
    sensor_msgs::Image::ConstPtr dropped;
    {
      std::lock_guard<std::mutex> lock(depth_mutex_);
      dropped.swap(unpaired_color_);
      unpaired_color_ = msg;
    }
    if (dropped) done_(dropped->header.stamp);  // its depth never came: done with it
    return;
  }
  if (depth->image.cols != camera->width || depth->image.rows != camera->height) {
    reject_("depth image", "size differs from camera_info");
    done_(msg->header.stamp);
    return;
  }
  image_time_.put(std::make_shared<const double>(lockstep_ ? msg->header.stamp.toSec() : clock_()));
  if (active_view_.load() < 0) {  // no IBVS running: skip the SIFT work
    done_(msg->header.stamp);
    return;
  }
  auto frame = std::make_shared<Frame>();
  try {
    frame->bgr = cv_bridge::toCvCopy(msg, enc::BGR8)->image;
  } catch (const cv_bridge::Exception& e) {
    return rejectColor(msg, e.what());
  }
  if (depth->image.type() == CV_32FC1)
    frame->depth_m = depth->image.clone();
  else
    depth->image.convertTo(frame->depth_m, CV_32F, 0.001);  // 16UC1 is millimetres
  frame->stamp = msg->header.stamp;
  frame->frame_id = msg->header.frame_id;
  frame->camera = *camera;
  if (!nearestJoints(msg->header.stamp, &frame->q))
    return rejectColor(msg, "no joint state within 0.1 s of the image stamp");
  std::shared_ptr<Frame> dropped;
  {
    std::lock_guard<std::mutex> lock(frame_mutex_);
    dropped.swap(pending_frame_);
    pending_frame_ = frame;  // newest wins: never queue stale frames
  }
  frame_ready_.notify_one();
  if (dropped) done_(dropped->stamp);
}

std::shared_ptr<ImageInput::Frame> ImageInput::waitFrame(std::chrono::milliseconds timeout) {
  std::shared_ptr<Frame> frame;
  std::unique_lock<std::mutex> lock(frame_mutex_);
  frame_ready_.wait_for(lock, timeout, [this] { return pending_frame_ || stopped_; });
  frame.swap(pending_frame_);
  return frame;
}

}  // namespace online_behavior_selection
