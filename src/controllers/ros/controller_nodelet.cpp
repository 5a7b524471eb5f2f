// Thin ROS 1 wrapper of the controller core: reads and validates the parameters, owns the
// topics (every subscription and publisher is made here; the parts get theirs handed in) and
// converts the input messages. The parts, each in its own file: the tick and what it publishes
// (tick_runner.h), the lockstep protocol (lockstep_client.h), the camera inputs
// (image_input.h), the IBVS image and servo-law threads (ibvs_workers.h), /diagnostics
// (controller_diagnostics.h), the live parameters (live_params_server.h).
//
// Threads: the tick thread (timer mode; in lockstep the joint-state callback ticks), the image
// and servo-law threads of IbvsWorkers, and ROS callback threads (inputs, wall timers, the
// reconfigure server). Callbacks only store immutable snapshots (LatestSlot, an atomic pointer
// swap) that the tick loads: nothing blocks the 500 Hz path and no lock is held across a tick
// other than TickRunner's own, which serialises ticks.
#include <chrono>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/names.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/Header.h>
#include <pluginlib/class_list_macros.hpp>

#include "controller_diagnostics.h"
#include "controller_messages.h"
#include "ibvs_workers.h"
#include "image_input.h"
#include "input_slots.h"
#include "live_params_server.h"
#include "lockstep_client.h"
#include "online_behavior_selection/BallDetections.h"
#include "online_behavior_selection/ControllerCommand.h"
#include "online_behavior_selection/ControllerState.h"
#include "online_behavior_selection/IbvsFeatures.h"
#include "online_behavior_selection/controllers/controller_core.h"
#include "tick_runner.h"

namespace online_behavior_selection {

namespace oc = obs_controllers;

struct NodeConfig {
  oc::CoreParams core;
  oc::KinematicsFrames frames;
  double rate = 500.0;
  double state_rate = 50.0;
  bool lockstep = false;
  std::string backend = "wam_driver";  // wam_driver | ros_control
  std::string views_dir;
  std::string robot_description = "robot_description";
  std::string wrench_frame = "wam/tool";
  double image_pair_tolerance = 0.02;  // s between colour and depth stamps
  double diagnostics_period = 1.0;     // wall s between /diagnostics messages (0 = none)
  // Lockstep: the node whose ball detections steer this controller ('' = none). A colour frame
  // is then acked only once the detections of it have arrived here (doc/interfaces.md, Frames).
  std::string lockstep_detections_from;
  double detection_wait_timeout = 0.25;  // wall s; then the frame is acked anyway (counted)
};

// Why a parameter is unusable: one line naming it and its value.
struct ParamError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ParamReader {
 public:
  explicit ParamReader(const ros::NodeHandle& nh) : nh_(nh) {}
  template <typename T>
  void get(const std::string& key, T* value) const {
    if (!nh_.hasParam(key)) return;  // keep the documented default
    if (!nh_.getParam(key, *value))
      throw ParamError("parameter " + nh_.resolveName(key) + " = " + raw(key) + ": wrong type");
  }
  template <int N>
  void getVector(const std::string& key, Eigen::Matrix<double, N, 1>* value) const {
    std::vector<double> v;
    if (!nh_.hasParam(key)) return;
    if (!nh_.getParam(key, v) || v.size() != static_cast<size_t>(N))
      throw ParamError("parameter " + nh_.resolveName(key) + " = " + raw(key) +
                       ": must be a list of " + std::to_string(N) + " numbers");
    for (int i = 0; i < N; ++i) (*value)[i] = v[i];
  }

 private:
  std::string raw(const std::string& key) const {
    XmlRpc::XmlRpcValue value;
    nh_.getParam(key, value);
    std::ostringstream text;
    value.write(text);
    return text.str();
  }

