// IBVS: the servo law converges on a synthetic point scene (camera simulated kinematically through
// the arm), also from where the target is out of view (feature memory); SIFT matching of
// rendered images recovers the goal features' 3-D positions; closed loop on rendered images.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "ibvs_scene.h"
#include "test_helpers.h"

using namespace obs_test;

namespace {

oc::CommandSpec ibvsCommand(const std::string& view, double gain = 1.0) {
  oc::CommandSpec c;
  c.sequence = 1;
  c.controller = "ibvs";
  c.type = oc::kIbvs;
  c.target_view = view;
  c.servo_gain = gain;
  return c;
}

// Inputs an IBVS tick needs besides the feature snapshot.
struct IbvsInputs {
  Eigen::VectorXd q;
  oc::CommandSpec command;
  oc::CameraIntrinsics camera = testCamera();
  std::shared_ptr<const oc::FeatureSnapshot> features;
  oc::TickInputs at(double now) {
    oc::TickInputs in;
    in.now = now;
    in.q = &q;
    in.joint_time = now;
    in.command = &command;
    in.command_time = now;
    in.camera = &camera;
    in.have_image = true;
    in.image_time = now;
    in.features = features.get();
    return in;
  }
};

std::vector<Eigen::Vector3d> pointScene(const Eigen::Isometry3d& T_base_camera) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> depth(-0.08, 0.08);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j)
      points.push_back(T_base_camera *
                       Eigen::Vector3d(-0.16 + 0.08 * i, -0.12 + 0.08 * j, 0.5 + depth(rng)));
  return points;
}

bool anyInView(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& T_base_camera) {
  const oc::CameraIntrinsics c = testCamera();
  for (const auto& p : points) {
    const Eigen::Vector3d pc = T_base_camera.inverse() * p;
    const double u = c.fx * pc.x() / pc.z() + c.cx, v = c.fy * pc.y() / pc.z() + c.cy;
    if (pc.z() > 0 && u >= 0 && v >= 0 && u < c.width && v < c.height) return true;
  }
  return false;
}

struct ServoResult {
  double initial_px = 0, final_px = 0;
  double position_error = 0, rotation_error = 0;
  bool held = false;
};

// Kinematic closed loop: remembered points as the image thread would leave them.
ServoResult servoOnPoints(const Eigen::VectorXd& q_start, double seconds) {
  auto kin = loadKinematics();
  const Eigen::VectorXd q_goal = workingConfiguration();
  const Eigen::Isometry3d T_goal = kin->cameraPose(q_goal);
  const auto points = pointScene(T_goal);
  auto view = pointGoalView(points, T_goal);
  oc::CoreParams params;
  oc::ControllerCore core(*kin, params, {view});
  auto snapshot = std::make_shared<oc::FeatureSnapshot>();
  snapshot->view_index = 0;
  for (size_t i = 0; i < points.size(); ++i)
    snapshot->features.push_back({static_cast<int>(i), points[i], 0.0});
  IbvsInputs in;
  in.q = q_start;
  in.command = ibvsCommand("goal");
  in.features = snapshot;
  ServoResult r;
  const double dt = 0.002;
  for (int k = 0; k * dt < seconds; ++k) {
    const oc::TickOutput out = core.tick(in.at(k * dt));
    if (k == 0) r.initial_px = out.error_norm;
    r.held |= out.holding;
    r.final_px = out.error_norm;
    in.q += out.qdot * dt;
  }
  const Eigen::Isometry3d T_end = kin->cameraPose(in.q);
  r.position_error = (T_end.translation() - T_goal.translation()).norm();
  r.rotation_error = Eigen::AngleAxisd(T_end.linear().transpose() * T_goal.linear()).angle();
  return r;
}

}  // namespace

