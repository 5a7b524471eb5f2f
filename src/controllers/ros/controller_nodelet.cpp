// Thin ROS 1 wrapper of the controller core: reads and validates parameters, converts messages,
// runs the 500 Hz tick on its own thread (or one tick per joint state in lockstep), SIFT matching
// on an image thread, and streams joint velocities to the Barrett driver.
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nodelet/nodelet.h>
#include <ros/names.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/Header.h>
#include <boost/thread/recursive_mutex.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "controller_reconfigure.h"
#include "online_behavior_selection/BallDetections.h"
#include "online_behavior_selection/ControllerCommand.h"
#include "online_behavior_selection/ControllerState.h"
#include "online_behavior_selection/IbvsFeatures.h"
#include "online_behavior_selection/controllers/controller_core.h"

#ifdef OBS_HAVE_WAM_MSGS
#include <wam_msgs/RTJointVel.h>
using DriverJointVel = wam_msgs::RTJointVel;
#else
#include "wam_rt_joint_vel.h"
using DriverJointVel = online_behavior_selection::WamRTJointVel;
#endif

namespace online_behavior_selection {

namespace oc = obs_controllers;

// Latest value of one input: written by a callback, read by the tick without blocking on it
// (atomic shared_ptr swap; the tick keeps its copy alive for the duration of the tick).
template <typename T>
class LatestSlot {
 public:
  void put(std::shared_ptr<const T> value) { std::atomic_store(&value_, std::move(value)); }
  std::shared_ptr<const T> get() const { return std::atomic_load(&value_); }

 private:
  std::shared_ptr<const T> value_;
};

template <typename T>
struct Stamped {
  T value;
  double time;  // receipt time on the controller clock (lockstep: the message's stamp)
  ros::Time stamp = ros::Time(0);  // the message's header stamp
};

// Lockstep: the inputs another node publishes while it processes the samples of sim time t
// (the supervisor's wrench and command) may reach this node before or after its own joint
// state of t. A tick at t therefore uses only messages stamped before t, which were published
// before the simulator advanced to t: the same messages whatever the load.
template <typename T>
class StampedHistory {
 public:
  void put(const std::shared_ptr<const Stamped<T>>& value) {
    std::lock_guard<std::mutex> lock(mutex_);
    items_.push_back(value);
    while (items_.size() > 16) items_.pop_front();
  }
  // The one with the newest stamp before `before`; of equal stamps the last received, or with
  // `rank` (e.g. the command sequence) the highest rank. Receipt order alone is not enough: a
  // repeat of an older message may arrive after a newer one.
  template <typename Rank>
  std::shared_ptr<const Stamped<T>> before(const ros::Time& before, Rank rank) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::shared_ptr<const Stamped<T>> best;
    for (const auto& item : items_) {
      if (!(item->stamp < before)) continue;
      if (!best || item->stamp > best->stamp ||
          (item->stamp == best->stamp && rank(item->value) >= rank(best->value)))
        best = item;
    }
    return best;
  }

 private:
  mutable std::mutex mutex_;
  std::deque<std::shared_ptr<const Stamped<T>>> items_;
};