  ros::NodeHandle nh_;
};

NodeConfig readConfig(const ros::NodeHandle& pnh) {
  NodeConfig c;
  const ParamReader p(pnh);
  p.get("rate", &c.rate);
  p.get("state_rate", &c.state_rate);
  p.get("lockstep", &c.lockstep);
  p.get("backend", &c.backend);
  p.get("views_dir", &c.views_dir);
  p.get("robot_description_param", &c.robot_description);
  p.get("wrench_frame", &c.wrench_frame);
  p.get("image_pair_tolerance", &c.image_pair_tolerance);
  p.get("diagnostics_period", &c.diagnostics_period);
  p.get("lockstep_detections_from", &c.lockstep_detections_from);
  p.get("detection_wait_timeout", &c.detection_wait_timeout);
  p.get("base_frame", &c.frames.base);
  p.get("tool_frame", &c.frames.tool);
  p.get("camera_frame", &c.frames.camera);
  oc::CoreParams& k = c.core;
  p.get("joint_state_timeout", &k.joint_state_timeout);
  p.get("wrench_timeout", &k.wrench_timeout);
  p.get("image_timeout", &k.image_timeout);
  p.get("command_timeout", &k.command_timeout);
  p.get("max_joint_velocity", &k.safety.max_joint_velocity);
  p.get("max_linear_speed", &k.safety.max_linear_speed);
  p.get("max_angular_speed", &k.safety.max_angular_speed);
  p.get("joint_limit_margin", &k.safety.joint_limit_margin);
  p.get("joint_limit_recovery_gain", &k.safety.joint_limit_recovery_gain);
  p.get("dls_damping", &k.safety.dls_damping);
  p.get("dls_singular_region", &k.safety.dls_singular_region);
  p.get("dls_damping_max", &k.safety.dls_damping_max);
  p.get("limit_avoidance_band", &k.safety.limit_avoidance_band);
  p.get("limit_avoidance_gain", &k.safety.limit_avoidance_gain);
  p.get("resolve_clamped_joints", &k.safety.resolve_clamped_joints);
  p.get("max_contact_force", &k.safety.max_contact_force);
  p.get("force_backoff_speed", &k.safety.force_backoff_speed);
  p.get("max_joint_acceleration", &k.safety.max_joint_acceleration);
  p.getVector("workspace/min", &k.safety.workspace_min);
  p.getVector("workspace/max", &k.safety.workspace_max);
  p.get("workspace_band", &k.safety.workspace_band);
  p.get("workspace_recovery_gain", &k.safety.workspace_recovery_gain);
  p.getVector("impedance/default_stiffness", &k.impedance.default_stiffness);
  p.get("impedance/linear_damping", &k.impedance.linear_damping);
  p.get("impedance/angular_damping", &k.impedance.angular_damping);
  p.get("impedance/force_gain", &k.impedance.force_gain);
  p.get("impedance/torque_gain", &k.impedance.torque_gain);
  p.get("impedance/force_deadband", &k.impedance.force_deadband);
  p.get("impedance/torque_deadband", &k.impedance.torque_deadband);
  p.get("impedance/center_reach", &k.impedance.center_reach);
  p.get("impedance/center_window", &k.impedance.center_window);
  p.get("impedance/contact_center_gain", &k.impedance.contact_center_gain);
  p.get("impedance/contact_center_min_force", &k.impedance.contact_center_min_force);
  p.get("impedance/contact_center_deadband", &k.impedance.contact_center_deadband);
  p.get("impedance/contact_center_max_speed", &k.impedance.contact_center_max_speed);
  p.get("impedance/contact_center_max_lead", &k.impedance.contact_center_max_lead);
  p.get("ball_servo/xy_gain", &k.ball.xy_gain);
  p.get("ball_servo/orientation_gain", &k.ball.orientation_gain);
  p.get("ball_servo/max_xy_speed", &k.ball.max_xy_speed);
  p.get("ball_servo/force_guard", &k.ball.force_guard);
  p.get("ball_servo/detection_timeout", &k.ball.detection_timeout);
  p.get("ball_servo/descend_within", &k.ball.descend_within);
  p.get("ball_servo/approach_height", &k.ball.approach_height);
  p.get("ball_servo/approach_band", &k.ball.approach_band);
  p.get("ball_servo/search_height", &k.ball.search_height);
  p.get("ball_servo/search_forward", &k.ball.search_forward);
  p.get("ball_servo/search_sweep", &k.ball.search_sweep);
  p.get("ball_servo/search_step", &k.ball.search_step);
  p.get("ball_servo/seen_memory", &k.ball.seen_memory);
  p.get("ball_servo/looked_for", &k.ball.looked_for);
  p.get("ball_servo/seen_max_tilt", &k.ball.seen_max_tilt);
  p.get("ball_servo/foremost_along_offset", &k.ball.foremost_along_offset);
  p.get("ball_servo/hold_heading", &k.ball.hold_heading);
  p.get("ball_servo/target_memory", &k.ball.target_memory);
  p.get("ball_servo/same_ball", &k.ball.same_ball);
  p.get("ball_servo/blocked_after", &k.ball.blocked_after);
  p.get("ball_servo/blocked_memory", &k.ball.blocked_memory);
  p.get("ball_servo/ball_radius", &k.ball.ball_radius);
  p.get("ibvs/default_gain", &k.ibvs.default_gain);
  p.get("ibvs/ratio_test", &k.ibvs.ratio_test);
  p.get("ibvs/outlier_check", &k.ibvs.outlier_check);
  p.get("ibvs/inlier_reprojection_px", &k.ibvs.inlier_reprojection_px);
  p.get("ibvs/image_scale", &k.ibvs.image_scale);
  p.get("ibvs/sift_features", &k.ibvs.sift_features);
  p.get("ibvs/max_features", &k.ibvs.max_features);
  p.get("ibvs/min_features", &k.ibvs.min_features);
  p.get("ibvs/memory_max_age", &k.ibvs.memory_max_age);
  p.get("ibvs/min_depth", &k.ibvs.min_depth);
  p.get("ibvs/law_timeout", &k.ibvs.law_timeout);
  p.get("ibvs/twist_time_constant", &k.ibvs.twist_time_constant);
  p.get("ibvs/law_damping", &k.ibvs.law_damping);
  p.get("ibvs/max_joint_acceleration", &k.ibvs.max_joint_acceleration);
  p.get("reference_tracking/position_gain", &k.tracking.position_gain);
  p.get("reference_tracking/integral_gain", &k.tracking.integral_gain);
  p.get("reference_tracking/max_error", &k.tracking.max_error);
  p.get("reference_tracking/max_integral", &k.tracking.max_integral);
  p.get("reference_tracking/leak", &k.tracking.leak);
  p.get("reference_tracking/feedforward", &k.tracking.feedforward);

  auto bad = [&pnh](const std::string& key, const std::string& value, const std::string& why) {
    return ParamError("parameter " + pnh.resolveName(key) + " = " + value + ": " + why);
  };
  if (!(c.rate > 0.0 && c.rate <= 2000.0))
    throw bad("rate", std::to_string(c.rate), "must be in (0, 2000] Hz");
  if (!(c.state_rate > 0.0 && c.state_rate <= c.rate))
    throw bad("state_rate", std::to_string(c.state_rate), "must be in (0, rate]");
  if (c.backend != "wam_driver" && c.backend != "ros_control")
    throw bad("backend", c.backend, "must be wam_driver or ros_control");
  if (!(c.image_pair_tolerance > 0.0))
    throw bad("image_pair_tolerance", std::to_string(c.image_pair_tolerance), "must be > 0");
  if (!(c.diagnostics_period >= 0.0 && c.diagnostics_period <= 60.0))
    throw bad("diagnostics_period", std::to_string(c.diagnostics_period), "must be in [0, 60] s");
  if (!(c.detection_wait_timeout > 0.0 && c.detection_wait_timeout <= 10.0))
    throw bad("detection_wait_timeout", std::to_string(c.detection_wait_timeout),
              "must be in (0, 10] s");
  // Compared with the frame_id of the detector's acks, which is its resolved node name: a
  // relative or malformed name would never match, and every frame would wait out the timeout.
  std::string name_error;
  if (!c.lockstep_detections_from.empty() &&
      (c.lockstep_detections_from.front() != '/' ||
       !ros::names::validate(c.lockstep_detections_from, name_error)))
    throw bad("lockstep_detections_from", c.lockstep_detections_from,
              "must be the detector's global node name (e.g. /ball_detector) or empty");
  const std::string core_error = oc::validateParams(c.core);
  if (!core_error.empty()) throw ParamError("parameter " + pnh.getNamespace() + "/" + core_error);
  return c;
}

class ControllerNodelet : public nodelet::Nodelet {
 public:
  ~ControllerNodelet() override { stop(); }