TEST(Ibvs, ConvergesOnASyntheticPointScene) {
  Eigen::VectorXd q = workingConfiguration();
  Eigen::VectorXd offset(7);
  offset << 0.10, -0.08, 0.06, 0.10, -0.12, 0.10, 0.15;
  const ServoResult r = servoOnPoints(q + offset, 12.0);
  EXPECT_FALSE(r.held);
  EXPECT_GT(r.initial_px, 30.0);
  EXPECT_LT(r.final_px, 0.5);
  EXPECT_LT(r.position_error, 2e-3);
  EXPECT_LT(r.rotation_error, 5e-3);
}

TEST(Ibvs, ServoesBackFromWhereTheTargetIsOutOfView) {
  auto kin = loadKinematics();
  Eigen::VectorXd q = workingConfiguration();
  q[0] += 0.6;  // swing the arm: the scene leaves the image entirely
  const Eigen::Isometry3d T_goal = kin->cameraPose(workingConfiguration());
  ASSERT_FALSE(anyInView(pointScene(T_goal), kin->cameraPose(q)));
  const ServoResult r = servoOnPoints(q, 20.0);
  EXPECT_FALSE(r.held);
  EXPECT_LT(r.final_px, 0.5);
  EXPECT_LT(r.position_error, 2e-3);
}

TEST(Ibvs, HoldsWithoutEnoughFeatures) {
  auto kin = loadKinematics();
  const Eigen::Isometry3d T_goal = kin->cameraPose(workingConfiguration());
  const auto points = pointScene(T_goal);
  oc::ControllerCore core(*kin, oc::CoreParams(), {pointGoalView(points, T_goal)});
  auto snapshot = std::make_shared<oc::FeatureSnapshot>();
  snapshot->view_index = 0;
  for (int i = 0; i < 3; ++i) snapshot->features.push_back({i, points[i], 0.0});
  IbvsInputs in;
  in.q = workingConfiguration();
  in.command = ibvsCommand("goal");
  EXPECT_NE(core.tick(in.at(0.0)).hold_reason.find("no features"), std::string::npos);
  in.features = snapshot;
  const oc::TickOutput out = core.tick(in.at(0.002));
  EXPECT_TRUE(out.holding);
  EXPECT_NE(out.hold_reason.find("3 usable features"), std::string::npos) << out.hold_reason;
  in.camera.width = 0;  // camera_info missing is modelled by a null pointer in the core
  oc::TickInputs no_info = in.at(0.004);
  no_info.camera = nullptr;
  EXPECT_NE(core.tick(no_info).hold_reason.find("camera_info"), std::string::npos);
}

class RenderedScene : public ::testing::Test {
 protected:
  void SetUp() override {
    kin_ = loadKinematics();
    q_goal_ = workingConfiguration();
    T_goal_ = kin_->cameraPose(q_goal_);
    plane_ = TexturedPlane::facing(T_goal_, 0.6, 11);
    view_ = std::make_shared<oc::GoalView>();
    view_->id = "goal";
    view_->camera = testCamera();
    view_->T_base_camera = T_goal_;
    plane_.render(T_goal_, view_->camera, &view_->color, &view_->depth_m);
    oc::SiftExtractor sift(params_.ibvs);
    oc::computeGoalFeatures(&sift, view_.get());
  }
  oc::CoreParams params_;
  std::unique_ptr<oc::ArmKinematics> kin_;
  Eigen::VectorXd q_goal_;
  Eigen::Isometry3d T_goal_;
  TexturedPlane plane_;
  std::shared_ptr<oc::GoalView> view_;
};

TEST_F(RenderedScene, GoalFeaturesLieOnThePlane) {
  ASSERT_GT(view_->features.size(), 100u);
  EXPECT_EQ(view_->descriptors.rows, static_cast<int>(view_->features.size()));
  const Eigen::Vector3d n = plane_.e1.cross(plane_.e2);
  for (const auto& f : view_->features) {
    const Eigen::Vector3d p = T_goal_ * f.p_camera;
    EXPECT_LT(std::abs((p - plane_.origin).dot(n)), 2e-3);
  }
}

