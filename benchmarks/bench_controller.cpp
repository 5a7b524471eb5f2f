// Controller benchmark: per-tick compute time of the core at 500 Hz (IMPEDANCE and IBVS with the
// full feature set), and IBVS image-processing latency (SIFT, ratio-test matching, RANSAC, 3-D
// memory) on 640x480 rendered frames. Run pinned to one core by benchmarks/bench_controller.sh.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "ibvs_scene.h"
#include "online_behavior_selection/controllers/controller_core.h"

namespace oc = obs_controllers;
using Clock = std::chrono::steady_clock;

namespace {

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

Eigen::VectorXd workingConfiguration() {
  Eigen::VectorXd q(7);
  q << 0.0, 0.6, 0.0, 1.9, 0.0, -0.9, 0.0;
  return q;
}

// Ticks paced at `rate` like the nodelet's timer thread; returns compute times in microseconds.
// before_tick runs untimed (what other threads do between ticks).
std::vector<double> timeTicks(oc::ControllerCore* core, oc::TickInputs in, Eigen::VectorXd* q,
                              int ticks, double rate,
                              const std::function<void(oc::TickInputs*)>& before_tick = {}) {
  std::vector<double> us;
  us.reserve(ticks);
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
  auto next = Clock::now();
  for (int k = 0; k < ticks; ++k) {
    in.now = in.joint_time = in.wrench_time = in.command_time = in.image_time = k / rate;
    if (before_tick) before_tick(&in);
    const auto t0 = Clock::now();
    const oc::TickOutput out = core->tick(in);
    const auto t1 = Clock::now();
    if (out.holding) {
      std::fprintf(stderr, "bench_controller: tick held: %s\n", out.hold_reason.c_str());
      std::exit(1);
    }
    *q += out.qdot / rate;  // the arm follows, so every tick sees a new state
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    next += period;
    std::this_thread::sleep_until(next);
  }
  return us;
}

}  // namespace