 private:
  void onInit() override;
  void stop();
  double clockNow() const;
  void loadViews();
  void tickLoop();
  // Lockstep: this colour frame is done with (features published, or nothing to do).
  void frameDone(const ros::Time& stamp) {
    if (lockstep_) lockstep_->frameDone(stamp);
  }
  void announceFrameReady(const ros::WallTimerEvent&);
  void publishDiagnostics(const ros::WallTimerEvent&);

  void onJointState(const sensor_msgs::JointState::ConstPtr& msg);
  void onWrench(const geometry_msgs::WrenchStamped::ConstPtr& msg);
  void onCommand(const ControllerCommand::ConstPtr& msg);
  void onBalls(const BallDetections::ConstPtr& msg);
  void onFrameAck(const std_msgs::Header::ConstPtr& msg) { lockstep_->onFrameAck(*msg); }

  NodeConfig config_;
  std::unique_ptr<oc::ControllerCore> core_;
  std::vector<std::string> joint_names_;
  std::vector<std::shared_ptr<const oc::GoalView>> views_;

  TickSources sources_;  // callbacks -> tick

  // /diagnostics: messages received per input (the images' in ImageInput).
  struct InputCounts {
    std::atomic<uint64_t> joint_states{0}, wrench{0}, command{0}, balls{0};
  } received_;
  std::unique_ptr<ControllerDiagnostics> diagnostics_;  // before the parts that count into it
  std::unique_ptr<LockstepClient> lockstep_;            // lockstep only
  std::unique_ptr<ImageInput> images_;
  std::unique_ptr<IbvsWorkers> ibvs_;