TEST_F(RenderedScene, MatchingRecoversTheGoalFeaturesIn3dAndMemoryOutlivesTheView) {
  oc::FeatureTracker tracker({view_}, params_.ibvs);
  Eigen::VectorXd q = q_goal_;
  q[0] += 0.05;
  q[5] -= 0.08;
  const Eigen::Isometry3d T = kin_->cameraPose(q);
  cv::Mat bgr, depth;
  plane_.render(T, testCamera(), &bgr, &depth);
  auto snapshot = tracker.process(0, bgr, depth, testCamera(), T, 1.0);
  EXPECT_GE(snapshot->matched_now, 40);
  ASSERT_EQ(snapshot->features.size(), static_cast<size_t>(params_.ibvs.max_features));
  int correct = 0;
  for (const auto& f : snapshot->features) {
    // The same physical point, seen from the goal camera when the view was recorded.
    const Eigen::Vector3d truth = T_goal_ * view_->features[f.goal_index].p_camera;
    if ((f.p_base - truth).norm() < 0.01) ++correct;
  }
  EXPECT_GE(correct, static_cast<int>(snapshot->features.size()) - 1);

  // Looking away: nothing matches now, but the remembered points still drive the servo.
  Eigen::VectorXd q_away = q_goal_;
  q_away[0] += 0.6;  // the plane leaves the image completely
  cv::Mat away_bgr, away_depth;
  const Eigen::Isometry3d T_away = kin_->cameraPose(q_away);
  plane_.render(T_away, testCamera(), &away_bgr, &away_depth);
  ASSERT_EQ(cv::countNonZero(away_depth), 0);
  auto later = tracker.process(0, away_bgr, away_depth, testCamera(), T_away, 2.0);
  EXPECT_EQ(later->matched_now, 0);
  EXPECT_EQ(later->features.size(), snapshot->features.size());
  oc::ControllerCore core(*kin_, params_, {view_});
  IbvsInputs in;
  in.q = q_away;
  in.command = ibvsCommand("goal");
  in.features = later;
  const double dt = 0.002;
  double first_px = -1, last_px = -1;
  for (int k = 0; k < 3000; ++k) {  // 6 s on memory alone
    const oc::TickOutput out = core.tick(in.at(2.0 + k * dt));
    ASSERT_FALSE(out.holding) << out.hold_reason;
    if (k == 0) first_px = out.error_norm;
    last_px = out.error_norm;
    in.q += out.qdot * dt;
  }
  EXPECT_GT(first_px, 300.0);
  // Remembered positions carry the depth noise of one image (~1 cm), so the memory alone does not
  // reach sub-pixel accuracy; it must bring the target back into view, where matching takes over.
  EXPECT_LT(last_px, 0.05 * first_px);
  cv::Mat back_bgr, back_depth;
  plane_.render(kin_->cameraPose(in.q), testCamera(), &back_bgr, &back_depth);
  EXPECT_GT(cv::countNonZero(back_depth), back_depth.total() / 2);
}

// Consecutive frames match slightly different sets; the servoed subset must keep the features of
// the previous snapshot that the new frame observed again (a reshuffled subset steps the law).
TEST_F(RenderedScene, TheServoedSubsetIsKeptFromFrameToFrame) {
  oc::FeatureTracker tracker({view_}, params_.ibvs);
  Eigen::VectorXd q = q_goal_;
  q[0] += 0.03;
  const Eigen::Isometry3d T1 = kin_->cameraPose(q);
  q[0] += 0.004;  // the next frame, the camera moved a little
  const Eigen::Isometry3d T2 = kin_->cameraPose(q);
  cv::Mat bgr1, depth1, bgr2, depth2;
  plane_.render(T1, testCamera(), &bgr1, &depth1);
  plane_.render(T2, testCamera(), &bgr2, &depth2);
  auto first = tracker.process(0, bgr1, depth1, testCamera(), T1, 1.0);
  auto second = tracker.process(0, bgr2, depth2, testCamera(), T2, 1.033);
  ASSERT_EQ(first->features.size(), static_cast<size_t>(params_.ibvs.max_features));
  ASSERT_GT(second->matched_now, params_.ibvs.max_features);
  std::vector<int> again_in_order;  // first-snapshot features observed in the second frame
  for (const auto& f : first->features) {
    const bool again = std::any_of(
        second->features.begin(), second->features.end(), [&](const oc::RememberedFeature& g) {
          return g.goal_index == f.goal_index && g.observed_time == 1.033;
        });
    if (again) again_in_order.push_back(f.goal_index);
  }
  EXPECT_GT(again_in_order.size(), static_cast<size_t>(params_.ibvs.max_features / 2));
  // all of them kept, first and in their order (so the servo law can reuse its task)
  ASSERT_LE(again_in_order.size(), second->features.size());
  for (size_t k = 0; k < again_in_order.size(); ++k)
    EXPECT_EQ(second->features[k].goal_index, again_in_order[k]) << "position " << k;
}

