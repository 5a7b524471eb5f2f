// The interface every controller of the core implements, and what one tick hands it. A
// controller maps the robot state (and the inputs it declares it needs) to a desired tool twist;
// the core (controller_core.h) picks the one the command names from a registry
// (controller_registry.h), holds the arm while a needed input is stale, and makes the twist safe.
// Twists are [v; w] with base-frame axes, v at the tool origin. No ROS.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/kinematics.h"
#include "online_behavior_selection/controllers/types.h"

namespace obs_controllers {

struct FeatureSnapshot;  // ibvs.h
struct IbvsLawResult;    // ibvs.h
struct GoalView;         // ibvs.h

// Latest inputs; a null pointer means "never received" (or rejected since start).
struct TickInputs {
  double now = 0;
  const Eigen::VectorXd* q = nullptr;  // chain order
  double joint_time = 0;
  const Vector6d* wrench = nullptr;  // tool frame, environment on tool
  double wrench_time = 0;
  const CommandSpec* command = nullptr;
  double command_time = 0;
  const BallDetectionSet* balls = nullptr;
  const FeatureSnapshot* features = nullptr;
  const CameraIntrinsics* camera = nullptr;  // from camera_info
  bool have_image = false;                   // a valid colour+depth pair was received
  double image_time = 0;
  // IBVS servo law computed outside the tick (a thread of its own, see
  // ControllerCore::ibvsActivation()). If ibvs_law_external is false the tick runs the law itself.
  bool ibvs_law_external = false;
  const IbvsLawResult* ibvs_law = nullptr;
};

struct ControlResult {
  Vector6d twist = Vector6d::Zero();
  double error_norm = 0.0;
  std::string hold_reason;  // non-empty: this tick must hold
};

// Inputs a controller reads besides the joint states. While one it needs is missing or older
// than its timeout (CoreParams) the core holds the arm and does not call the controller.
struct ControllerNeeds {
  bool wrench = false;  // TickInputs::wrench, within wrench_timeout
  bool images = false;  // camera_info and a colour+depth pair within image_timeout
};

// One tick as a controller sees it. The inputs it declared in needs() are present and fresh.
struct ControlInput {
  const TickInputs& in;
  const RobotState& state;  // this tick's joints, tool and camera poses
  // The tool twist commanded on the previous tick (zero if that tick held), and whether that tick
  // ran this controller's current activation: false on the first update after starting() and on
  // the first after a hold.
  const Vector6d& last_twist;
  bool continuing = false;
};

// What a factory may read when the core builds its controllers (once, at construction).
struct ControllerContext {
  const ArmKinematics& kinematics;
  const CoreParams& params;
  const std::vector<std::shared_ptr<const GoalView>>& views;
};

// The lifecycle follows ros_control's: starting() when the core first runs a newly selected
// command (with a fresh state), update() every tick it runs, stopping() when the selection
// changes away from it. One instance per type lives as long as the core, so state may outlive an
// activation on purpose (the ball servo's remembered ball). All calls come from the thread that
// ticks the core, one at a time.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual ControllerNeeds needs() const = 0;
  // Empty if the command (of this controller's type) can run; else why not, one line. Checked
  // when the command is selected: a bad one selects HOLD with the reason.
  virtual std::string checkCommand(const CommandSpec& cmd) const = 0;
  virtual void starting(const CommandSpec& cmd, const ControlInput& input) = 0;
  virtual ControlResult update(const ControlInput& input) = 0;
  virtual void stopping() {}
  // Another controller of the core, of `type`, is starting (this one is not running).
  virtual void peerStarting(int type) { (void)type; }
  // Parameters changed while running (ControllerCore::setParams), used from the next update on.
  virtual void reconfigure(const CoreParams& params) = 0;
  // rad/s^2, a joint acceleration limit of this controller's own while it runs; 0 = only the
  // global SafetyParams::max_joint_acceleration.
  virtual double maxJointAcceleration() const { return 0.0; }
};

// "<what> stale (<seconds> s old)": the hold reason of an input past its timeout.
std::string staleReasonText(const char* what, double seconds);

}  // namespace obs_controllers
