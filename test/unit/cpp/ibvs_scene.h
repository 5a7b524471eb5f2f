// Synthetic IBVS scenes for the gtests and the benchmark: a textured plane rendered by a pinhole
// camera (OpenCV warpPerspective + analytic depth), and point scenes projected into goal views.
#pragma once

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "online_behavior_selection/controllers/ibvs.h"

namespace obs_test {

namespace oc = obs_controllers;

inline oc::CameraIntrinsics testCamera() {
  oc::CameraIntrinsics c;
  c.fx = c.fy = 525.0;
  c.cx = 319.5;
  c.cy = 239.5;
  c.width = 640;
  c.height = 480;
  return c;
}

// Random blobs and rectangles on smoothed noise: plenty of SIFT structure, no repetition.
inline cv::Mat makeTexture(int size, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat noise(size, size, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3.0);
  for (int k = 0; k < 250; ++k) {
    const cv::Scalar colour(rng.uniform(0, 255), rng.uniform(0, 255), rng.uniform(0, 255));
    const cv::Point p(rng.uniform(0, size), rng.uniform(0, size));
    if (k % 2)
      cv::circle(noise, p, rng.uniform(4, 30), colour, cv::FILLED);
    else
      cv::rectangle(noise, p, p + cv::Point(rng.uniform(5, 40), rng.uniform(5, 40)), colour,
                    cv::FILLED);
  }
  return noise;
}

// A square textured plane in the base frame: corner origin, in-plane unit axes e1 (texture
// columns) and e2 (rows), `side` metres.
struct TexturedPlane {
  cv::Mat texture;
  Eigen::Vector3d origin, e1, e2;
  double side = 0.6;

  // Plane facing the camera at `distance` along its optical axis, centred on it.
  static TexturedPlane facing(const Eigen::Isometry3d& T_base_camera, double distance,
                              uint64_t seed) {
    TexturedPlane p;
    p.texture = makeTexture(800, seed);
    p.e1 = T_base_camera.linear().col(0);
    p.e2 = T_base_camera.linear().col(1);
    const Eigen::Vector3d centre = T_base_camera * Eigen::Vector3d(0, 0, distance);
    p.origin = centre - 0.5 * p.side * (p.e1 + p.e2);
    return p;
  }

  void render(const Eigen::Isometry3d& T_base_camera, const oc::CameraIntrinsics& c, cv::Mat* bgr,
              cv::Mat* depth_m) const {
    const Eigen::Isometry3d T_cb = T_base_camera.inverse();
    const Eigen::Vector3d o = T_cb * origin, a = T_cb.linear() * e1, b = T_cb.linear() * e2;
    const double res = side / texture.cols;
    Eigen::Matrix3d K;
    K << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
    Eigen::Matrix3d M;
    M.col(0) = a * res;
    M.col(1) = b * res;
    M.col(2) = o;
    const Eigen::Matrix3d H = K * M;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) Hcv.at<double>(r, k) = H(r, k);
    cv::warpPerspective(texture, *bgr, Hcv, cv::Size(c.width, c.height), cv::INTER_LINEAR,
                        cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
    *depth_m = cv::Mat::zeros(c.height, c.width, CV_32F);
    const Eigen::Vector3d n = a.cross(b);
    for (int v = 0; v < c.height; ++v) {
      for (int u = 0; u < c.width; ++u) {
        const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
        const double t = n.dot(o) / n.dot(ray);
        if (!(t > 0.0)) continue;
        const Eigen::Vector3d d = t * ray - o;
        const double s = d.dot(a), w = d.dot(b);
        if (s >= 0 && w >= 0 && s < side && w < side) depth_m->at<float>(v, u) = float(t);
      }
    }
  }
};

// Goal view of known base-frame points seen from T_base_camera (no images: for the servo law).
inline std::shared_ptr<oc::GoalView> pointGoalView(const std::vector<Eigen::Vector3d>& points_base,
                                                   const Eigen::Isometry3d& T_base_camera) {
  auto view = std::make_shared<oc::GoalView>();
  view->id = "goal";
  view->camera = testCamera();
  view->T_base_camera = T_base_camera;
  for (const auto& p : points_base) {
    oc::GoalFeature f;
    f.p_camera = T_base_camera.inverse() * p;
    f.pixel = Eigen::Vector2d(view->camera.fx * f.p_camera.x() / f.p_camera.z() + view->camera.cx,
                              view->camera.fy * f.p_camera.y() / f.p_camera.z() + view->camera.cy);
    view->features.push_back(f);
  }
  return view;
}

}  // namespace obs_test