// Remembered features farther than 1 cm from their true 3-D point, features of the object, and
// matches refused, after one image with the object moved (see the test below).
struct MovedObjectCounts {
  int matched = 0, wrong = 0, object = 0, rejected = 0;
};

TEST_F(RenderedScene, MatchesOfAnObjectThatMovedSinceTheGoalViewAreRejected) {
  auto run = [&](const std::string& outlier_check) {
    oc::IbvsParams params = params_.ibvs;
    params.outlier_check = outlier_check;
    params.max_features = 1000;  // the snapshot then lists every observed feature
    oc::FeatureTracker tracker({view_}, params);
    const double sideways = 0.04, distance = 0.6;
    const Eigen::Isometry3d T = T_goal_ * Eigen::Translation3d(sideways, 0.0, 0.0);
    const oc::CameraIntrinsics camera = testCamera();
    cv::Mat bgr, depth;
    plane_.render(T, camera, &bgr, &depth);
    // The object: goal-image region `object` (depth of the plane, like a ball on the floor).
    // The camera motion moves the plane by -35 px in the image; the object is shown 60 px to the
    // right of its goal place instead, and where it would have been the plane shows plain grey.
    const cv::Rect object(200, 160, 120, 120);
    const int rigid_shift = static_cast<int>(std::lround(-camera.fx * sideways / distance));
    const int moved_shift = 60;
    bgr(object + cv::Point(rigid_shift, 0)).setTo(cv::Scalar(128, 128, 128));
    view_->color(object).copyTo(bgr(object + cv::Point(moved_shift, 0)));
    auto snapshot = tracker.process(0, bgr, depth, camera, T, 1.0);
    MovedObjectCounts c;
    c.matched = snapshot->matched_now;
    c.rejected = snapshot->rejected_now;
    for (const auto& f : snapshot->features) {
      const Eigen::Vector2d& px = view_->features[f.goal_index].pixel;
      if (object.contains(cv::Point(static_cast<int>(px.x()), static_cast<int>(px.y()))))
        ++c.object;
      const Eigen::Vector3d truth = T_goal_ * view_->features[f.goal_index].p_camera;
      if ((f.p_base - truth).norm() > 0.01) ++c.wrong;
    }
    return c;
  };
  // An object that lies elsewhere than in the goal view (a ball the experimenter moved): its
  // features match the goal view's well, but no rigid camera motion explains where they are.
  // The camera moves sideways, so the object's shift runs along the epipolar lines.
  const MovedObjectCounts pnp = run("pnp");
  EXPECT_GE(pnp.matched, 40);
  EXPECT_EQ(pnp.wrong, 0);
  EXPECT_EQ(pnp.object, 0);
  EXPECT_GE(pnp.rejected, 5);  // the object's features did match, and were refused
  // The fundamental matrix cannot tell: the object's matches enter the memory, wrongly placed.
  const MovedObjectCounts fundamental = run("fundamental");
  EXPECT_GE(fundamental.matched, 40);
  EXPECT_GE(fundamental.wrong, 5);
  EXPECT_GE(fundamental.object, 5);
}

