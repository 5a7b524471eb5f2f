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

#include <diagnostic_updater/diagnostic_updater.h>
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

// The nodelet's own parameters (those of the core are CoreParams); the built-in defaults, like
// every parameter's, are declared in cfg/controller_parameters.yaml.
namespace defaults = oc::parameters::defaults;
struct NodeConfig {
  oc::CoreParams core;
  oc::KinematicsFrames frames;
  double rate = defaults::rate;
  double state_rate = defaults::state_rate;
  bool lockstep = defaults::lockstep;
  std::string backend = defaults::backend;  // wam_driver | ros_control
  std::string views_dir = defaults::views_dir;
  std::string robot_description = defaults::robot_description_param;
  std::string wrench_frame = defaults::wrench_frame;
  double image_pair_tolerance = defaults::image_pair_tolerance;  // s between colour and depth
  double diagnostics_period = defaults::diagnostics_period;  // wall s between reports (0 = none)
  // Lockstep: the node whose ball detections steer this controller ('' = none). A colour frame
  // is then acked only once the detections of it have arrived here (doc/interfaces.md, Frames).
  std::string lockstep_detections_from = defaults::lockstep_detections_from;
  double detection_wait_timeout = defaults::detection_wait_timeout;  // wall s; then acked anyway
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
  // A fixed-size vector: a list of exactly N numbers.
  template <int N>
  void get(const std::string& key, Eigen::Matrix<double, N, 1>* value) const {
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

// Every declared parameter (cfg/controller_parameters.yaml) that is set is read into its member
// (else the built-in default stays), then the declared ranges and what relates several
// parameters are checked.
NodeConfig readConfig(const ros::NodeHandle& pnh) {
  NodeConfig c;
  const ParamReader p(pnh);
  auto read = [&p](const char* key, auto& member) { p.get(key, &member); };
  oc::parameters::forEachNodeParameter(c, read);
  oc::parameters::forEachCoreParameter(c.core, read);

  const std::string node_error = oc::parameters::checkNodeRanges(c);
  if (!node_error.empty()) throw ParamError("parameter " + pnh.getNamespace() + "/" + node_error);
  // Compared with the frame_id of the detector's acks, which is its resolved node name: a
  // relative or malformed name would never match, and every frame would wait out the timeout.
  std::string name_error;
  if (!c.lockstep_detections_from.empty() &&
      (c.lockstep_detections_from.front() != '/' ||
       !ros::names::validate(c.lockstep_detections_from, name_error)))
    throw ParamError("parameter " + pnh.resolveName("lockstep_detections_from") + " = " +
                     c.lockstep_detections_from +
                     ": must be the detector's global node name (e.g. /ball_detector) or empty");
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
  DiagnosticsSnapshot diagnosticsSnapshot() const;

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
  std::unique_ptr<diagnostic_updater::Updater> updater;  // rejections are counted (and warned)
  if (config_.diagnostics_period > 0.0)                  // even without reports
    updater = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  // The snapshot is taken on the report timer, which starts once every part it reads exists.
  diagnostics_ = std::make_unique<ControllerDiagnostics>(getName(), std::move(updater), clockNow(),
                                                         [this] { return diagnosticsSnapshot(); });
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
    diag_timer_ =
        nh.createWallTimer(ros::WallDuration(config_.diagnostics_period),
                           [this](const ros::WallTimerEvent&) { diagnostics_->report(); });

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

DiagnosticsSnapshot ControllerNodelet::diagnosticsSnapshot() const {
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
  return s;
}

}  // namespace online_behavior_selection

PLUGINLIB_EXPORT_CLASS(online_behavior_selection::ControllerNodelet, nodelet::Nodelet)
