// Goal-view files: a view in the documented format loads; incomplete or inconsistent ones are
// refused with a message naming the file and the key.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <fstream>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "ibvs_scene.h"

using namespace obs_test;
namespace fs = std::filesystem;

namespace {

struct ViewFiles {
  std::string width = "640", height = "480", view_id = "pregrasp", depth_scale = "0.001";
  bool with_K = true, with_T = true;
  cv::Mat color = cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat depth = cv::Mat(480, 640, CV_16UC1, cv::Scalar(600));
  std::string T = "[ 1., 0., 0., 0.5, 0., 1., 0., 0., 0., 0., 1., 0.8, 0., 0., 0., 1. ]";
};

class GoalViewFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/obs_views_XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const ViewFiles& f, const std::string& subdir = "pregrasp") {
    const fs::path d = fs::path(dir_) / subdir;
    fs::create_directories(d);
    cv::imwrite((d / "color.png").string(), f.color);
    cv::imwrite((d / "depth.png").string(), f.depth);
    std::ofstream yml((d / "view.yml").string());
    yml << "%YAML:1.0\n---\nwidth: " << f.width << "\nheight: " << f.height
        << "\ndepth_scale: " << f.depth_scale << "\nframe_id: camera_color_optical_frame\n"
        << "task: drawer\nview_id: " << f.view_id << "\n";
    if (f.with_K)
      yml << "K: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
             "   data: [ 525., 0., 319.5, 0., 525., 239.5, 0., 0., 1. ]\n";
    if (f.with_T)
      yml << "T_base_camera: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: " << f.T
          << "\n";
  }
  std::string load(oc::GoalView* view, const std::string& id = "pregrasp") {
    std::string error;
    return oc::loadGoalView(dir_, id, view, &error) ? "" : error;
  }
  std::string dir_;
};

}  // namespace

TEST_F(GoalViewFiles, LoadsADocumentedView) {
  write(ViewFiles());
  oc::GoalView view;
  ASSERT_EQ(load(&view), "");
  EXPECT_EQ(view.id, "pregrasp");
  EXPECT_EQ(view.task, "drawer");
  EXPECT_DOUBLE_EQ(view.camera.fx, 525.0);
  EXPECT_DOUBLE_EQ(view.camera.cy, 239.5);
  EXPECT_DOUBLE_EQ(view.T_base_camera.translation().z(), 0.8);
  EXPECT_FLOAT_EQ(view.depth_m.at<float>(100, 100), 0.6f);
  EXPECT_EQ(oc::listGoalViews(dir_), std::vector<std::string>{"pregrasp"});
}

TEST_F(GoalViewFiles, RefusesBrokenViewsNamingFileAndKey) {
  struct Case {
    ViewFiles files;
    std::string expect;
  };
  std::vector<Case> cases;
  ViewFiles no_k;
  no_k.with_K = false;
  cases.push_back({no_k, "view.yml: key 'K' missing"});
  ViewFiles no_t;
  no_t.with_T = false;
  cases.push_back({no_t, "key 'T_base_camera' missing"});
  ViewFiles bad_t;
  bad_t.T = "[ 2., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]";
  cases.push_back({bad_t, "key 'T_base_camera' has no rotation"});
  ViewFiles wrong_id;
  wrong_id.view_id = "other";
  cases.push_back({wrong_id, "key 'view_id' is 'other'"});
  ViewFiles small;
  small.color = cv::Mat(240, 320, CV_8UC3, cv::Scalar(1, 2, 3));
  cases.push_back({small, "size differs"});
  ViewFiles depth8;
  depth8.depth = cv::Mat(480, 640, CV_8UC1, cv::Scalar(60));
  cases.push_back({depth8, "depth.png: missing or not a 16-bit"});
  ViewFiles scale;
  scale.depth_scale = "-1";
  cases.push_back({scale, "key 'depth_scale' must be > 0"});
  for (const auto& c : cases) {
    fs::remove_all(fs::path(dir_) / "pregrasp");
    write(c.files);
    oc::GoalView view;
    const std::string error = load(&view);
    EXPECT_NE(error.find(c.expect), std::string::npos) << "got: " << error;
    EXPECT_NE(error.find(dir_), std::string::npos) << "no file named: " << error;
  }
  oc::GoalView view;
  EXPECT_NE(load(&view, "missing").find("missing/view.yml: cannot open"), std::string::npos);
}