TEST_F(RenderedScene, ClosedLoopOnRenderedImagesConverges) {
  oc::FeatureTracker tracker({view_}, params_.ibvs);
  oc::ControllerCore core(*kin_, params_, {view_});
  IbvsInputs in;
  in.q = q_goal_;
  in.q[0] += 0.06;
  in.q[3] -= 0.08;
  in.q[6] += 0.1;
  in.command = ibvsCommand("goal", 1.0);
  const double dt = 0.002;
  const int ticks_per_frame = 33;  // ~15 fps
  double first_px = -1, last_px = -1;
  for (int k = 0; k * dt < 7.0; ++k) {
    if (k % ticks_per_frame == 0) {
      const Eigen::Isometry3d T = kin_->cameraPose(in.q);
      cv::Mat bgr, depth;
      plane_.render(T, testCamera(), &bgr, &depth);
      in.features = tracker.process(0, bgr, depth, testCamera(), T, k * dt);
    }
    const oc::TickOutput out = core.tick(in.at(k * dt));
    if (!out.holding && first_px < 0) first_px = out.error_norm;
    if (!out.holding) last_px = out.error_norm;
    in.q += out.qdot * dt;
  }
  EXPECT_GT(first_px, 20.0);
  EXPECT_LT(last_px, 1.5);
  EXPECT_LT((kin_->cameraPose(in.q).translation() - T_goal_.translation()).norm(), 5e-3);
}

TEST(Ibvs, ExternalServoLawIsUsedOnlyForItsOwnActivationAndWhileFresh) {
  auto kin = loadKinematics();
  const Eigen::Isometry3d T_goal = kin->cameraPose(workingConfiguration());
  const auto points = pointScene(T_goal);
  auto view = pointGoalView(points, T_goal);
  oc::CoreParams params;
  params.ibvs.twist_time_constant = 0.0;  // compared tick for tick with the law run in the tick
  params.safety.max_joint_acceleration = 0.0;
  oc::ControllerCore core(*kin, params, {view});
  auto snapshot = std::make_shared<oc::FeatureSnapshot>();
  snapshot->view_index = 0;
  for (size_t i = 0; i < points.size(); ++i)
    snapshot->features.push_back({static_cast<int>(i), points[i], 0.0});
  IbvsInputs in;
  in.q = workingConfiguration();
  in.q[0] += 0.05;
  in.command = ibvsCommand("goal");
  in.features = snapshot;
  oc::TickInputs ti = in.at(1.0);
  ti.ibvs_law_external = true;
  oc::TickOutput out = core.tick(ti);  // activates; no law result yet
  EXPECT_NE(out.hold_reason.find("servo law not computed yet"), std::string::npos);
  const auto activation = core.ibvsActivation();
  ASSERT_TRUE(activation);
  EXPECT_EQ(activation->view_index, 0);
  EXPECT_EQ(core.activeViewIndex(), 0);

  // What the servo-law thread computes, with its own controller instance.
  oc::IbvsController ibvs(params.ibvs);
  ibvs.activate(activation->command, activation->view_index, view);
  oc::RobotState state;
  state.q = in.q;
  state.tool = kin->toolPose(in.q);
  state.camera = kin->cameraPose(in.q);
  oc::IbvsLawResult law = ibvs.law(state, snapshot.get(), 1.0);
  law.activation_id = activation->id;
  ti.ibvs_law = &law;
  out = core.tick(ti);
  EXPECT_FALSE(out.holding) << out.hold_reason;
  // Same output as the law run inside the tick.
  oc::ControllerCore sync(*kin, params, {view});
  sync.tick(in.at(1.0));
  const oc::TickOutput reference = sync.tick(in.at(1.0));
  EXPECT_LT((out.qdot - reference.qdot).norm(), 1e-9);
  EXPECT_GT(out.qdot.norm(), 1e-3);

  ti.now = 1.0 + params.ibvs.law_timeout + 0.001;  // the law thread stalled
  ti.joint_time = ti.command_time = ti.image_time = ti.now;
  EXPECT_NE(core.tick(ti).hold_reason.find("servo law stale"), std::string::npos);

  // A new activation (switch away and back) never uses the old activation's result.
  oc::CommandSpec other = ibvsCommand("goal");
  other.sequence = 2;
  in.command = other;
  oc::TickInputs switched = in.at(1.0);
  switched.ibvs_law_external = true;
  switched.ibvs_law = &law;
  out = core.tick(switched);
  EXPECT_TRUE(out.holding);
  EXPECT_NE(out.hold_reason.find("servo law not computed yet"), std::string::npos);
  EXPECT_NE(core.ibvsActivation()->id, activation->id);
}