int main(int argc, char** argv) {
  const int ticks = argc > 1 ? std::atoi(argv[1]) : 5000;
  const int frames = argc > 2 ? std::atoi(argv[2]) : 100;
  if (ticks < 100 || frames < 10) {
    std::fprintf(stderr, "usage: bench_controller [ticks >= 100] [frames >= 10]\n");
    return 2;
  }
  std::string error;
  auto kin = oc::ArmKinematics::fromUrdfFile(OBS_URDF_PATH, oc::KinematicsFrames(), &error);
  if (!kin) {
    std::fprintf(stderr, "bench_controller: %s\n", error.c_str());
    return 1;
  }
  oc::CoreParams params;
  const Eigen::VectorXd q_goal = workingConfiguration();
  const Eigen::Isometry3d T_goal = kin->cameraPose(q_goal);
  const obs_test::TexturedPlane plane = obs_test::TexturedPlane::facing(T_goal, 0.6, 11);
  auto view = std::make_shared<oc::GoalView>();
  view->id = "goal";
  view->camera = obs_test::testCamera();
  view->T_base_camera = T_goal;
  plane.render(T_goal, view->camera, &view->color, &view->depth_m);
  oc::SiftExtractor sift(params.ibvs);
  oc::computeGoalFeatures(&sift, view.get());
  oc::FeatureTracker tracker({view}, params.ibvs);

  // IBVS image processing on frames from poses around the goal.
  std::vector<double> image_ms;
  std::shared_ptr<const oc::FeatureSnapshot> snapshot;
  int matched = 0;
  for (int f = 0; f < frames; ++f) {
    Eigen::VectorXd q = q_goal;
    q[0] += 0.05 * std::sin(0.3 * f);
    q[5] += 0.05 * std::cos(0.2 * f);
    const Eigen::Isometry3d T = kin->cameraPose(q);
    cv::Mat bgr, depth;
    plane.render(T, view->camera, &bgr, &depth);
    const auto t0 = Clock::now();
    snapshot = tracker.process(0, bgr, depth, view->camera, T, f / 30.0);
    const auto t1 = Clock::now();
    image_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    matched += snapshot->matched_now;
  }

  Eigen::VectorXd q = q_goal;
  q[0] += 0.05;
  Eigen::VectorXd qdot;
  oc::Vector6d wrench = oc::Vector6d::Zero();
  oc::CameraIntrinsics camera = obs_test::testCamera();

  oc::CommandSpec impedance;
  impedance.sequence = 1;
  impedance.type = oc::kImpedance;
  impedance.motion_direction = Eigen::Vector3d::UnitZ();
  impedance.speed = 0.02;
  impedance.wrench_servo_axes[0] = true;
  oc::ControllerCore core_imp(*kin, params, {view});
  oc::TickInputs in;
  in.q = &q;
  in.wrench = &wrench;
  in.command = &impedance;
  const std::vector<double> imp_us = timeTicks(&core_imp, in, &q, ticks, 500.0);

  oc::CommandSpec ibvs;
  ibvs.sequence = 2;
  ibvs.type = oc::kIbvs;
  ibvs.target_view = "goal";
  in.command = &ibvs;
  in.camera = &camera;
  in.have_image = true;
  in.features = snapshot.get();

  // Lockstep mode: the tick runs the vpServo law itself.
  oc::ControllerCore core_sync(*kin, params, {view});
  q = q_goal;
  q[0] += 0.05;
  const std::vector<double> ibvs_sync_us = timeTicks(&core_sync, in, &q, ticks, 500.0);

  // Timer mode (the nodelet's default): the servo-law thread computes the camera velocity beside
  // the tick; here it runs untimed before each tick, and its own cost is timed separately.
  oc::ControllerCore core_ibvs(*kin, params, {view});
  q = q_goal;
  q[0] += 0.05;
  in.ibvs_law_external = true;
  {
    oc::TickInputs first = in;  // activates the controller (holds: no law result yet)
    first.ibvs_law_external = false;
    core_ibvs.tick(first);
  }
  const auto activation = core_ibvs.ibvsActivation();
  if (!activation) {
    std::fprintf(stderr, "bench_controller: IBVS did not activate\n");
    return 1;
  }
  oc::IbvsController law_controller(params.ibvs);
  law_controller.activate(activation->command, activation->view_index, view);
  oc::IbvsLawResult law;
  std::vector<double> law_us;
  law_us.reserve(ticks);
  const std::vector<double> ibvs_us =
      timeTicks(&core_ibvs, in, &q, ticks, 500.0, [&](oc::TickInputs* tick_in) {
        oc::RobotState state;
        state.q = q;
        state.tool = kin->toolPose(q);
        state.camera = state.tool * kin->toolToCamera();
        const auto t0 = Clock::now();
        law = law_controller.law(state, snapshot.get(), tick_in->now);
        law_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
        law.activation_id = activation->id;
        tick_in->ibvs_law = &law;
      });

  std::printf("goal view: %zu SIFT features with depth; %.1f matched per frame\n",
              view->features.size(), double(matched) / frames);
  std::printf("tick IMPEDANCE (force servo) at 500 Hz, %d ticks: p50 %.1f us, p99 %.1f us\n", ticks,
              percentile(imp_us, 0.5), percentile(imp_us, 0.99));
  std::printf(
      "tick IBVS (%zu features, servo law on its own thread) at 500 Hz, %d ticks: p50 %.1f us, "
      "p99 %.1f us\n",
      snapshot->features.size(), ticks, percentile(ibvs_us, 0.5), percentile(ibvs_us, 0.99));
  std::printf("  servo law (vpServo) per evaluation on that thread: p50 %.1f us, p99 %.1f us\n",
              percentile(law_us, 0.5), percentile(law_us, 0.99));
  std::printf("tick IBVS with the law in the tick (lockstep mode): p50 %.1f us, p99 %.1f us\n",
              percentile(ibvs_sync_us, 0.5), percentile(ibvs_sync_us, 0.99));
  std::printf("IBVS image processing 640x480 (scale %.2f), %d frames: p50 %.1f ms, p95 %.1f ms\n",
              params.ibvs.image_scale, frames, percentile(image_ms, 0.5),
              percentile(image_ms, 0.95));
  const bool ok = percentile(imp_us, 0.99) <= 100.0 && percentile(ibvs_us, 0.99) <= 100.0 &&
                  percentile(image_ms, 0.95) <= 33.0;
  std::printf("targets (500 Hz tick p99 <= 100 us, image p95 <= 33 ms): %s\n",
              ok ? "met" : "MISSED");
  return ok ? 0 : 3;
}