// Counts and timings for /diagnostics: written on the hot paths with relaxed atomics, read and
// reset by the diagnostics timer.
struct DurationStats {
  std::mutex mutex;
  double sum = 0.0, max = 0.0;
  uint64_t count = 0;
  void add(double seconds) {
    std::lock_guard<std::mutex> lock(mutex);
    sum += seconds;
    max = std::max(max, seconds);
    ++count;
  }
  // mean, max (s) and count since the previous call
  std::tuple<double, double, uint64_t> take() {
    std::lock_guard<std::mutex> lock(mutex);
    const auto out = std::make_tuple(count ? sum / count : 0.0, max, count);
    sum = max = 0.0;
    count = 0;
    return out;
  }
};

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
  struct Frame {
    cv::Mat bgr, depth_m;
    ros::Time stamp;
    std::string frame_id;
    oc::CameraIntrinsics camera;
    Eigen::VectorXd q;  // joint state nearest the image stamp
  };

  void onInit() override;
  void stop();
  double clockNow() const;
  void loadViews();
  void tickLoop();
  // `stamp`: the joint state that triggers a lockstep tick (zero in timer mode)
  void runTick(double now, const ros::Time& stamp = ros::Time(0));
  void publishFeatures(const Frame& frame, const oc::FeatureSnapshot& snapshot, int view,
                       const Eigen::Isometry3d& T_base_camera);
  void publishVelocities(const Eigen::VectorXd& qdot);
  void imageLoop();
  void lawLoop();
  bool nearestJoints(const ros::Time& stamp, Eigen::VectorXd* q);
  // Lockstep: this colour frame is done with (features published, or nothing to do). With
  // lockstep_detections_from, its ack waits for that node's detections of it.
  void ackFrame(const ros::Time& stamp);
  bool waitsForDetections() const {
    return config_.lockstep && !config_.lockstep_detections_from.empty();
  }
  // Acks the frames whose detections have all arrived, and (timed_out) those waited for longer
  // than detection_wait_timeout. Caller holds frame_ack_mutex_.
  void releaseFrameAcksLocked(bool timed_out);
  void publishFrameAck(const ros::Time& stamp);  // stamp 0: "ready"
  void onFrameAck(const std_msgs::Header::ConstPtr& msg);
  void checkDetectionWait(const ros::WallTimerEvent&);
  void announceFrameReady(const ros::WallTimerEvent&);
  void publishDiagnostics(const ros::WallTimerEvent&);
  void startReconfigure();
  void onReconfigure(ControllerConfig& config, uint32_t level);

  void onJointState(const sensor_msgs::JointState::ConstPtr& msg);
  void onWrench(const geometry_msgs::WrenchStamped::ConstPtr& msg);
  void onCommand(const ControllerCommand::ConstPtr& msg);
  void onBalls(const BallDetections::ConstPtr& msg);
  void onCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg);
  void onColorMessage(const sensor_msgs::Image::ConstPtr& msg);
  void onColor(const sensor_msgs::Image::ConstPtr& msg);
  // every rejection of a colour frame is also the end of its processing (lockstep frame ack)
  void rejectColor(const sensor_msgs::Image::ConstPtr& msg, const std::string& why);
  void onDepth(const sensor_msgs::Image::ConstPtr& msg);
  // Rejections of one input: counted, warned at most once a second per input.
  struct RejectCounter {
    std::atomic<uint64_t> count{0};
    std::atomic<double> last_warning{-1e9};
  };
  void reject(const char* input, RejectCounter* counter, const std::string& why);

  NodeConfig config_;
  std::unique_ptr<oc::ControllerCore> core_;
  std::vector<std::string> joint_names_;
  std::unique_ptr<oc::ArmKinematics> image_kinematics_;  // the image thread's own solvers
  std::unique_ptr<oc::ArmKinematics> law_kinematics_;    // the servo-law thread's own solvers
  std::unique_ptr<oc::FeatureTracker> tracker_;
  std::vector<std::shared_ptr<const oc::GoalView>> views_;

  LatestSlot<Stamped<Eigen::VectorXd>> joints_;
  LatestSlot<Stamped<oc::Vector6d>> wrench_;
  LatestSlot<Stamped<oc::CommandSpec>> command_;
  StampedHistory<oc::Vector6d> wrench_history_;      // lockstep only
  StampedHistory<oc::CommandSpec> command_history_;  // lockstep only
  LatestSlot<oc::BallDetectionSet> balls_;
  LatestSlot<oc::CameraIntrinsics> camera_;
  LatestSlot<double> image_time_;
  LatestSlot<oc::FeatureSnapshot> features_;
  LatestSlot<oc::IbvsActivation> ibvs_activation_;  // tick -> servo-law thread
  LatestSlot<oc::IbvsLawResult> ibvs_law_;          // servo-law thread -> tick
  std::atomic<int> active_view_{-1};

  RejectCounter bad_joint_states_, bad_wrenches_, bad_images_, bad_camera_infos_;

  // /diagnostics: messages received per input, tick and IBVS frame timing.
  struct InputCounts {
    std::atomic<uint64_t> joint_states{0}, wrench{0}, command{0}, color{0}, depth{0}, balls{0};
  } received_;
  DurationStats tick_stats_, frame_stats_;
  std::array<uint64_t, 6> diag_last_counts_{};
  double diag_last_time_ = 0.0;
  std::atomic<uint64_t> commands_published_{0};  // lockstep: Header.seq of each ack
  std::atomic<bool> got_frame_{false};

  // Lockstep with lockstep_detections_from: the detector acks a frame (on /lockstep/frame_ack)
  // after publishing its detections, with Header.seq = the detection sets it has published so
  // far; they travel on a connection of their own and can arrive after the simulator has
  // stepped on (the next tick would not see them). So this node's own ack of a frame waits until
  // the detector has acked it and every set announced has been received here.
  std::mutex frame_ack_mutex_;  // callbacks, image thread, wait timer
  std::deque<std::pair<ros::Time, ros::WallTime>> unacked_frames_;  // done here, not yet acked
  ros::Time detector_acked_;           // newest frame the detector acked
  uint64_t detections_announced_ = 0;  // its latest ack's seq
  uint64_t detections_received_ = 0;
  std::atomic<uint64_t> detection_wait_timeouts_{0};
  // a message of the detector on /lockstep/frame_ack arrived: its acks will reach this node
  std::atomic<bool> heard_detector_{false};

  // Joint-state history for the image thread (camera pose at the image time); not tick data.
  std::mutex history_mutex_;
  std::deque<std::pair<ros::Time, Eigen::VectorXd>> history_;

  std::mutex depth_mutex_;  // callbacks only
  std::deque<cv_bridge::CvImageConstPtr> depth_queue_;
  // A colour image whose depth had not arrived yet (cameras and the simulator publish colour
  // first): paired when that depth comes, instead of being dropped.
  sensor_msgs::Image::ConstPtr unpaired_color_;

  std::mutex frame_mutex_;  // callbacks <-> image thread only
  std::condition_variable frame_ready_;
  std::shared_ptr<Frame> pending_frame_;

  std::mutex tick_mutex_;  // serialises ticks (timer thread or lockstep callbacks)
  uint64_t tick_count_ = 0;
  int state_every_ = 10;
  std::string last_reason_;
  std::string last_controller_ = "none yet";  // for /diagnostics
  uint32_t last_sequence_ = 0;
  double last_inflation_ = -1.0;

  std::atomic<bool> running_{false};
  std::thread tick_thread_, image_thread_, law_thread_;
  std::chrono::steady_clock::time_point clock_zero_ = std::chrono::steady_clock::now();

  ros::Subscriber joint_sub_, wrench_sub_, command_sub_, balls_sub_, info_sub_, color_sub_,
      depth_sub_;
  ros::Publisher velocity_pub_, hand_pub_, state_pub_, ack_pub_, frame_ack_pub_, diag_pub_,
      features_pub_;
  ros::Subscriber frame_ack_sub_;
  ros::WallTimer ready_timer_, diag_timer_, detection_wait_timer_;
  DriverJointVel velocity_msg_;
  std_msgs::Float64MultiArray velocity_array_msg_;

  // Live parameters (dynamic_reconfigure, cfg/Controller.cfg). The server's callback runs on a
  // ROS callback thread: it checks a request against live_params_ (its own copy, under
  // reconfigure_mutex_, which neither the tick nor the servo-law thread ever takes) and puts an
  // accepted one, immutable, in live_slot_. The tick and the servo-law thread each load that
  // pointer (atomic, as their inputs) at the start of an iteration and apply it when it is new:
  // no lock is held across a tick and the 500 Hz loop never waits for the callback.
  std::mutex reconfigure_mutex_;    // callback <-> diagnostics timer
  oc::CoreParams live_params_;      // last accepted (start-up values at first)
  ControllerConfig live_config_;    // the same, as the server's config: handed back on a refusal
  oc::SafetyParams hard_limits_;    // the caps read at start-up: never raised above
  bool reconfigure_ready_ = false;  // false during setCallback's first call (the start-up values)
  std::string last_reconfigure_ = "none";  // for /diagnostics
  uint64_t reconfigures_accepted_ = 0, reconfigures_refused_ = 0;
  LatestSlot<oc::CoreParams> live_slot_;               // callback -> tick and servo-law thread
  std::shared_ptr<const oc::CoreParams> tick_params_;  // tick only: the one applied last
  // The server's own lock (held during its callback); ours, so that updateConfig at start-up
  // shares it.
  boost::recursive_mutex reconfigure_server_mutex_;
  // Last member: destroyed first, so no callback runs on a half-destroyed nodelet.
  std::unique_ptr<dynamic_reconfigure::Server<ControllerConfig>> reconfigure_server_;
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
  image_kinematics_ = std::make_unique<oc::ArmKinematics>(*kinematics);
  law_kinematics_ = std::make_unique<oc::ArmKinematics>(*kinematics);
  loadViews();
  // The core (tick) and the tracker (image thread) share the same immutable views.
  core_ = std::make_unique<oc::ControllerCore>(*kinematics, config_.core, views_);
  tracker_ = std::make_unique<oc::FeatureTracker>(views_, config_.core.ibvs);
  state_every_ = std::max(1, static_cast<int>(std::lround(config_.rate / config_.state_rate)));

  const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
  if (config_.backend == "wam_driver") {
    velocity_pub_ = nh.advertise<DriverJointVel>("jnt_vel_cmd", 10);
  } else {
    velocity_pub_ = nh.advertise<std_msgs::Float64MultiArray>("velocity_controller/command", 10);
  }
  hand_pub_ = nh.advertise<std_msgs::Float64>("hand_inflation", 5, true);
  state_pub_ = pnh.advertise<ControllerState>("state", 5);
  features_pub_ = pnh.advertise<IbvsFeatures>("ibvs_features", 2);
  if (config_.lockstep) {
    ack_pub_ = nh.advertise<std_msgs::Header>("lockstep_ack", 10);
    frame_ack_pub_ = nh.advertise<std_msgs::Header>("lockstep_frame_ack", 10);
    // Wall timer: sim time stands still until the simulator has heard from every node.
    ready_timer_ =
        nh.createWallTimer(ros::WallDuration(0.2), &ControllerNodelet::announceFrameReady, this);
    if (waitsForDetections()) {
      frame_ack_sub_ = nh.subscribe("lockstep_frame_ack", 20, &ControllerNodelet::onFrameAck, this,
                                    ros::TransportHints().tcpNoDelay());
      detection_wait_timer_ =
          nh.createWallTimer(ros::WallDuration(0.05), &ControllerNodelet::checkDetectionWait, this);
    }
  }
  if (config_.diagnostics_period > 0.0) {
    diag_pub_ = nh.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 5);
    diag_last_time_ = clockNow();
    diag_timer_ = nh.createWallTimer(ros::WallDuration(config_.diagnostics_period),
                                     &ControllerNodelet::publishDiagnostics, this);
  }
  velocity_msg_.velocities.assign(joint_names_.size(), 0.0f);
  velocity_array_msg_.data.assign(joint_names_.size(), 0.0);

  joint_sub_ = nh.subscribe("joint_states", 5, &ControllerNodelet::onJointState, this, fast);
  wrench_sub_ = nh.subscribe("wrench", 10, &ControllerNodelet::onWrench, this, fast);
  command_sub_ = nh.subscribe("command", 5, &ControllerNodelet::onCommand, this, fast);
  balls_sub_ = nh.subscribe("balls", 2, &ControllerNodelet::onBalls, this, fast);
  info_sub_ = nh.subscribe("camera_info", 2, &ControllerNodelet::onCameraInfo, this);
  color_sub_ = nh.subscribe("color_image", 2, &ControllerNodelet::onColorMessage, this);
  depth_sub_ = nh.subscribe("depth_image", 2, &ControllerNodelet::onDepth, this);

  running_ = true;
  // The driver ignores the first message of a mode and holds after 0.3 s without one: stream
  // zeros from the start so that the first real command is never the ignored one.
  publishVelocities(Eigen::VectorXd::Zero(joint_names_.size()));
  image_thread_ = std::thread(&ControllerNodelet::imageLoop, this);
  if (!config_.lockstep) {
    // The vpServo law (tens of microseconds) runs beside the tick so the tick stays short; in
    // lockstep there is no deadline and the tick runs the law itself (deterministic).
    law_thread_ = std::thread(&ControllerNodelet::lawLoop, this);
    tick_thread_ = std::thread(&ControllerNodelet::tickLoop, this);
  }
  startReconfigure();
  NODELET_INFO("controller: %zu joints, %zu goal views, %s at %.0f Hz, backend %s",
               joint_names_.size(), views_.size(),
               config_.lockstep ? "lockstep (one tick per joint state)" : "timer", config_.rate,
               config_.backend.c_str());
}