// Each camera frame hands the tick a new law result; a law that flips sign frame to frame (a
// changing feature subset) must not shake the arm, and a steady law must still be followed.
TEST(Ibvs, TheTwistLowPassDampsFrameToFrameFlipsAndFollowsASteadyLaw) {
  auto kin = loadKinematics();
  const Eigen::Isometry3d T_goal = kin->cameraPose(workingConfiguration());
  auto view = pointGoalView(pointScene(T_goal), T_goal);
  oc::CoreParams filtered_params;
  oc::CoreParams raw_params;
  raw_params.ibvs.twist_time_constant = 0.0;
  // the twist filter is measured on its own, without the joint acceleration ramp after it
  filtered_params.safety.max_joint_acceleration = 0.0;
  raw_params.safety.max_joint_acceleration = 0.0;
  oc::ControllerCore filtered(*kin, filtered_params, {view});
  oc::ControllerCore raw(*kin, raw_params, {view});
  IbvsInputs in;
  in.q = workingConfiguration();
  in.command = ibvsCommand("goal");
  oc::Vector6d v = oc::Vector6d::Zero();
  v << 0.02, 0.0, 0.0, 0.0, 0.15, 0.0;  // camera frame: lateral + pan, the ill-conditioned pair
  auto run = [&](oc::ControllerCore& core, bool flip, double seconds) {
    double peak = 0.0;
    Eigen::VectorXd last;
    for (int k = 0; k * 0.002 < seconds; ++k) {
      const double now = 1.0 + k * 0.002;
      oc::TickInputs ti = in.at(now);
      ti.ibvs_law_external = true;
      oc::IbvsLawResult law;
      law.time = now;
      law.activation_id = core.ibvsActivation() ? core.ibvsActivation()->id : 0;
      const int frame = static_cast<int>((now - 1.0) / 0.033);
      law.v_camera = (flip && frame % 2) ? oc::Vector6d(-v) : v;
      ti.ibvs_law = &law;
      const oc::TickOutput out = core.tick(ti);
      if (!out.holding) peak = std::max(peak, out.qdot.cwiseAbs().maxCoeff());
      last = out.qdot;
    }
    return std::make_pair(peak, last);
  };
  const double raw_peak = run(raw, true, 1.0).first;
  const double filtered_peak = run(filtered, true, 1.0).first;
  EXPECT_GT(raw_peak, 0.05);
  EXPECT_LT(filtered_peak, 0.3 * raw_peak) << "raw " << raw_peak;

  oc::CommandSpec steady = ibvsCommand("goal");
  steady.sequence = 2;  // a new activation starts from the previous tick's twist
  in.command = steady;
  const Eigen::VectorXd raw_steady = run(raw, false, 1.5).second;
  const Eigen::VectorXd filtered_steady = run(filtered, false, 1.5).second;
  EXPECT_LT((raw_steady - filtered_steady).norm(), 0.01 * raw_steady.norm());
}

