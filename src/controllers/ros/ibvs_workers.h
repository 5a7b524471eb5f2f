// The IBVS work beside the tick: an image thread (SIFT matching of each frame to the goal view,
// the feature memory; FeatureTracker) and, in timer mode, a servo-law thread evaluating the ViSP
// law at the tick's rate so the tick stays short (in lockstep the tick runs the law itself, for
// determinism). Each hands its results to the tick through a LatestSlot; the tick hands the
// running activation to the law thread the same way. Neither thread takes a lock the tick holds.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include <ros/ros.h>

#include "controller_diagnostics.h"
#include "image_input.h"
#include "input_slots.h"
#include "online_behavior_selection/controllers/ibvs.h"
#include "online_behavior_selection/controllers/kinematics.h"

namespace online_behavior_selection {

class IbvsWorkers {
 public:
  struct Options {
    bool lockstep = false;
    double rate = 500.0;  // Hz of the law thread
    std::function<double()> clock;
    ImageInput* images = nullptr;  // frames to match, done with through frame_done
    std::function<void(const ros::Time&)> frame_done;
    const LatestSlot<Stamped<Eigen::VectorXd>>* joints = nullptr;  // the law thread's state
    // live parameters (LiveParamsServer::latest): the law thread applies a new one
    std::function<std::shared_ptr<const obs_controllers::CoreParams>()> live_params;
    ros::Publisher features_pub;  // ~ibvs_features, for display
    DurationStats* frame_time = nullptr;
  };
  IbvsWorkers(const obs_controllers::ArmKinematics& kinematics,
              std::vector<std::shared_ptr<const obs_controllers::GoalView>> views,
              const obs_controllers::CoreParams& params, Options options);
  ~IbvsWorkers() { stop(); }

  // The image thread; the law thread too unless in lockstep.
  void start();
  void stop();

  // Tick -> law thread: the running activation (null: none).
  void setActivation(std::shared_ptr<const obs_controllers::IbvsActivation> activation) {
    activation_.put(std::move(activation));
  }
  std::shared_ptr<const obs_controllers::FeatureSnapshot> features() const {
    return features_.get();
  }
  std::shared_ptr<const obs_controllers::IbvsLawResult> law() const { return law_.get(); }

 private:
  void imageLoop();
  void lawLoop();
  void publishFeatures(const ImageInput::Frame& frame,
                       const obs_controllers::FeatureSnapshot& snapshot, int view,
                       const Eigen::Isometry3d& T_base_camera);

  std::vector<std::shared_ptr<const obs_controllers::GoalView>> views_;
  const obs_controllers::CoreParams params_;  // start-up values
  Options options_;
  obs_controllers::ArmKinematics image_kinematics_;  // each thread has its own solvers
  obs_controllers::ArmKinematics law_kinematics_;
  obs_controllers::FeatureTracker tracker_;
  LatestSlot<obs_controllers::FeatureSnapshot> features_;   // image thread -> tick
  LatestSlot<obs_controllers::IbvsActivation> activation_;  // tick -> law thread
  LatestSlot<obs_controllers::IbvsLawResult> law_;          // law thread -> tick
  std::atomic<bool> running_{false};
  std::thread image_thread_, law_thread_;
};

}  // namespace online_behavior_selection