void ControllerNodelet::stop() {
  reconfigure_server_.reset();  // no reconfigure callback from here on
  running_ = false;
  ready_timer_.stop();
  diag_timer_.stop();
  frame_ready_.notify_all();
  if (tick_thread_.joinable()) tick_thread_.join();
  if (law_thread_.joinable()) law_thread_.join();
  if (image_thread_.joinable()) image_thread_.join();
}

double ControllerNodelet::clockNow() const {
  // Lockstep runs on sim time; otherwise a monotonic clock, immune to wall-clock jumps.
  if (config_.lockstep) return ros::Time::now().toSec();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_zero_).count();
}

void ControllerNodelet::startReconfigure() {
  {
    std::lock_guard<std::mutex> lock(reconfigure_mutex_);
    live_params_ = config_.core;
    hard_limits_ = config_.core.safety;
    live_config_ = toConfig(config_.core, ControllerConfig::__getDefault__());
  }
  // On the private node handle: ~set_parameters, ~parameter_descriptions, ~parameter_updates.
  reconfigure_server_ = std::make_unique<dynamic_reconfigure::Server<ControllerConfig>>(
      reconfigure_server_mutex_, getPrivateNodeHandle());
  // The server starts from the .cfg defaults and any same-named parameter; the values read at
  // start-up are the live ones.
  reconfigure_server_->updateConfig(live_config_);
  reconfigure_server_->setCallback(
      [this](ControllerConfig& config, uint32_t level) { onReconfigure(config, level); });
  std::lock_guard<std::mutex> lock(reconfigure_mutex_);
  reconfigure_ready_ = true;
}