  std::unique_ptr<TickRunner> tick_;

  std::atomic<bool> running_{false};
  std::thread tick_thread_;
  std::chrono::steady_clock::time_point clock_zero_ = std::chrono::steady_clock::now();

  ros::Subscriber joint_sub_, wrench_sub_, command_sub_, balls_sub_, info_sub_, color_sub_,
      depth_sub_, frame_ack_sub_;
  ros::WallTimer ready_timer_, diag_timer_, detection_wait_timer_;

  // Last member: destroyed first, so no reconfigure callback runs on a half-destroyed nodelet.
  std::unique_ptr<LiveParamsServer> live_params_;
};

void ControllerNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  try {
    config_ = readConfig(pnh);
  } catch (const ParamError& e) {
    NODELET_FATAL("%s", e.what());
    throw;
  }
  std::string urdf;
  if (!nh.getParam(config_.robot_description, urdf)) {
    const std::string msg = "parameter " + nh.resolveName(config_.robot_description) +
                            " (robot URDF) is not set or not a string";
    NODELET_FATAL("%s", msg.c_str());
    throw ParamError(msg);
  }
  std::string error;
  auto kinematics = oc::ArmKinematics::fromUrdfString(urdf, config_.frames, &error);
  if (!kinematics) {
    const std::string msg = "parameter " + nh.resolveName(config_.robot_description) + ": " + error;
    NODELET_FATAL("%s", msg.c_str());
    throw ParamError(msg);
  }
  joint_names_ = kinematics->jointNames();
  if (const std::string bad = oc::validateTracking(config_.core.tracking, kinematics->dof());
      !bad.empty()) {
    const std::string msg = "parameter " + pnh.getNamespace() + "/" + bad;
    NODELET_FATAL("%s", msg.c_str());
    throw ParamError(msg);
  }
  loadViews();
  // The core (tick) and the tracker (image thread) share the same immutable views.
  core_ = std::make_unique<oc::ControllerCore>(*kinematics, config_.core, views_);
  // Before any callback or thread that reads it.
  live_params_ = std::make_unique<LiveParamsServer>(pnh, config_.core, getName());

