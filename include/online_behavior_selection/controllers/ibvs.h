// Image-based visual servoing to a recorded goal view: goal-view files, SIFT matching (image
// thread), a memory of the goal features' last observed 3-D positions in the base frame, and the
// ViSP servo law evaluated every tick on those points projected through the current camera pose.
#pragma once

#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller.h"
#include "online_behavior_selection/controllers/types.h"

namespace obs_controllers {

struct GoalFeature {
  Eigen::Vector2d pixel;     // goal image, full resolution
  Eigen::Vector3d p_camera;  // goal camera frame (from the goal depth)
};

// <views_dir>/<view_id>/{color.png, depth.png, view.yml}; see doc/controllers.md.
struct GoalView {
  std::string id, task, frame_id;
  CameraIntrinsics camera;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  double depth_scale = 0.001;
  cv::Mat color;                      // CV_8UC3 BGR
  cv::Mat depth_m;                    // CV_32F metres, 0 where unknown
  std::vector<GoalFeature> features;  // SIFT keypoints with valid depth
  cv::Mat descriptors;                // one row per feature
};

// Loads and checks one view; false and a one-line *error naming the file and key otherwise.
bool loadGoalView(const std::string& views_dir, const std::string& view_id, GoalView* view,
                  std::string* error);
// Sub-directory names of views_dir that hold a view.yml, sorted.
std::vector<std::string> listGoalViews(const std::string& views_dir);

// SIFT (OpenCV) on a possibly down-scaled grey image; keypoints returned at full resolution.
class SiftExtractor {
 public:
  explicit SiftExtractor(const IbvsParams& params);
  void extract(const cv::Mat& bgr, std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors);

 private:
  IbvsParams params_;
  cv::Ptr<cv::Feature2D> sift_;
  cv::Mat grey_, small_;
};

// Fills view->features / descriptors from its colour and depth images.
void computeGoalFeatures(SiftExtractor* sift, GoalView* view);

// Depth in metres at a pixel (median of the valid 3x3 neighbourhood), 0 if unknown.
double depthAt(const cv::Mat& depth_m, double u, double v);

// One remembered goal feature: its base-frame position when last observed.
struct RememberedFeature {
  int goal_index = -1;
  Eigen::Vector3d p_base;
  double observed_time = 0;
};

// Published by the image thread, read by the tick; immutable once published.
struct FeatureSnapshot {
  int view_index = -1;
  double image_time = 0;  // time of the image that produced it
  int matched_now = 0;    // features matched in that image
  int rejected_now = 0;   // ratio-test matches no rigid motion from the goal view explains
  std::vector<RememberedFeature> features;  // newest observations first, at most max_features
};

// A remembered feature as drawn on the current image: where it projects now and where the goal
// view has it (pixels of the given intrinsics; the goal scaled to them); for display only.
struct FeaturePixel {
  Eigen::Vector2d current, goal;
  bool observed_now = false;  // matched in the snapshot's image (else predicted from memory)
};
// Features of `snapshot` in front of the camera at T_base_camera (base frame), with a goal.
std::vector<FeaturePixel> featurePixels(const FeatureSnapshot& snapshot, const GoalView& view,
                                        const CameraIntrinsics& camera,
                                        const Eigen::Isometry3d& T_base_camera, double min_depth);

// Image side of IBVS (one thread): match SIFT features of an image to the goal view, update the
// 3-D memory, publish a snapshot.
class FeatureTracker {
 public:
  FeatureTracker(const std::vector<std::shared_ptr<const GoalView>>& views,
                 const IbvsParams& params);
  // depth_m: CV_32F metres aligned to bgr. T_base_camera: camera pose at the image time.
  std::shared_ptr<const FeatureSnapshot> process(int view_index, const cv::Mat& bgr,
                                                 const cv::Mat& depth_m,
                                                 const CameraIntrinsics& camera,
                                                 const Eigen::Isometry3d& T_base_camera,
                                                 double time);

 private:
  std::vector<std::shared_ptr<const GoalView>> views_;
  IbvsParams params_;
  SiftExtractor sift_;
  cv::BFMatcher matcher_;
  std::map<int, std::vector<RememberedFeature>> memory_;  // per view, indexed by goal feature
  std::map<int, std::vector<int>> last_chosen_;  // per view, goal indices of the last snapshot
};

// Which IBVS activation is running (read by a servo-law thread, see IbvsLawResult).
struct IbvsActivation {
  uint64_t id = 0;  // changes with every activation of any controller
  int view_index = -1;
  CommandSpec command;
};

// Camera velocity from the servo law, for one activation and one robot state.
struct IbvsLawResult {
  uint64_t activation_id = 0;
  double time = 0;                       // core clock, when computed
  Vector6d v_camera = Vector6d::Zero();  // [v; w], camera frame
  double pixel_rms = 0;
  int used = 0;
  std::string hold_reason;  // non-empty: no valid velocity
};

// Servo law (ViSP vpServo, eye-in-hand, point features) on the remembered points projected
// through the current camera pose; result is the tool twist realising the camera velocity.
class IbvsController {
 public:
  explicit IbvsController(const IbvsParams& params) : params_(params) {}
  void activate(const CommandSpec& cmd, int view_index, std::shared_ptr<const GoalView> view);
  // New law parameters from the next law() on, the activation and its servo task kept; a running
  // activation whose command gave no servo_gain takes the new default_gain. The feature
  // parameters (max_features, min_features, ...) must not change: the task is sized by them.
  void setParams(const IbvsParams& params);
  int viewIndex() const { return view_index_; }
  double gain() const { return gain_; }  // lambda of the running activation
  // law() then toTwist(): what one tick does when the law runs in the tick.
  ControlResult compute(const RobotState& state, const FeatureSnapshot* features, double now) const;
  // The costly part (vpServo): camera velocity for this state.
  IbvsLawResult law(const RobotState& state, const FeatureSnapshot* features, double now) const;
  // Cheap part: camera velocity -> tool twist at the current state.
  static ControlResult toTwist(const RobotState& state, const IbvsLawResult& law);
  // Camera velocity [v; w] in the camera frame (exposed for tests and the benchmark).
  bool cameraVelocity(const RobotState& state, const FeatureSnapshot& features, double now,
                      Vector6d* v_camera, double* pixel_rms, int* used) const;

 private:
  IbvsParams params_;
  double gain_ = 0.5;
  bool command_gain_ = false;  // gain_ is the command's servo_gain, not default_gain
  int view_index_ = -1;
  std::shared_ptr<const GoalView> view_;
  // Servo task and its features, kept between ticks while the feature set stays the same.
  mutable std::vector<vpFeaturePoint> current_, desired_;
  mutable std::unique_ptr<vpServo> task_;
  mutable std::vector<int> task_indices_, scratch_indices_;
};

}  // namespace obs_controllers