void ControllerNodelet::onReconfigure(ControllerConfig& config, uint32_t) {
  std::lock_guard<std::mutex> lock(reconfigure_mutex_);
  if (!reconfigure_ready_) {
    // setCallback's own call: the start-up values (whatever a request before it may have set)
    config = live_config_;
    return;
  }
  const ReconfigureOutcome outcome = checkReconfigure(live_params_, hard_limits_, config);
  if (!outcome.accepted) {
    config = live_config_;  // the server keeps (and publishes) every previous value
    ++reconfigures_refused_;
    last_reconfigure_ = "refused: " + outcome.message;
    NODELET_ERROR("controller: reconfigure refused, nothing changed: parameter %s/%s",
                  getPrivateNodeHandle().getNamespace().c_str(), outcome.message.c_str());
    return;
  }
  ++reconfigures_accepted_;
  last_reconfigure_ = "accepted: " + outcome.message;
  live_config_ = config;
  if (!outcome.changed) {
    NODELET_INFO("controller: reconfigure: no change");
    return;
  }
  live_params_ = outcome.params;
  live_slot_.put(std::make_shared<const oc::CoreParams>(outcome.params));
  NODELET_INFO("controller: reconfigured, from the next tick: %s", outcome.message.c_str());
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
    runTick(clockNow());
    next += period;
    const auto now = clock::now();
    if (now > next + 10 * period) next = now;  // fell far behind (suspend): do not burst
    std::this_thread::sleep_until(next);
  }
}

void ControllerNodelet::runTick(double now, const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(tick_mutex_);
  const auto tick_start = std::chrono::steady_clock::now();
  // Live parameters accepted since the last tick (onReconfigure): an atomic load, no lock.
  if (auto live = live_slot_.get(); live && live != tick_params_) {
    core_->setParams(*live);
    tick_params_ = std::move(live);
  }
  const bool by_stamp = config_.lockstep;  // a tick at t = 0 sees no other node's output yet
  const auto joints = joints_.get();
  const auto wrench = by_stamp
                          ? wrench_history_.before(stamp, [](const oc::Vector6d&) { return 0; })
                          : wrench_.get();
  const auto command =
      by_stamp ? command_history_.before(stamp, [](const oc::CommandSpec& c) { return c.sequence; })
               : command_.get();
  const auto balls = balls_.get();
  const auto camera = camera_.get();
  const auto image_time = image_time_.get();
  const auto features = features_.get();
  const auto ibvs_law = ibvs_law_.get();
  oc::TickInputs in;
  in.now = now;
  if (joints) in.q = &joints->value, in.joint_time = joints->time;
  if (wrench) in.wrench = &wrench->value, in.wrench_time = wrench->time;
  if (command) in.command = &command->value, in.command_time = command->time;
  in.balls = balls.get();
  in.camera = camera.get();
  in.features = features.get();
  if (image_time) in.have_image = true, in.image_time = *image_time;
  in.ibvs_law_external = !config_.lockstep;
  in.ibvs_law = ibvs_law.get();

  const oc::TickOutput out = core_->tick(in);
  active_view_.store(core_->activeViewIndex());
  ibvs_activation_.put(core_->ibvsActivation());
  publishVelocities(out.qdot);

  // Log a change of what happens, not every new age of the same stale input.
  const std::string reason_kind = out.hold_reason.substr(0, out.hold_reason.find(" ("));
  const bool log_change = out.switched || reason_kind != last_reason_;
  if (log_change) {
    if (out.holding)
      NODELET_INFO("controller: holding (%s)", out.hold_reason.c_str());
    else
      NODELET_INFO("controller: running %s '%s' (sequence %u)", core_->typeName(out.type),
                   out.controller.c_str(), out.sequence);
    last_reason_ = reason_kind;
    last_controller_ = out.holding ? "hold (" + out.hold_reason + ")" : out.controller;
  }
  if (out.hand_inflation != last_inflation_ || tick_count_ % state_every_ == 0) {
    std_msgs::Float64 hand;
    hand.data = out.hand_inflation;
    hand_pub_.publish(hand);
    ++commands_published_;
    last_inflation_ = out.hand_inflation;
  }
  // The first tick of a new command reports at once (benchmarks/bench_switch_latency.py).
  const bool first_tick = command && out.sequence != last_sequence_;
  if (tick_count_ % state_every_ == 0 || log_change || first_tick) {
    ControllerState state;
    state.header.stamp = by_stamp ? stamp : ros::Time::now();
    state.command_sequence = out.sequence;
    if (command) state.command_stamp = command->stamp;
    state.first_tick = first_tick;
    state.active_controller = out.controller;
    state.type = static_cast<uint8_t>(out.type);
    state.error_norm = out.error_norm;
    state.joint_velocities.assign(out.qdot.data(), out.qdot.data() + out.qdot.size());
    state.saturated = out.saturation.any();
    state.holding = out.holding;
    state.hold_reason = out.hold_reason;
    state_pub_.publish(state);
    last_sequence_ = out.sequence;
  }
  ++tick_count_;
  tick_stats_.add(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - tick_start).count());
}