  const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
  TickRunner::Publishers pubs;
  if (config_.backend == "wam_driver") {
    pubs.velocity = nh.advertise<DriverJointVel>("jnt_vel_cmd", 10);
  } else {
    pubs.velocity = nh.advertise<std_msgs::Float64MultiArray>("velocity_controller/command", 10);
  }
  pubs.hand = nh.advertise<std_msgs::Float64>("hand_inflation", 5, true);
  pubs.state = pnh.advertise<ControllerState>("state", 5);
  ros::Publisher diag_pub;  // rejections are counted (and warned) even without reports
  if (config_.diagnostics_period > 0.0)
    diag_pub = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 5);
  diagnostics_ = std::make_unique<ControllerDiagnostics>(getName(), diag_pub, clockNow());
  if (config_.lockstep) {
    lockstep_ = std::make_unique<LockstepClient>(
        getName(), config_.lockstep_detections_from, config_.detection_wait_timeout,
        nh.advertise<std_msgs::Header>("lockstep_ack", 10),
        nh.advertise<std_msgs::Header>("lockstep_frame_ack", 10));
    if (lockstep_->waitsForDetections())
      frame_ack_sub_ = nh.subscribe("lockstep_frame_ack", 20, &ControllerNodelet::onFrameAck, this,
                                    ros::TransportHints().tcpNoDelay());
  }
  images_ = std::make_unique<ImageInput>(
      config_.image_pair_tolerance, config_.lockstep, [this] { return clockNow(); },
      [this](const ros::Time& stamp) { frameDone(stamp); },
      [this](const char* input, const std::string& why) {
        ControllerDiagnostics& d = *diagnostics_;
        d.reject(input, std::string(input) == "camera_info" ? &d.bad_camera_infos : &d.bad_images,
                 why);
      });
  IbvsWorkers::Options ibvs;
  ibvs.lockstep = config_.lockstep;
  ibvs.rate = config_.rate;
  ibvs.clock = [this] { return clockNow(); };
  ibvs.images = images_.get();
  ibvs.frame_done = [this](const ros::Time& stamp) { frameDone(stamp); };
  ibvs.joints = &sources_.joints;
  ibvs.live_params = [this] { return live_params_->latest(); };
  ibvs.features_pub = pnh.advertise<IbvsFeatures>("ibvs_features", 2);
  ibvs.frame_time = &diagnostics_->frame_time;
  ibvs_ = std::make_unique<IbvsWorkers>(*kinematics, views_, config_.core, std::move(ibvs));
  const int state_every =
      std::max(1, static_cast<int>(std::lround(config_.rate / config_.state_rate)));
  tick_ = std::make_unique<TickRunner>(
      TickRunner::Parts{core_.get(), &sources_, images_.get(), ibvs_.get(), live_params_.get(),
                        lockstep_.get(), diagnostics_.get()},
      std::move(pubs), config_.backend == "wam_driver", state_every, getName());
  // The timers once every part they use exists. Wall timers: sim time stands still until the
  // simulator has heard from every node, and a stopped sim clock still gets its reports.
  if (lockstep_) {
    ready_timer_ =
        nh.createWallTimer(ros::WallDuration(0.2), &ControllerNodelet::announceFrameReady, this);
    if (lockstep_->waitsForDetections())
      detection_wait_timer_ = nh.createWallTimer(
          ros::WallDuration(0.05),
          [this](const ros::WallTimerEvent&) { lockstep_->checkDetectionWait(); });
  }
  if (config_.diagnostics_period > 0.0)
    diag_timer_ = nh.createWallTimer(ros::WallDuration(config_.diagnostics_period),
                                     &ControllerNodelet::publishDiagnostics, this);

  ImageInput* images = images_.get();
  joint_sub_ = nh.subscribe("joint_states", 5, &ControllerNodelet::onJointState, this, fast);
  wrench_sub_ = nh.subscribe("wrench", 10, &ControllerNodelet::onWrench, this, fast);
  command_sub_ = nh.subscribe("command", 5, &ControllerNodelet::onCommand, this, fast);
  balls_sub_ = nh.subscribe("balls", 2, &ControllerNodelet::onBalls, this, fast);
  info_sub_ = nh.subscribe("camera_info", 2, &ImageInput::onCameraInfo, images);
  color_sub_ = nh.subscribe("color_image", 2, &ImageInput::onColor, images);
  depth_sub_ = nh.subscribe("depth_image", 2, &ImageInput::onDepth, images);

  running_ = true;
  // The driver ignores the first message of a mode and holds after 0.3 s without one: stream
  // zeros from the start so that the first real command is never the ignored one.
  tick_->publishVelocities(Eigen::VectorXd::Zero(joint_names_.size()));
  ibvs_->start();
  if (!config_.lockstep) tick_thread_ = std::thread(&ControllerNodelet::tickLoop, this);
  NODELET_INFO("controller: %zu joints, %zu goal views, %s at %.0f Hz, backend %s",
               joint_names_.size(), views_.size(),
               config_.lockstep ? "lockstep (one tick per joint state)" : "timer", config_.rate,
               config_.backend.c_str());
}