// The IBVS's own joint ramp (ibvs/max_joint_acceleration): a law that reverses frame to frame
// reaches the joints at most that fast, while the controller switched to next (contact, here
// an impedance motion) takes over in one tick, unramped.
TEST(Ibvs, TheIbvsRampBoundsItsJointStepsButNotTheNextController) {
  auto kin = loadKinematics();
  const Eigen::Isometry3d T_goal = kin->cameraPose(workingConfiguration());
  auto view = pointGoalView(pointScene(T_goal), T_goal);
  oc::CoreParams params;
  params.safety.max_joint_acceleration = 0.0;  // off, as shipped
  params.ibvs.max_joint_acceleration = 3.0;
  params.ibvs.twist_time_constant = 0.0;  // the ramp alone
  oc::ControllerCore core(*kin, params, {view});
  IbvsInputs in;
  in.q = workingConfiguration();
  in.command = ibvsCommand("goal");
  oc::Vector6d v = oc::Vector6d::Zero();
  v << 0.02, 0.0, 0.0, 0.0, 0.15, 0.0;
  const double per_tick = 3.0 * 0.002 + 1e-12;
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(7);
  double now = 1.0;
  bool ramped = false;
  for (int k = 0; k < 500; ++k, now += 0.002) {
    oc::TickInputs ti = in.at(now);
    ti.ibvs_law_external = true;
    oc::IbvsLawResult law;
    law.time = now;
    law.activation_id = core.ibvsActivation() ? core.ibvsActivation()->id : 0;
    law.v_camera = (static_cast<int>((now - 1.0) / 0.033) % 2) ? oc::Vector6d(-v) : v;
    ti.ibvs_law = &law;
    const oc::TickOutput out = core.tick(ti);
    if (out.holding) continue;
    EXPECT_LE((out.qdot - previous).cwiseAbs().maxCoeff(), per_tick) << "tick " << k;
    ramped = ramped || out.saturation.acceleration;
    previous = out.qdot;
  }
  EXPECT_TRUE(ramped);
  ASSERT_GT(previous.norm(), 0.0);
  // The supervisor switches to a contact motion: its first tick is its own command.
  oc::Vector6d wrench = oc::Vector6d::Zero();
  in.command = impedanceCommand(7, Eigen::Vector3d::UnitZ(), 0.05);
  oc::TickInputs ti = in.at(now);
  ti.wrench = &wrench;
  ti.wrench_time = now;
  const oc::TickOutput out = core.tick(ti);
  ASSERT_FALSE(out.holding) << out.hold_reason;
  EXPECT_FALSE(out.saturation.acceleration);
  const Eigen::Vector3d z_tool = kin->toolPose(in.q).linear().col(2);
  EXPECT_NEAR((kin->toolJacobian(in.q) * out.qdot).head<3>().dot(z_tool), 0.05, 2e-3);
}

// A small planar patch seen from 1 m: lateral translation and pan move its image almost alike.
// Feature noise of a millimetre must not turn into a large velocity along that ambiguity, and a
// real lateral offset must still shrink the image error nearly as fast as the undamped law.
TEST(Ibvs, TheDampedLawDoesNotAmplifyTheTranslationPanAmbiguity) {
  auto kin = loadKinematics();
  const Eigen::VectorXd q = workingConfiguration();
  const Eigen::Isometry3d camera = kin->cameraPose(q);
  std::vector<Eigen::Vector3d> goal_points;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      goal_points.push_back(camera * Eigen::Vector3d(-0.06 + 0.04 * i, -0.06 + 0.04 * j, 1.0));
  auto view = pointGoalView(goal_points, camera);
  // Law result with the camera at `at` (the tool pose does not enter the camera velocity).
  auto lawFor = [&](double damping, const std::vector<Eigen::Vector3d>& seen,
                    const Eigen::Isometry3d& at) {
    oc::IbvsParams p;
    p.law_damping = damping;
    oc::IbvsController ibvs(p);
    ibvs.activate(ibvsCommand("goal"), 0, view);
    oc::FeatureSnapshot snap;
    snap.view_index = 0;
    for (size_t i = 0; i < seen.size(); ++i)
      snap.features.push_back({static_cast<int>(i), seen[i], 1.0});
    oc::RobotState state;
    state.q = q;
    state.tool = state.camera = at;
    const oc::IbvsLawResult r = ibvs.law(state, &snap, 1.0);
    EXPECT_TRUE(r.hold_reason.empty()) << r.hold_reason;
    return r;
  };
  std::mt19937 rng(3);
  std::normal_distribution<double> mm(0.0, 0.001);
  std::vector<Eigen::Vector3d> noisy = goal_points;
  for (auto& p : noisy) p += camera.linear() * Eigen::Vector3d(mm(rng), mm(rng), 0.0);
  const double undamped = lawFor(0.0, noisy, camera).v_camera.norm();
  const double damped = lawFor(0.1, noisy, camera).v_camera.norm();
  EXPECT_LT(damped, 0.3 * undamped) << "undamped " << undamped;

  std::vector<Eigen::Vector3d> shifted = goal_points;
  for (auto& p : shifted) p += camera.linear() * Eigen::Vector3d(0.03, 0.0, 0.0);
  auto errorAfterStep = [&](double damping) {
    const oc::Vector6d v = lawFor(damping, shifted, camera).v_camera;
    const double dt = 0.1;  // camera-frame velocity applied for dt
    Eigen::Isometry3d moved = camera;
    moved.translation() += camera.linear() * v.head<3>() * dt;
    if (v.tail<3>().norm() > 0)
      moved.linear() =
          camera.linear() *
          Eigen::AngleAxisd(v.tail<3>().norm() * dt, v.tail<3>().normalized()).matrix();
    return lawFor(damping, shifted, moved).pixel_rms;
  };
  const double before = lawFor(0.0, shifted, camera).pixel_rms;
  const double gain_undamped = before - errorAfterStep(0.0);
  const double gain_damped = before - errorAfterStep(0.1);
  EXPECT_GT(gain_undamped, 0.0);
  EXPECT_GT(gain_damped, 0.7 * gain_undamped) << "before " << before;
}