void ControllerNodelet::publishVelocities(const Eigen::VectorXd& qdot) {
  ++commands_published_;
  if (config_.backend == "wam_driver") {
    for (int i = 0; i < qdot.size(); ++i) velocity_msg_.velocities[i] = static_cast<float>(qdot[i]);
    velocity_pub_.publish(velocity_msg_);
  } else {
    for (int i = 0; i < qdot.size(); ++i) velocity_array_msg_.data[i] = qdot[i];
    velocity_pub_.publish(velocity_array_msg_);
  }
}

void ControllerNodelet::reject(const char* input, RejectCounter* counter, const std::string& why) {
  const uint64_t n = ++counter->count;
  const double now =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_zero_).count();
  double last = counter->last_warning.load();
  if (now - last < 1.0 || !counter->last_warning.compare_exchange_strong(last, now)) return;
  NODELET_WARN("controller: rejected %s (%lu so far): %s", input, static_cast<unsigned long>(n),
               why.c_str());
}

void ControllerNodelet::onJointState(const sensor_msgs::JointState::ConstPtr& msg) {
  Eigen::VectorXd q;
  const std::string why = oc::jointStateToChainOrder(msg->name, msg->position, joint_names_, &q);
  ++received_.joint_states;
  // Lockstep: the sample's own stamp is "now" (the /clock message may still be on its way).
  const double now = config_.lockstep ? msg->header.stamp.toSec() : clockNow();
  if (!why.empty()) {
    reject("joint_states", &bad_joint_states_, why);
  } else {
    joints_.put(std::make_shared<const Stamped<Eigen::VectorXd>>(Stamped<Eigen::VectorXd>{q, now}));
    std::lock_guard<std::mutex> lock(history_mutex_);
    history_.emplace_back(msg->header.stamp, q);
    while (history_.size() > 200) history_.pop_front();  // 0.4 s at 500 Hz
  }
  if (config_.lockstep) {
    // A rejected sample is processed too (the tick holds once the last good one is stale): the
    // simulator must not wait for an ack that never comes.
    runTick(now, msg->header.stamp);
    std_msgs::Header ack;
    ack.stamp = msg->header.stamp;
    ack.frame_id = getName();
    // the simulator applies the step only once the commands published so far have arrived
    ack.seq = static_cast<uint32_t>(commands_published_.load());
    ack_pub_.publish(ack);
  }
}

void ControllerNodelet::onWrench(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
  ++received_.wrench;
  if (msg->header.frame_id != config_.wrench_frame) {
    reject("wrench", &bad_wrenches_,
           "frame_id '" + msg->header.frame_id + "', expected '" + config_.wrench_frame + "'");
    return;
  }
  const auto& f = msg->wrench.force;
  const auto& t = msg->wrench.torque;
  oc::Vector6d w;
  w << f.x, f.y, f.z, t.x, t.y, t.z;
  if (!w.allFinite()) {
    reject("wrench", &bad_wrenches_, "NaN/inf component");
    return;
  }
  const bool by_stamp = config_.lockstep && !msg->header.stamp.isZero();
  auto stamped = std::make_shared<const Stamped<oc::Vector6d>>(Stamped<oc::Vector6d>{
      w, by_stamp ? msg->header.stamp.toSec() : clockNow(), msg->header.stamp});
  wrench_.put(stamped);
  if (config_.lockstep) wrench_history_.put(stamped);
}

void ControllerNodelet::onCommand(const ControllerCommand::ConstPtr& msg) {
  ++received_.command;
  oc::CommandSpec c;
  c.sequence = msg->sequence;
  c.state = msg->state;
  c.controller = msg->controller;
  c.type = msg->type;
  c.target_view = msg->target_view;
  c.servo_gain = msg->servo_gain;
  c.motion_direction << msg->motion_direction.x, msg->motion_direction.y, msg->motion_direction.z;
  c.speed = msg->speed;
  c.motion_delay = msg->motion_delay;
  c.target_offset << msg->target_offset.x, msg->target_offset.y, msg->target_offset.z;
  c.center_on_ball = msg->center_on_ball;
  c.center_on_contact = msg->center_on_contact;
  for (int i = 0; i < 6; ++i) {
    c.desired_wrench[i] = msg->desired_wrench[i];
    c.wrench_servo_axes[i] = msg->wrench_servo_axes[i];
    c.stiffness[i] = msg->stiffness[i];
  }
  c.hand_inflation = msg->hand_inflation;
  c.reason = msg->reason;
  // Validity is judged by the core (a bad command selects HOLD with the reason in ~state).
  const bool by_stamp = config_.lockstep && !msg->header.stamp.isZero();
  auto stamped = std::make_shared<const Stamped<oc::CommandSpec>>(Stamped<oc::CommandSpec>{
      c, by_stamp ? msg->header.stamp.toSec() : clockNow(), msg->header.stamp});
  command_.put(stamped);
  if (config_.lockstep) command_history_.put(stamped);
}

