#include "online_behavior_selection/controllers/ibvs.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

namespace obs_controllers {
namespace {

namespace fs = std::filesystem;

// Fewer ratio-test survivors than this are not checked for one rigid motion (too few to tell).
constexpr int kMinMatchesForRansac = 8;
// outlier_check "fundamental": RANSAC threshold (pixels) on the epipolar lines.
constexpr double kEpipolarThresholdPx = 3.0;
constexpr int kRansacIterations = 100;

bool readMat(const cv::FileStorage& fs_yml, const std::string& key, int rows, int cols,
             cv::Mat* out, const std::string& file, std::string* error) {
  cv::FileNode node = fs_yml[key];
  if (node.empty()) {
    *error = file + ": key '" + key + "' missing";
    return false;
  }
  node >> *out;
  if (out->rows != rows || out->cols != cols || out->type() != CV_64F) {
    *error = file + ": key '" + key + "' must be a " + std::to_string(rows) + "x" +
             std::to_string(cols) + " CV_64F matrix";
    return false;
  }
  if (!cv::checkRange(*out)) {
    *error = file + ": key '" + key + "' has NaN/inf";
    return false;
  }
  return true;
}

}  // namespace

bool loadGoalView(const std::string& views_dir, const std::string& view_id, GoalView* view,
                  std::string* error) {
  const fs::path dir = fs::path(views_dir) / view_id;
  const std::string yml = (dir / "view.yml").string();
  cv::FileStorage store;
  try {
    if (!store.open(yml, cv::FileStorage::READ)) {
      *error = yml + ": cannot open";
      return false;
    }
  } catch (const cv::Exception& e) {
    *error = yml + ": not valid OpenCV YAML";
    return false;
  }
  GoalView v;
  for (const char* key : {"width", "height", "depth_scale", "frame_id", "task", "view_id"}) {
    if (store[key].empty()) {
      *error = yml + ": key '" + key + "' missing";
      return false;
    }
  }
  v.camera.width = static_cast<int>(store["width"]);
  v.camera.height = static_cast<int>(store["height"]);
  v.depth_scale = static_cast<double>(store["depth_scale"]);
  v.frame_id = static_cast<std::string>(store["frame_id"]);
  v.task = static_cast<std::string>(store["task"]);
  v.id = static_cast<std::string>(store["view_id"]);
  if (v.camera.width <= 0 || v.camera.height <= 0) {
    *error = yml + ": key 'width'/'height' must be > 0 (got " + std::to_string(v.camera.width) +
             "x" + std::to_string(v.camera.height) + ")";
    return false;
  }
  if (!(v.depth_scale > 0.0) || !std::isfinite(v.depth_scale)) {
    *error = yml + ": key 'depth_scale' must be > 0 (got " + std::to_string(v.depth_scale) + ")";
    return false;
  }
  if (v.id != view_id) {
    *error = yml + ": key 'view_id' is '" + v.id + "' but the directory is '" + view_id + "'";
    return false;
  }
  cv::Mat K, T;
  if (!readMat(store, "K", 3, 3, &K, yml, error)) return false;
  if (!readMat(store, "T_base_camera", 4, 4, &T, yml, error)) return false;
  v.camera.fx = K.at<double>(0, 0);
  v.camera.fy = K.at<double>(1, 1);
  v.camera.cx = K.at<double>(0, 2);
  v.camera.cy = K.at<double>(1, 2);
  if (!(v.camera.fx > 0.0 && v.camera.fy > 0.0)) {
    *error = yml + ": key 'K' has a non-positive focal length";
    return false;
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = T.at<double>(r, c);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0) {
    *error = yml + ": key 'T_base_camera' has no rotation in its upper-left 3x3";
    return false;
  }
  v.T_base_camera.linear() = R;
  v.T_base_camera.translation() = m.topRightCorner<3, 1>();

  const std::string color_file = (dir / "color.png").string();
  const std::string depth_file = (dir / "depth.png").string();
  v.color = cv::imread(color_file, cv::IMREAD_UNCHANGED);
  if (v.color.empty() || v.color.type() != CV_8UC3) {
    *error = color_file + ": missing or not an 8-bit 3-channel image";
    return false;
  }
  const cv::Mat depth_raw = cv::imread(depth_file, cv::IMREAD_UNCHANGED);
  if (depth_raw.empty() || depth_raw.type() != CV_16UC1) {
    *error = depth_file + ": missing or not a 16-bit single-channel image";
    return false;
  }
  const cv::Size size(v.camera.width, v.camera.height);
  if (v.color.size() != size || depth_raw.size() != size) {
    *error = dir.string() + ": color.png/depth.png size differs from width x height in view.yml";
    return false;
  }
  depth_raw.convertTo(v.depth_m, CV_32F, v.depth_scale);
  *view = std::move(v);
  return true;
}

std::vector<std::string> listGoalViews(const std::string& views_dir) {
  std::vector<std::string> ids;
  std::error_code ec;
  if (!fs::is_directory(views_dir, ec)) return ids;
  for (const auto& entry : fs::directory_iterator(views_dir, ec)) {
    if (entry.is_directory() && fs::exists(entry.path() / "view.yml"))
      ids.push_back(entry.path().filename().string());
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

SiftExtractor::SiftExtractor(const IbvsParams& params)
    : params_(params), sift_(cv::SIFT::create(params.sift_features)) {}

void SiftExtractor::extract(const cv::Mat& bgr, std::vector<cv::KeyPoint>* keypoints,
                            cv::Mat* descriptors) {
  cv::cvtColor(bgr, grey_, cv::COLOR_BGR2GRAY);
  const cv::Mat* input = &grey_;
  if (params_.image_scale < 1.0) {
    cv::resize(grey_, small_, cv::Size(), params_.image_scale, params_.image_scale, cv::INTER_AREA);
    input = &small_;
  }
  sift_->detectAndCompute(*input, cv::noArray(), *keypoints, *descriptors);
  if (params_.image_scale < 1.0) {
    const float s = static_cast<float>(1.0 / params_.image_scale);
    for (auto& kp : *keypoints) {
      kp.pt = (kp.pt + cv::Point2f(0.5f, 0.5f)) * s - cv::Point2f(0.5f, 0.5f);
      kp.size *= s;
    }
  }
}

double depthAt(const cv::Mat& depth_m, double u, double v) {
  const int cu = static_cast<int>(std::lround(u)), cv_ = static_cast<int>(std::lround(v));
  float values[9];
  int n = 0;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int x = cu + du, y = cv_ + dv;
      if (x < 0 || y < 0 || x >= depth_m.cols || y >= depth_m.rows) continue;
      const float z = depth_m.at<float>(y, x);
      if (std::isfinite(z) && z > 0.0f) values[n++] = z;
    }
  }
  if (n < 5) return 0.0;  // mostly holes: an edge pixel, not trustworthy
  std::nth_element(values, values + n / 2, values + n);
  return values[n / 2];
}

void computeGoalFeatures(SiftExtractor* sift, GoalView* view) {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift->extract(view->color, &keypoints, &descriptors);
  view->features.clear();
  view->descriptors.release();
  const CameraIntrinsics& c = view->camera;
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const double u = keypoints[i].pt.x, v = keypoints[i].pt.y;
    const double z = depthAt(view->depth_m, u, v);
    if (z <= 0.0) continue;
    GoalFeature f;
    f.pixel = Eigen::Vector2d(u, v);
    f.p_camera = Eigen::Vector3d((u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z);
    view->features.push_back(f);
    view->descriptors.push_back(descriptors.row(static_cast<int>(i)));
  }
}

std::vector<FeaturePixel> featurePixels(const FeatureSnapshot& snapshot, const GoalView& view,
                                        const CameraIntrinsics& camera,
                                        const Eigen::Isometry3d& T_base_camera, double min_depth) {
  std::vector<FeaturePixel> out;
  if (!camera.valid() || !view.camera.valid()) return out;
  const Eigen::Isometry3d camera_from_base = T_base_camera.inverse();
  // The goal view may have been recorded at another resolution than the current stream.
  const double sx = static_cast<double>(camera.width) / view.camera.width;
  const double sy = static_cast<double>(camera.height) / view.camera.height;
  for (const RememberedFeature& f : snapshot.features) {
    if (f.goal_index < 0 || f.goal_index >= static_cast<int>(view.features.size())) continue;
    const Eigen::Vector3d p = camera_from_base * f.p_base;
    if (!(p.z() >= min_depth) || !p.allFinite()) continue;
    FeaturePixel px;
    px.current = {camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy};
    const Eigen::Vector2d& g = view.features[f.goal_index].pixel;
    px.goal = {g.x() * sx, g.y() * sy};
    px.observed_now = f.observed_time == snapshot.image_time;
    out.push_back(px);
  }
  return out;
}

FeatureTracker::FeatureTracker(const std::vector<std::shared_ptr<const GoalView>>& views,
                               const IbvsParams& params)
    : views_(views), params_(params), sift_(params), matcher_(cv::NORM_L2) {}

std::shared_ptr<const FeatureSnapshot> FeatureTracker::process(
    int view_index, const cv::Mat& bgr, const cv::Mat& depth_m, const CameraIntrinsics& camera,
    const Eigen::Isometry3d& T_base_camera, double time) {
  auto snapshot = std::make_shared<FeatureSnapshot>();
  snapshot->view_index = view_index;
  snapshot->image_time = time;
  if (view_index < 0 || view_index >= static_cast<int>(views_.size())) return snapshot;
  const GoalView& view = *views_[view_index];
  std::vector<RememberedFeature>& memory = memory_[view_index];
  if (memory.size() != view.features.size()) {
    memory.assign(view.features.size(), RememberedFeature());
    for (size_t i = 0; i < memory.size(); ++i) memory[i].goal_index = static_cast<int>(i);
  }

  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift_.extract(bgr, &keypoints, &descriptors);
  std::vector<int> best_query(view.features.size(), -1);
  std::vector<float> best_distance(view.features.size(), INFINITY);
  if (!descriptors.empty() && !view.descriptors.empty() && view.descriptors.rows >= 2) {
    std::vector<std::vector<cv::DMatch>> knn;
    matcher_.knnMatch(descriptors, view.descriptors, knn, 2);
    for (const auto& m : knn) {
      if (m.size() < 2 || m[0].distance >= params_.ratio_test * m[1].distance) continue;
      const int goal = m[0].trainIdx;
      if (m[0].distance < best_distance[goal]) {
        best_distance[goal] = m[0].distance;
        best_query[goal] = m[0].queryIdx;
      }
    }
  }
  std::vector<int> goals;
  std::vector<cv::Point3f> goal_points;  // goal camera frame, from the goal view's depth
  std::vector<cv::Point2f> goal_px, current_px;
  for (size_t g = 0; g < best_query.size(); ++g) {
    if (best_query[g] < 0) continue;
    goals.push_back(static_cast<int>(g));
    const Eigen::Vector3d& p = view.features[g].p_camera;
    goal_points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                             static_cast<float>(p.z()));
    goal_px.emplace_back(view.features[g].pixel.x(), view.features[g].pixel.y());
    current_px.push_back(keypoints[best_query[g]].pt);
  }
  // "pnp": keep only the matches that one rigid camera motion from the goal view explains (PnP
  // RANSAC of the goal's 3-D points on the pixels matched now). A fundamental matrix accepts
  // any displacement along an epipolar line, and so kept a ball lying elsewhere than in the goal
  // view while the camera moved along it: 14 of 124 matches 140 px off, which held the IBVS 12
  // degrees short of its goal (ball seed 2). Too few matches to tell: all are kept;
  // no consistent motion found: nothing from this image enters the memory.
  std::vector<uchar> inlier(goals.size(), 1);
  if (goals.size() >= kMinMatchesForRansac) {
    if (params_.outlier_check == "pnp") {
      std::fill(inlier.begin(), inlier.end(), 0);
      const cv::Matx33d K(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
      cv::Mat rvec, tvec;
      std::vector<int> inlier_indices;
      bool found = false;
      try {
        found = cv::solvePnPRansac(goal_points, current_px, K, cv::noArray(), rvec, tvec, false,
                                   kRansacIterations,
                                   static_cast<float>(params_.inlier_reprojection_px), 0.99,
                                   inlier_indices, cv::SOLVEPNP_EPNP);
      } catch (const cv::Exception&) {
        found = false;  // a degenerate point set (all on a line, say): as no motion found
      }
      if (found)
        for (int k : inlier_indices)
          if (k >= 0 && k < static_cast<int>(inlier.size())) inlier[k] = 1;
    } else {  // "fundamental" (validateParams admits no other value)
      cv::Mat F = cv::findFundamentalMat(goal_px, current_px, cv::FM_RANSAC, kEpipolarThresholdPx,
                                         0.99, inlier);
      if (F.empty()) std::fill(inlier.begin(), inlier.end(), 1);
    }
  }
  snapshot->rejected_now = static_cast<int>(std::count(inlier.begin(), inlier.end(), 0));
  for (size_t k = 0; k < goals.size(); ++k) {
    if (!inlier[k]) continue;
    const double u = current_px[k].x, v = current_px[k].y;
    const double z = depthAt(depth_m, u, v);
    if (z < params_.min_depth) continue;
    const Eigen::Vector3d p_cam((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z,
                                z);
    RememberedFeature& entry = memory[goals[k]];
    entry.p_base = T_base_camera * p_cam;
    entry.observed_time = time;
    ++snapshot->matched_now;
  }

  // Choice of the servoed subset. First the features of the previous snapshot that this image
  // observed again: a subset that changes from frame to frame steps the servo law (a different
  // interaction matrix each frame), which shook the arm. Then newly observed ones, spread over
  // the list; then the newest remembered ones.
  std::vector<const RememberedFeature*> fresh, older;
  for (const auto& entry : memory) {
    if (entry.observed_time <= 0.0 || time - entry.observed_time > params_.memory_max_age) continue;
    (entry.observed_time == time ? fresh : older).push_back(&entry);
  }
  std::sort(older.begin(), older.end(), [](const RememberedFeature* a, const RememberedFeature* b) {
    return a->observed_time > b->observed_time;
  });
  const size_t max_features = static_cast<size_t>(params_.max_features);
  std::vector<bool> taken(memory.size(), false);
  auto take = [&](const RememberedFeature& e) {
    if (snapshot->features.size() >= max_features || taken[e.goal_index]) return;
    taken[e.goal_index] = true;
    snapshot->features.push_back(e);
  };
  for (int goal : last_chosen_[view_index])
    if (goal >= 0 && goal < static_cast<int>(memory.size()) && memory[goal].observed_time == time)
      take(memory[goal]);
  const size_t free_slots = max_features - std::min(max_features, snapshot->features.size());
  std::vector<const RememberedFeature*> new_fresh;
  for (const auto* e : fresh)
    if (!taken[e->goal_index]) new_fresh.push_back(e);
  if (new_fresh.size() > free_slots) {
    for (size_t k = 0; k < free_slots; ++k) take(*new_fresh[k * new_fresh.size() / free_slots]);
  } else {
    for (const auto* e : new_fresh) take(*e);
  }
  for (const auto* e : older) take(*e);
  std::vector<int>& chosen = last_chosen_[view_index];
  chosen.clear();
  for (const auto& f : snapshot->features) chosen.push_back(f.goal_index);
  return snapshot;
}

void IbvsController::activate(const CommandSpec& cmd, int view_index,
                              std::shared_ptr<const GoalView> view) {
  task_.reset();  // a new activation never inherits the previous task
  command_gain_ = cmd.servo_gain > 0.0;
  gain_ = command_gain_ ? cmd.servo_gain : params_.default_gain;
  view_index_ = view_index;
  view_ = std::move(view);
}

void IbvsController::setParams(const IbvsParams& params) {
  params_ = params;
  if (!command_gain_) gain_ = params_.default_gain;
}

bool IbvsController::cameraVelocity(const RobotState& state, const FeatureSnapshot& features,
                                    double now, Vector6d* v_camera, double* pixel_rms,
                                    int* used) const {
  const Eigen::Isometry3d camera_from_base = state.camera.inverse();
  const size_t n_max =
      std::min(features.features.size(), static_cast<size_t>(params_.max_features));
  // vpServo keeps pointers to the feature objects: they live in vectors that never reallocate.
  if (current_.size() != static_cast<size_t>(params_.max_features)) {
    current_.assign(params_.max_features, vpFeaturePoint());
    desired_.assign(params_.max_features, vpFeaturePoint());
    task_.reset();
  }
  scratch_indices_.clear();
  double sum_sq = 0.0;
  int n = 0;
  for (size_t k = 0; k < n_max; ++k) {
    const RememberedFeature& f = features.features[k];
    if (now - f.observed_time > params_.memory_max_age) continue;
    if (f.goal_index < 0 || f.goal_index >= static_cast<int>(view_->features.size())) continue;
    const Eigen::Vector3d p = camera_from_base * f.p_base;
    if (p.z() < params_.min_depth) continue;
    const Eigen::Vector3d& g = view_->features[f.goal_index].p_camera;
    const double x = p.x() / p.z(), y = p.y() / p.z(), xd = g.x() / g.z(), yd = g.y() / g.z();
    current_[n].buildFrom(x, y, p.z());
    desired_[n].buildFrom(xd, yd, g.z());
    scratch_indices_.push_back(f.goal_index);
    sum_sq += (x - xd) * (x - xd) + (y - yd) * (y - yd);
    ++n;
  }
  *used = n;
  if (n < params_.min_features) return false;
  // The same features as last tick: reuse the task (saves its allocations); else a fresh task,
  // since vpServo cannot be emptied and refilled.
  if (!task_ || scratch_indices_ != task_indices_) {
    task_ = std::make_unique<vpServo>();
    task_->setServo(vpServo::EYEINHAND_CAMERA);
    task_->setInteractionMatrixType(vpServo::MEAN, vpServo::PSEUDO_INVERSE);
    for (int k = 0; k < n; ++k) task_->addFeature(current_[k], desired_[k]);
    task_indices_ = scratch_indices_;
  }
  task_->setLambda(gain_);
  if (params_.law_damping > 0.0) {
    // ViSP's interaction matrix and error; the damped inverse instead of its SVD pseudo-inverse
    // (computeControlLaw would compute that too, for nothing).
    const vpMatrix L = task_->computeInteractionMatrix();
    const vpColVector e = task_->computeError();
    using RowMajorL = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
    const Eigen::Map<const RowMajorL> Le(L.data, L.getRows(), 6);  // vpMatrix is row-major
    const Eigen::Map<const Eigen::VectorXd> ee(e.data, e.getRows());
    Eigen::Matrix<double, 6, 6> normal = Le.transpose() * Le;
    normal.diagonal().array() += params_.law_damping * params_.law_damping;
    *v_camera = -gain_ * normal.ldlt().solve(Le.transpose() * ee);
  } else {
    const vpColVector v = task_->computeControlLaw();
    for (int i = 0; i < 6; ++i) (*v_camera)[i] = v[i];
  }
  *pixel_rms = view_->camera.fx * std::sqrt(sum_sq / n);
  return v_camera->allFinite();
}

IbvsLawResult IbvsController::law(const RobotState& state, const FeatureSnapshot* features,
                                  double now) const {
  IbvsLawResult out;
  out.time = now;
  if (!view_) {
    out.hold_reason = "IBVS: no goal view";
  } else if (!features || features->view_index != view_index_) {
    out.hold_reason = "IBVS: no features of view '" + view_->id + "' seen yet";
  } else if (!cameraVelocity(state, *features, now, &out.v_camera, &out.pixel_rms, &out.used)) {
    out.hold_reason = "IBVS: " + std::to_string(out.used) + " usable features of view '" +
                      view_->id + "' (need " + std::to_string(params_.min_features) + ")";
  }
  return out;
}

ControlResult IbvsController::toTwist(const RobotState& state, const IbvsLawResult& law) {
  ControlResult out;
  if (!law.hold_reason.empty()) {
    out.hold_reason = law.hold_reason;
    return out;
  }
  const Eigen::Matrix3d R = state.camera.linear();
  const Eigen::Vector3d w = R * law.v_camera.tail<3>();
  // The camera is rigid on the tool: same angular velocity, linear velocity moved to the tool.
  out.twist.head<3>() =
      R * law.v_camera.head<3>() + w.cross(state.tool.translation() - state.camera.translation());
  out.twist.tail<3>() = w;
  out.error_norm = law.pixel_rms;
  return out;
}

ControlResult IbvsController::compute(const RobotState& state, const FeatureSnapshot* features,
                                      double now) const {
  return toTwist(state, law(state, features, now));
}

}  // namespace obs_controllers