TEST(Ibvs, FeaturePixelsProjectMemoryAndScaleGoalsToTheStream) {
  Eigen::Isometry3d T_goal = Eigen::Isometry3d::Identity();
  const auto points = pointScene(T_goal);
  const auto view = pointGoalView(points, T_goal);
  oc::FeatureSnapshot snap;
  snap.image_time = 2.0;
  for (int i = 0; i < 3; ++i) {
    oc::RememberedFeature f;
    f.goal_index = i;
    f.p_base = points[i];
    f.observed_time = i == 0 ? 2.0 : 1.5;  // the first matched now, the others from memory
    snap.features.push_back(f);
  }
  oc::RememberedFeature behind;  // behind the camera: not drawn
  behind.goal_index = 3;
  behind.p_base = Eigen::Vector3d(0, 0, -1);
  snap.features.push_back(behind);
  oc::RememberedFeature no_goal;  // goal index out of range: not drawn
  no_goal.goal_index = 999;
  no_goal.p_base = points[0];
  snap.features.push_back(no_goal);

  // Same pose as the goal: current == goal. Half-resolution stream: both scale by 0.5.
  oc::CameraIntrinsics half = testCamera();
  half.fx *= 0.5;
  half.fy *= 0.5;
  half.cx = 159.75;
  half.cy = 119.75;
  half.width = 320;
  half.height = 240;
  const auto pixels = oc::featurePixels(snap, *view, half, T_goal, 0.05);
  ASSERT_EQ(pixels.size(), 3u);
  EXPECT_TRUE(pixels[0].observed_now);
  EXPECT_FALSE(pixels[1].observed_now);
  for (size_t i = 0; i < pixels.size(); ++i) {
    EXPECT_NEAR(pixels[i].goal.x(), 0.5 * view->features[i].pixel.x(), 1e-9);
    EXPECT_NEAR(pixels[i].current.x(), pixels[i].goal.x(), 0.3);
    EXPECT_NEAR(pixels[i].current.y(), pixels[i].goal.y(), 0.3);
  }
  // Camera moved 5 cm along its x: features shift left by about fx * 0.05 / z.
  Eigen::Isometry3d moved = T_goal;
  moved.translation().x() += 0.05;
  const auto shifted = oc::featurePixels(snap, *view, testCamera(), moved, 0.05);
  ASSERT_EQ(shifted.size(), 3u);
  const double z = points[0].z();
  EXPECT_NEAR(shifted[0].current.x() - shifted[0].goal.x(), -525.0 * 0.05 / z, 1e-6);
}