void ControllerNodelet::onBalls(const BallDetections::ConstPtr& msg) {
  ++received_.balls;
  auto set = std::make_shared<oc::BallDetectionSet>();
  // lockstep: the image's stamp, not ros::Time::now() (the /clock message may lag)
  set->time = config_.lockstep ? msg->header.stamp.toSec() : clockNow();
  for (const auto& b : msg->balls) {
    oc::BallObservation o;
    o.u = b.u;
    o.v = b.v;
    o.radius_px = b.radius_px;
    o.p_camera = Eigen::Vector3d(b.position.x, b.position.y, b.position.z);
    set->balls.push_back(o);
  }
  balls_.put(set);
  if (waitsForDetections()) {  // after the put: an ack released here must find the set there
    std::lock_guard<std::mutex> lock(frame_ack_mutex_);
    ++detections_received_;
    releaseFrameAcksLocked(false);
  }
}

void ControllerNodelet::onFrameAck(const std_msgs::Header::ConstPtr& msg) {
  if (msg->frame_id != config_.lockstep_detections_from) return;
  heard_detector_ = true;
  if (msg->stamp.isZero()) return;  // its "ready"
  std::lock_guard<std::mutex> lock(frame_ack_mutex_);
  detector_acked_ = std::max(detector_acked_, msg->stamp);
  // A restarted detector counts from zero again: take its count as received (a set of it still
  // on its way is then not waited for, once).
  if (msg->seq < detections_announced_) detections_received_ = msg->seq;
  detections_announced_ = msg->seq;
  releaseFrameAcksLocked(false);
}

void ControllerNodelet::checkDetectionWait(const ros::WallTimerEvent&) {
  std::lock_guard<std::mutex> lock(frame_ack_mutex_);
  releaseFrameAcksLocked(true);
}

void ControllerNodelet::releaseFrameAcksLocked(bool timed_out) {
  while (!unacked_frames_.empty()) {
    const auto& [stamp, since] = unacked_frames_.front();
    const bool detected = detector_acked_ >= stamp && detections_received_ >= detections_announced_;
    if (!detected) {
      if (!timed_out || (ros::WallTime::now() - since).toSec() < config_.detection_wait_timeout)
        return;
      // The detector never acked it, or a set it announced never came (published before this
      // node connected): stop waiting for those.
      ++detection_wait_timeouts_;
      detections_received_ = std::max(detections_received_, detections_announced_);
      NODELET_WARN_THROTTLE(5.0,
                            "controller: frame %.3f acked without the detections of %s after "
                            "%.2f s (%lu so far)",
                            stamp.toSec(), config_.lockstep_detections_from.c_str(),
                            config_.detection_wait_timeout,
                            static_cast<unsigned long>(detection_wait_timeouts_.load()));
    }
    publishFrameAck(stamp);
    unacked_frames_.pop_front();
  }
}

void ControllerNodelet::onCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg) {
  auto c = std::make_shared<oc::CameraIntrinsics>();
  c->fx = msg->K[0];
  c->fy = msg->K[4];
  c->cx = msg->K[2];
  c->cy = msg->K[5];
  c->width = static_cast<int>(msg->width);
  c->height = static_cast<int>(msg->height);
  if (!c->valid() || !std::isfinite(c->cx) || !std::isfinite(c->cy)) {
    reject("camera_info", &bad_camera_infos_, "zero size or non-positive focal length");
    return;
  }
  camera_.put(c);
}

void ControllerNodelet::onDepth(const sensor_msgs::Image::ConstPtr& msg) {
  namespace enc = sensor_msgs::image_encodings;
  ++received_.depth;
  if (msg->encoding != enc::TYPE_16UC1 && msg->encoding != enc::TYPE_32FC1 &&
      msg->encoding != enc::MONO16) {
    reject("depth image", &bad_images_, "encoding '" + msg->encoding + "' (16UC1 or 32FC1)");
    return;
  }
  cv_bridge::CvImageConstPtr depth;
  try {
    depth = cv_bridge::toCvShare(msg);
  } catch (const cv_bridge::Exception& e) {
    reject("depth image", &bad_images_, e.what());
    return;
  }
  sensor_msgs::Image::ConstPtr color;
  {
    std::lock_guard<std::mutex> lock(depth_mutex_);
    depth_queue_.push_back(depth);
    while (depth_queue_.size() > 4) depth_queue_.pop_front();
    if (unpaired_color_ && std::abs((unpaired_color_->header.stamp - msg->header.stamp).toSec()) <=
                               config_.image_pair_tolerance)
      color.swap(unpaired_color_);
  }
  if (color) onColor(color);  // outside the lock: onColor takes it again to pair
}

bool ControllerNodelet::nearestJoints(const ros::Time& stamp, Eigen::VectorXd* q) {
  std::lock_guard<std::mutex> lock(history_mutex_);
  double best = 1e9;
  for (const auto& entry : history_) {
    const double d = std::abs((entry.first - stamp).toSec());
    if (d < best) best = d, *q = entry.second;
  }
  return best < 0.1;
}

void ControllerNodelet::onColorMessage(const sensor_msgs::Image::ConstPtr& msg) {
  ++received_.color;
  onColor(msg);
}

void ControllerNodelet::rejectColor(const sensor_msgs::Image::ConstPtr& msg,
                                    const std::string& why) {
  reject("colour image", &bad_images_, why);
  ackFrame(msg->header.stamp);
}

