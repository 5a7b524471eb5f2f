#include "ibvs_workers.h"

#include <chrono>

#include "online_behavior_selection/IbvsFeatures.h"

namespace online_behavior_selection {

namespace oc = obs_controllers;

IbvsWorkers::IbvsWorkers(const oc::ArmKinematics& kinematics,
                         std::vector<std::shared_ptr<const oc::GoalView>> views,
                         const oc::CoreParams& params, Options options)
    : views_(std::move(views)),
      params_(params),
      options_(std::move(options)),
      image_kinematics_(kinematics),
      law_kinematics_(kinematics),
      tracker_(views_, params.ibvs) {}

void IbvsWorkers::start() {
  running_ = true;
  image_thread_ = std::thread(&IbvsWorkers::imageLoop, this);
  if (!options_.lockstep) law_thread_ = std::thread(&IbvsWorkers::lawLoop, this);
}

void IbvsWorkers::stop() {
  running_ = false;
  if (options_.images) options_.images->stop();
  if (law_thread_.joinable()) law_thread_.join();
  if (image_thread_.joinable()) image_thread_.join();
}

void IbvsWorkers::lawLoop() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(1.0 / options_.rate));
  oc::IbvsController ibvs(params_.ibvs);
  std::shared_ptr<const oc::CoreParams> applied;  // live parameters, as the tick's
  uint64_t activation_id = 0;
  auto next = clock::now();
  while (running_ && ros::ok()) {
    if (auto live = options_.live_params(); live && live != applied) {
      ibvs.setParams(live->ibvs);
      applied = std::move(live);
    }
    const auto activation = activation_.get();
    const auto joints = options_.joints->get();
    if (activation && joints) {
      if (activation->id != activation_id) {
        ibvs.activate(activation->command, activation->view_index, views_[activation->view_index]);
        activation_id = activation->id;
      }
      oc::RobotState state;
      state.q = joints->value;
      state.tool = law_kinematics_.toolPose(state.q);
      state.camera = state.tool * law_kinematics_.toolToCamera();
      const auto features = features_.get();
      auto result =
          std::make_shared<oc::IbvsLawResult>(ibvs.law(state, features.get(), options_.clock()));
      result->activation_id = activation->id;
      law_.put(result);
    }
    next += period;
    const auto now = clock::now();
    if (now > next + 10 * period) next = now;
    std::this_thread::sleep_until(next);
  }
}

void IbvsWorkers::publishFeatures(const ImageInput::Frame& frame,
                                  const oc::FeatureSnapshot& snapshot, int view,
                                  const Eigen::Isometry3d& T_base_camera) {
  if (view < 0 || view >= static_cast<int>(views_.size())) return;
  IbvsFeatures msg;
  msg.header.stamp = frame.stamp;
  msg.header.frame_id = frame.frame_id;
  msg.target_view = views_[view]->id;
  for (const oc::FeaturePixel& px : oc::featurePixels(snapshot, *views_[view], frame.camera,
                                                      T_base_camera, params_.ibvs.min_depth)) {
    msg.u.push_back(px.current.x());
    msg.v.push_back(px.current.y());
    msg.goal_u.push_back(px.goal.x());
    msg.goal_v.push_back(px.goal.y());
    msg.observed_now.push_back(px.observed_now);
  }
  options_.features_pub.publish(msg);
}

void IbvsWorkers::imageLoop() {
  while (running_) {
    const std::shared_ptr<ImageInput::Frame> frame =
        options_.images->waitFrame(std::chrono::milliseconds(100));
    if (!frame) continue;
    const int view = options_.images->activeView();
    if (view >= 0) {
      const auto start = std::chrono::steady_clock::now();
      const Eigen::Isometry3d T_base_camera = image_kinematics_.cameraPose(frame->q);
      const auto snapshot =
          tracker_.process(view, frame->bgr, frame->depth_m, frame->camera, T_base_camera,
                           options_.lockstep ? frame->stamp.toSec() : options_.clock());
      features_.put(snapshot);
      // For display only (rviz overlay), and only while someone listens.
      if (snapshot && options_.features_pub.getNumSubscribers() > 0)
        publishFeatures(*frame, *snapshot, view, T_base_camera);
      options_.frame_time->add(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    // After features_.put: the next tick sees this frame's features.
    options_.frame_done(frame->stamp);
  }
}

}  // namespace online_behavior_selection