void ControllerNodelet::stop() {
  // No reconfigure callback from here on; the parameters it holds stay for the threads below.
  if (live_params_) live_params_->shutdown();
  running_ = false;
  ready_timer_.stop();
  diag_timer_.stop();
  detection_wait_timer_.stop();
  if (tick_thread_.joinable()) tick_thread_.join();
  if (ibvs_) ibvs_->stop();
}

double ControllerNodelet::clockNow() const {
  // Lockstep runs on sim time; otherwise a monotonic clock, immune to wall-clock jumps.
  if (config_.lockstep) return ros::Time::now().toSec();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_zero_).count();
}

void ControllerNodelet::loadViews() {
  if (config_.views_dir.empty()) return;
  const std::vector<std::string> ids = oc::listGoalViews(config_.views_dir);
  if (ids.empty())
    NODELET_WARN("controller: ~views_dir %s holds no views (IBVS commands will hold)",
                 config_.views_dir.c_str());
  oc::SiftExtractor sift(config_.core.ibvs);
  for (const auto& id : ids) {
    auto view = std::make_shared<oc::GoalView>();
    std::string error;
    if (!oc::loadGoalView(config_.views_dir, id, view.get(), &error)) {
      NODELET_FATAL("controller: goal view: %s", error.c_str());
      throw ParamError(error);
    }
    oc::computeGoalFeatures(&sift, view.get());
    NODELET_INFO("controller: goal view '%s': %zu SIFT features with depth", id.c_str(),
                 view->features.size());
    views_.push_back(view);
  }
}

void ControllerNodelet::tickLoop() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(1.0 / config_.rate));
  auto next = clock::now();
  while (running_ && ros::ok()) {
    tick_->run(clockNow());
    next += period;
    const auto now = clock::now();
    if (now > next + 10 * period) next = now;  // fell far behind (suspend): do not burst
    std::this_thread::sleep_until(next);
  }
}

void ControllerNodelet::onJointState(const sensor_msgs::JointState::ConstPtr& msg) {
  Eigen::VectorXd q;
  const std::string why = oc::jointStateToChainOrder(msg->name, msg->position, joint_names_, &q);
  ++received_.joint_states;
  // Lockstep: the sample's own stamp is "now" (the /clock message may still be on its way).
  const double now = config_.lockstep ? msg->header.stamp.toSec() : clockNow();
  if (!why.empty()) {
    diagnostics_->reject("joint_states", &diagnostics_->bad_joint_states, why);
  } else {
    sources_.joints.put(
        std::make_shared<const Stamped<Eigen::VectorXd>>(Stamped<Eigen::VectorXd>{q, now}));
    images_->addJointState(msg->header.stamp, q);
  }
  if (config_.lockstep) {
    // A rejected sample is processed too (the tick holds once the last good one is stale): the
    // simulator must not wait for an ack that never comes.
    tick_->run(now, msg->header.stamp);
    lockstep_->ackTick(msg->header.stamp);
  }
}