void ControllerNodelet::onColor(const sensor_msgs::Image::ConstPtr& msg) {
  namespace enc = sensor_msgs::image_encodings;
  const auto camera = camera_.get();
  if (!camera) return rejectColor(msg, "no camera_info received yet");
  if (msg->encoding != enc::BGR8 && msg->encoding != enc::RGB8)
    return rejectColor(msg, "encoding '" + msg->encoding + "' (bgr8 or rgb8)");
  if (static_cast<int>(msg->width) != camera->width ||
      static_cast<int>(msg->height) != camera->height) {
    return rejectColor(msg, "size " + std::to_string(msg->width) + "x" +
                                std::to_string(msg->height) + " differs from camera_info " +
                                std::to_string(camera->width) + "x" +
                                std::to_string(camera->height));
  }
  cv_bridge::CvImageConstPtr depth;
  {
    std::lock_guard<std::mutex> lock(depth_mutex_);
    double best = config_.image_pair_tolerance;
    for (const auto& d : depth_queue_) {
      const double dt = std::abs((d->header.stamp - msg->header.stamp).toSec());
      if (dt <= best) best = dt, depth = d;
    }
  }
  if (!depth) {  // depth for this frame not here yet: not an error, onDepth pairs it
    sensor_msgs::Image::ConstPtr dropped;
    {
      std::lock_guard<std::mutex> lock(depth_mutex_);
      dropped.swap(unpaired_color_);
      unpaired_color_ = msg;
    }
    if (dropped) ackFrame(dropped->header.stamp);  // its depth never came: done with it
    return;
  }
  if (depth->image.cols != camera->width || depth->image.rows != camera->height) {
    reject("depth image", &bad_images_, "size differs from camera_info");
    ackFrame(msg->header.stamp);
    return;
  }
  image_time_.put(
      std::make_shared<const double>(config_.lockstep ? msg->header.stamp.toSec() : clockNow()));
  if (active_view_.load() < 0) {  // no IBVS running: skip the SIFT work
    ackFrame(msg->header.stamp);
    return;
  }
  auto frame = std::make_shared<Frame>();
  try {
    frame->bgr = cv_bridge::toCvCopy(msg, enc::BGR8)->image;
  } catch (const cv_bridge::Exception& e) {
    return rejectColor(msg, e.what());
  }
  if (depth->image.type() == CV_32FC1)
    frame->depth_m = depth->image.clone();
  else
    depth->image.convertTo(frame->depth_m, CV_32F, 0.001);  // 16UC1 is millimetres
  frame->stamp = msg->header.stamp;
  frame->frame_id = msg->header.frame_id;
  frame->camera = *camera;
  if (!nearestJoints(msg->header.stamp, &frame->q))
    return rejectColor(msg, "no joint state within 0.1 s of the image stamp");
  std::shared_ptr<Frame> dropped;
  {
    std::lock_guard<std::mutex> lock(frame_mutex_);
    dropped.swap(pending_frame_);
    pending_frame_ = frame;  // newest wins: never queue stale frames
  }
  frame_ready_.notify_one();
  if (dropped) ackFrame(dropped->stamp);
}

void ControllerNodelet::ackFrame(const ros::Time& stamp) {
  got_frame_ = true;
  if (!config_.lockstep) return;
  if (waitsForDetections()) {
    std::lock_guard<std::mutex> lock(frame_ack_mutex_);
    unacked_frames_.emplace_back(stamp, ros::WallTime::now());
    releaseFrameAcksLocked(false);
    return;
  }
  publishFrameAck(stamp);
}

void ControllerNodelet::publishFrameAck(const ros::Time& stamp) {
  std_msgs::Header ack;
  ack.stamp = stamp;
  ack.frame_id = getName();
  frame_ack_pub_.publish(ack);
}

void ControllerNodelet::announceFrameReady(const ros::WallTimerEvent&) {
  // Until the first frame: tell the simulator (stamp 0) once this node would not miss one.
  if (got_frame_) {
    ready_timer_.stop();
    return;
  }
  if (color_sub_.getNumPublishers() == 0 || depth_sub_.getNumPublishers() == 0 || !camera_.get())
    return;
  // The detections of the first frame, and the detector's ack of it, must not be published
  // before they can arrive here: connected to its detections, and heard on /lockstep/frame_ack
  // (it says "ready" there until its first frame; the frame ack publishers include this node).
  if (waitsForDetections() && (balls_sub_.getNumPublishers() == 0 || !heard_detector_)) return;
  publishFrameAck(ros::Time(0));
}

void ControllerNodelet::publishDiagnostics(const ros::WallTimerEvent&) {
  // On a wall timer, so a crawling or stopped sim clock still gets its report; rates are per
  // second of the controller clock (sim time in lockstep).
  const double now = clockNow();
  const double dt = std::max(now - diag_last_time_, 1e-9);
  diag_last_time_ = now;
  const std::array<std::pair<const char*, uint64_t>, 6> counts{{
      {"joint_states", received_.joint_states.load()},
      {"wrench", received_.wrench.load()},
      {"command", received_.command.load()},
      {"color_image", received_.color.load()},
      {"depth_image", received_.depth.load()},
      {"balls", received_.balls.load()},
  }};
  diagnostic_msgs::DiagnosticStatus status;
  status.name = getName() + ": inputs and tick";
  status.hardware_id = "online_behavior_selection/controller";
  auto add = [&status](const std::string& key, const std::string& value) {
    diagnostic_msgs::KeyValue kv;
    kv.key = key;
    kv.value = value;
    status.values.push_back(kv);
  };
  auto number = [](double v, int precision) {
    std::ostringstream text;
    text.setf(std::ios::fixed);
    text.precision(precision);
    text << v;
    return text.str();
  };
  for (size_t i = 0; i < counts.size(); ++i) {
    const double rate = static_cast<double>(counts[i].second - diag_last_counts_[i]) / dt;
    diag_last_counts_[i] = counts[i].second;
    add(std::string(counts[i].first) + " rate (Hz)", number(rate, 1));
  }
  // Stale: older than the timeout the core applies (whether or not the running controller
  // needs that input right now).
  std::vector<std::string> stale;
  const oc::CoreParams& k = config_.core;
  const auto joints = joints_.get();
  const auto wrench = wrench_.get();
  const auto command = command_.get();
  const auto image_time = image_time_.get();
  if (!joints || now - joints->time > k.joint_state_timeout) stale.emplace_back("joint_states");
  if (!wrench || now - wrench->time > k.wrench_timeout) stale.emplace_back("wrench");
  if (!command || (k.command_timeout > 0 && now - command->time > k.command_timeout))
    stale.emplace_back("command");
  if (!image_time || now - *image_time > k.image_timeout) stale.emplace_back("image");
  std::string stale_text;
  for (const auto& name : stale) stale_text += (stale_text.empty() ? "" : ", ") + name;
  add("stale inputs", stale_text.empty() ? "none" : stale_text);
  add("joint_states rejected (total)", std::to_string(bad_joint_states_.count.load()));
  add("wrench rejected (total)", std::to_string(bad_wrenches_.count.load()));
  add("images rejected (total)", std::to_string(bad_images_.count.load()));
  add("camera_info rejected (total)", std::to_string(bad_camera_infos_.count.load()));
  const auto [tick_mean, tick_max, ticks] = tick_stats_.take();
  if (waitsForDetections())
    add("frame acks sent without detections (total)",
        std::to_string(detection_wait_timeouts_.load()));
  add("ticks", std::to_string(ticks));
  add("tick time mean (ms)", number(1e3 * tick_mean, 3));
  add("tick time max (ms)", number(1e3 * tick_max, 3));
  const auto [frame_mean, frame_max, frames] = frame_stats_.take();
  add("ibvs frames", std::to_string(frames));
  add("ibvs frame time mean (ms)", number(1e3 * frame_mean, 1));
  add("ibvs frame time max (ms)", number(1e3 * frame_max, 1));
  {
    std::lock_guard<std::mutex> lock(tick_mutex_);
    add("active controller", last_controller_);
  }
  {
    std::lock_guard<std::mutex> lock(reconfigure_mutex_);
    add("last reconfigure", last_reconfigure_);
    add("reconfigures accepted (total)", std::to_string(reconfigures_accepted_));
    add("reconfigures refused (total)", std::to_string(reconfigures_refused_));
  }
  status.level = stale.empty() ? diagnostic_msgs::DiagnosticStatus::OK
                               : diagnostic_msgs::DiagnosticStatus::WARN;
  status.message = stale.empty() ? "inputs fresh" : "stale: " + stale_text;
  diagnostic_msgs::DiagnosticArray array;
  array.header.stamp = ros::Time::now();
  array.status.push_back(status);
  diag_pub_.publish(array);
}

void ControllerNodelet::lawLoop() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(1.0 / config_.rate));
  oc::IbvsController ibvs(config_.core.ibvs);
  std::shared_ptr<const oc::CoreParams> applied;  // live parameters, as in runTick
  uint64_t activation_id = 0;
  auto next = clock::now();
  while (running_ && ros::ok()) {
    if (auto live = live_slot_.get(); live && live != applied) {
      ibvs.setParams(live->ibvs);
      applied = std::move(live);
    }
    const auto activation = ibvs_activation_.get();
    const auto joints = joints_.get();
    if (activation && joints) {
      if (activation->id != activation_id) {
        ibvs.activate(activation->command, activation->view_index, views_[activation->view_index]);
        activation_id = activation->id;
      }
      oc::RobotState state;
      state.q = joints->value;
      state.tool = law_kinematics_->toolPose(state.q);
      state.camera = state.tool * law_kinematics_->toolToCamera();
      const auto features = features_.get();
      auto result =
          std::make_shared<oc::IbvsLawResult>(ibvs.law(state, features.get(), clockNow()));
      result->activation_id = activation->id;
      ibvs_law_.put(result);
    }
    next += period;
    const auto now = clock::now();
    if (now > next + 10 * period) next = now;
    std::this_thread::sleep_until(next);
  }
}

void ControllerNodelet::publishFeatures(const Frame& frame, const oc::FeatureSnapshot& snapshot,
                                        int view, const Eigen::Isometry3d& T_base_camera) {
  if (view < 0 || view >= static_cast<int>(views_.size())) return;
  IbvsFeatures msg;
  msg.header.stamp = frame.stamp;
  msg.header.frame_id = frame.frame_id;
  msg.target_view = views_[view]->id;
  for (const oc::FeaturePixel& px : oc::featurePixels(snapshot, *views_[view], frame.camera,
                                                      T_base_camera, config_.core.ibvs.min_depth)) {
    msg.u.push_back(px.current.x());
    msg.v.push_back(px.current.y());
    msg.goal_u.push_back(px.goal.x());
    msg.goal_v.push_back(px.goal.y());
    msg.observed_now.push_back(px.observed_now);
  }
  features_pub_.publish(msg);
}

void ControllerNodelet::imageLoop() {
  while (running_) {
    std::shared_ptr<Frame> frame;
    {
      std::unique_lock<std::mutex> lock(frame_mutex_);
      frame_ready_.wait_for(lock, std::chrono::milliseconds(100),
                            [this] { return pending_frame_ || !running_; });
      frame.swap(pending_frame_);
    }
    if (!frame) continue;
    const int view = active_view_.load();
    if (view >= 0) {
      const auto start = std::chrono::steady_clock::now();
      const Eigen::Isometry3d T_base_camera = image_kinematics_->cameraPose(frame->q);
      const auto snapshot =
          tracker_->process(view, frame->bgr, frame->depth_m, frame->camera, T_base_camera,
                            config_.lockstep ? frame->stamp.toSec() : clockNow());
      features_.put(snapshot);
      // For display only (rviz overlay), and only while someone listens.
      if (snapshot && features_pub_.getNumSubscribers() > 0)
        publishFeatures(*frame, *snapshot, view, T_base_camera);
      frame_stats_.add(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    ackFrame(frame->stamp);  // after features_.put: the next tick sees this frame's features
  }
}

}  // namespace online_behavior_selection

PLUGINLIB_EXPORT_CLASS(online_behavior_selection::ControllerNodelet, nodelet::Nodelet)