void ControllerNodelet::onWrench(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
  ++received_.wrench;
  if (msg->header.frame_id != config_.wrench_frame) {
    diagnostics_->reject(
        "wrench", &diagnostics_->bad_wrenches,
        "frame_id '" + msg->header.frame_id + "', expected '" + config_.wrench_frame + "'");
    return;
  }
  const auto& f = msg->wrench.force;
  const auto& t = msg->wrench.torque;
  oc::Vector6d w;
  w << f.x, f.y, f.z, t.x, t.y, t.z;
  if (!w.allFinite()) {
    diagnostics_->reject("wrench", &diagnostics_->bad_wrenches, "NaN/inf component");
    return;
  }
  const bool by_stamp = config_.lockstep && !msg->header.stamp.isZero();
  auto stamped = std::make_shared<const Stamped<oc::Vector6d>>(Stamped<oc::Vector6d>{
      w, by_stamp ? msg->header.stamp.toSec() : clockNow(), msg->header.stamp});
  sources_.wrench.put(stamped);
  if (config_.lockstep) sources_.wrench_history.put(stamped);
}

void ControllerNodelet::onCommand(const ControllerCommand::ConstPtr& msg) {
  ++received_.command;
  const oc::CommandSpec c = toCommandSpec(*msg);
  // Validity is judged by the core (a bad command selects HOLD with the reason in ~state).
  const bool by_stamp = config_.lockstep && !msg->header.stamp.isZero();
  auto stamped = std::make_shared<const Stamped<oc::CommandSpec>>(Stamped<oc::CommandSpec>{
      c, by_stamp ? msg->header.stamp.toSec() : clockNow(), msg->header.stamp});
  sources_.command.put(stamped);
  if (config_.lockstep) sources_.command_history.put(stamped);
}

void ControllerNodelet::onBalls(const BallDetections::ConstPtr& msg) {
  ++received_.balls;
  // lockstep: the image's stamp, not ros::Time::now() (the /clock message may lag)
  sources_.balls.put(std::make_shared<const oc::BallDetectionSet>(
      toBallDetectionSet(*msg, config_.lockstep ? msg->header.stamp.toSec() : clockNow())));
  // after the put: a frame ack released here must find the set there
  if (lockstep_) lockstep_->detectionsReceived();
}

void ControllerNodelet::announceFrameReady(const ros::WallTimerEvent&) {
  // Until the first frame: tell the simulator (stamp 0) once this node would not miss one.
  const bool images_connected =
      color_sub_.getNumPublishers() > 0 && depth_sub_.getNumPublishers() > 0 && images_->camera();
  if (!lockstep_->announceReady(images_connected, balls_sub_.getNumPublishers() > 0))
    ready_timer_.stop();
}

void ControllerNodelet::publishDiagnostics(const ros::WallTimerEvent&) {
  // On a wall timer, so a crawling or stopped sim clock still gets its report; rates are per
  // second of the controller clock (sim time in lockstep).
  DiagnosticsSnapshot s;
  s.now = clockNow();
  s.received = {received_.joint_states.load(), received_.wrench.load(),  received_.command.load(),
                images_->colorReceived(),      images_->depthReceived(), received_.balls.load()};
  // Stale: older than the timeout the core applies (whether or not the running controller
  // needs that input right now).
  const oc::CoreParams& k = config_.core;
  const auto joints = sources_.joints.get();
  const auto wrench = sources_.wrench.get();
  const auto command = sources_.command.get();
  const auto image_time = images_->imageTime();
  if (!joints || s.now - joints->time > k.joint_state_timeout) s.stale.emplace_back("joint_states");
  if (!wrench || s.now - wrench->time > k.wrench_timeout) s.stale.emplace_back("wrench");
  if (!command || (k.command_timeout > 0 && s.now - command->time > k.command_timeout))
    s.stale.emplace_back("command");
  if (!image_time || s.now - *image_time > k.image_timeout) s.stale.emplace_back("image");
  s.waits_for_detections = lockstep_ && lockstep_->waitsForDetections();
  if (lockstep_) s.detection_wait_timeouts = lockstep_->detectionWaitTimeouts();
  s.active_controller = tick_->lastController();
  const LiveParamsServer::Report r = live_params_->report();
  s.last_reconfigure = r.last;
  s.reconfigures_accepted = r.accepted;
  s.reconfigures_refused = r.refused;
  diagnostics_->publish(s);
}

}  // namespace online_behavior_selection

PLUGINLIB_EXPORT_CLASS(online_behavior_selection::ControllerNodelet, nodelet::Nodelet)
