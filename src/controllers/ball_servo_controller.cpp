#include "online_behavior_selection/controllers/ball_servo_controller.h"

#include <algorithm>
#include <cmath>

namespace obs_controllers {

bool BallServoController::isBlocked(const Eigen::Vector3d& p, double now) const {
  for (const auto& b : blocked_)
    if (now - b.since <= params_.blocked_memory && (p - b.p_base).norm() <= params_.same_ball)
      return true;
  return false;
}

void BallServoController::rememberSeen(const std::vector<Eigen::Vector3d>& seen, double now) {
  for (const auto& p : seen) {
    auto same = std::find_if(seen_.begin(), seen_.end(), [&](const SeenBall& b) {
      return (b.p_base - p).norm() <= params_.same_ball;
    });
    if (same != seen_.end())
      *same = {p, now, 0.0};
    else
      seen_.push_back({p, now, 0.0});
  }
  seen_.erase(
      std::remove_if(seen_.begin(), seen_.end(),
                     [&](const SeenBall& b) { return now - b.last_seen > params_.seen_memory; }),
      seen_.end());
  // a bound against a detector reporting noise all over the image
  constexpr std::size_t kMaxSeen = 16;
  while (seen_.size() > kMaxSeen) {
    seen_.erase(std::min_element(
        seen_.begin(), seen_.end(),
        [](const SeenBall& a, const SeenBall& b) { return a.last_seen < b.last_seen; }));
  }
}

bool BallServoController::closestBall(const RobotState& state, const BallDetectionSet& balls,
                                      const CameraIntrinsics* camera, double now,
                                      Eigen::Vector3d* p_base) const {
  return closestOf(state, ballCentresInBase(state, balls, camera, params_.ball_radius), now,
                   p_base);
}

int BallServoController::sweepWaypoints() const {
  if (!(params_.search_sweep > 0.0)) return 0;
  // the last ball's place, then pairs at +-k step out to the sweep's half-width
  return 1 + 2 * static_cast<int>(std::floor(params_.search_sweep / params_.search_step + 1e-9));
}

double BallServoController::sweepOffset(int i) const {
  if (i <= 0) return 0.0;
  const double distance = ((i + 1) / 2) * params_.search_step;
  return i % 2 == 1 ? distance : -distance;
}

Eigen::Vector2d BallServoController::cappedXy(const Eigen::Vector2d& error) const {
  Eigen::Vector2d v = params_.xy_gain * error;
  if (v.norm() > params_.max_xy_speed) v *= params_.max_xy_speed / v.norm();
  return v;
}

bool BallServoController::closestOf(const RobotState& state,
                                    const std::vector<Eigen::Vector3d>& balls_base, double now,
                                    Eigen::Vector3d* p_base) const {
  double best = INFINITY;
  const Eigen::Vector3d ball_goal =
      state.tool.translation() - state.tool.linear() * cmd_.target_offset;
  // The slide direction: from the offset tool toward the ball, horizontal (base frame).
  Eigen::Vector3d slide = -(state.tool.linear() * cmd_.target_offset);
  slide.z() = 0.0;
  const bool foremost = params_.foremost_along_offset && slide.norm() > 1e-3;
  if (foremost) slide.normalize();
  for (const Eigen::Vector3d& p : balls_base) {
    if (isBlocked(p, now)) continue;
    // Foremost along the slide: no other ball between it and the front plate. Otherwise nearest
    // to where the ball should be, so a ball under the offset tool does not win.
    const double d = foremost ? -p.dot(slide) : (p - ball_goal).norm();
    if (d < best) {
      best = d;
      *p_base = p;
    }
  }
  return std::isfinite(best);
}

ControlResult BallServoController::compute(const RobotState& state, const Vector6d& wrench,
                                           const BallDetectionSet* balls,
                                           const CameraIntrinsics* camera, double now) {
  ControlResult out;
  const Eigen::Matrix3d R = state.tool.linear();
  const Eigen::Vector3d z_tool = R.col(2);
  const Eigen::Vector3d z_goal(0.0, 0.0, -1.0);
  Vector6d twist = Vector6d::Zero();
  if (params_.hold_heading && !heading_set_) {
    // tool x nearly vertical (tool still pointing sideways) gives no heading yet
    Eigen::Vector3d x_flat = R.col(0);
    x_flat.z() = 0.0;
    if (x_flat.norm() > 0.5) {
      heading_ = x_flat.normalized();
      heading_set_ = true;
    }
  }
  if (params_.hold_heading && heading_set_) {
    // The whole orientation: z down and x along the heading. Pointing down alone left the yaw
    // to drift with every joint the limits clamped (ball seeds 1 and 3: the palm
    // turned 90-180 degrees away from the front plate, so the slide went sideways or backward).
    Eigen::Matrix3d goal;
    goal.col(0) = heading_;
    goal.col(2) = z_goal;
    goal.col(1) = z_goal.cross(heading_);
    twist.tail<3>() = params_.orientation_gain * rotationVector(goal * R.transpose());
  } else {
    twist.tail<3>() = params_.orientation_gain * z_tool.cross(z_goal);
  }

  Eigen::Vector3d ball;
  const bool fresh = balls && now - balls->time <= params_.detection_timeout;
  // once per tick: the memory and the choice of target read the same centres
  const std::vector<Eigen::Vector3d> seen =
      fresh ? ballCentresInBase(state, *balls, camera, params_.ball_radius)
            : std::vector<Eigen::Vector3d>();
  // Only looking down: during the oblique approach the MAP can flicker to top_down, and balls
  // remembered from there sent the hand to look from places the approach then had to undo (ball
  // seed 2: the first ball out 31 s later than without the memory).
  const bool looking_down = state.camera.linear().col(2).z() <= -std::cos(params_.seen_max_tilt);
  if (params_.seen_memory > 0.0 && looking_down) rememberSeen(seen, now);
  if (closestOf(state, seen, now, &ball) &&
      (!remembers(now) || (ball - last_ball_).norm() <= params_.same_ball)) {
    if (!remembers(now)) guarded_on_target_ = 0.0;  // a new target
    have_ball_ = seen_a_ball_ = true;
    last_ball_ = ball;
    last_seen_ = now;
  }
  const double dt = std::isfinite(last_tick_) ? std::clamp(now - last_tick_, 0.0, 0.1) : 0.0;
  last_tick_ = now;
  const bool guarded = wrench.head<3>().norm() > params_.force_guard;
  out.error_norm = NAN;
  if (remembers(now)) {
    sweeping_ = false;  // a later loss sweeps around the ball then lost
    const Eigen::Vector2d error_xy =
        (last_ball_ + R * cmd_.target_offset - state.tool.translation()).head<2>();
    twist.head<2>() = cappedXy(error_xy);
    out.error_norm = error_xy.norm();  // m, horizontal
    if (out.error_norm <= params_.descend_within) {
      if (!guarded) twist[2] = -cmd_.speed;
      if (guarded) guarded_on_target_ += dt;
      if (guarded_on_target_ >= params_.blocked_after) {
        // Pressed for this long over the target without the supervisor switching to a contact
        // state: the hand cannot get there (ball seed 1: 40-58 N on the cabinet for 50 s).
        blocked_.erase(std::remove_if(blocked_.begin(), blocked_.end(),
                                      [&](const BlockedBall& b) {
                                        return now - b.since > params_.blocked_memory;
                                      }),
                       blocked_.end());
        blocked_.push_back({last_ball_, now});
        have_ball_ = false;
        guarded_on_target_ = 0.0;
      }
    } else {
      // Off target: go to the approach height above the ball, so the horizontal servo runs
      // where the arm reaches with the tool pointing down (not at the start pose's height), and
      // above the other balls and the drawer's walls. Low in the drawer and farther than
      // 2 descend_within off, rise first (no horizontal motion): sweeping there drags the
      // fingers through the balls, and a brief switch here from the slide must not pull the hand
      // back along the floor.
      const double height = state.tool.translation().z() - last_ball_.z();
      double v_z =
          std::clamp(params_.xy_gain * (params_.approach_height - height), -cmd_.speed, cmd_.speed);
      if (guarded) v_z = std::max(v_z, 0.0);
      twist[2] = v_z;
      const bool low = height < params_.approach_height - params_.approach_band;
      if (low && out.error_norm > 2.0 * params_.descend_within) twist.head<2>().setZero();
    }
  } else if (seen_a_ball_) {
    // Lost or given up: up to search_height above the last ball, where the camera sees more of
    // the drawer floor (low by the cabinet it saw only the blocked ball, and stayed there; at
    // approach_height over a ball just behind the hand it saw none, and stayed there). Rising
    // only: a ball seen on the way is servoed on again from the branch above.
    const double height = state.tool.translation().z() - last_ball_.z();
    twist[2] = std::clamp(params_.xy_gain * (params_.search_height - height), 0.0, cmd_.speed);
    // And with a ball remembered elsewhere (not blocked), go and look there from search_height,
    // aimed as for the grasp: a detection on the way or there is servoed on from the branch
    // above; one looked at for looked_for with nothing in view is forgotten. Nearest first.
    const Eigen::Vector3d aim = state.tool.translation() - R * cmd_.target_offset;
    std::size_t look = seen_.size();  // none
    double look_distance = INFINITY;
    for (std::size_t i = 0; i < seen_.size(); ++i) {
      const double d = (seen_[i].p_base - aim).head<2>().norm();
      if (d < look_distance && !isBlocked(seen_[i].p_base, now)) {
        look = i;
        look_distance = d;
      }
    }
    if (look < seen_.size()) {
      SeenBall& look_at = seen_[look];
      const Eigen::Vector2d error_xy = (look_at.p_base - aim).head<2>();
      const double over = state.tool.translation().z() - look_at.p_base.z();
      twist[2] =
          std::clamp(params_.xy_gain * (params_.search_height - over), -cmd_.speed, cmd_.speed);
      if (guarded) twist[2] = std::max(twist[2], 0.0);
      // low in the drawer, rise before moving sideways (as off target above)
      const bool low = over < params_.approach_height - params_.approach_band;
      if (!low) twist.head<2>() = cappedXy(error_xy);
      if (error_xy.norm() <= params_.descend_within) look_at.looked += dt;
      if (look_at.looked >= params_.looked_for)
        seen_.erase(seen_.begin() + static_cast<std::ptrdiff_t>(look));
    } else if (sweepWaypoints() > 0) {
      // Nothing left to look at: sweep along the front plate, where the slide leaves the balls,
      // over the last ball's place and to either side (a ball the hand nudged aside, one given
      // up and rolled off, one never in view). Without it the hand holds over the last ball's place
      // with none in view for 60-90 s (undisturbed ball seeds 2 and 3).
      if (!sweeping_) {
        sweeping_ = true;
        sweep_centre_ = last_ball_;
        sweep_waypoint_ = 0;
        sweep_looked_ = 0.0;
      }
      Eigen::Vector3d facing = heading_set_ ? heading_ : Eigen::Vector3d(R.col(0));
      facing.z() = 0.0;
      const Eigen::Vector3d along =
          facing.norm() > 1e-3 ? z_goal.cross(facing.normalized()) : Eigen::Vector3d::UnitY();
      const Eigen::Vector3d waypoint = sweep_centre_ + sweepOffset(sweep_waypoint_) * along;
      const Eigen::Vector2d error_xy = (waypoint - aim).head<2>();
      const double over = state.tool.translation().z() - sweep_centre_.z();
      twist[2] =
          std::clamp(params_.xy_gain * (params_.search_height - over), -cmd_.speed, cmd_.speed);
      if (guarded) twist[2] = std::max(twist[2], 0.0);
      const bool low = over < params_.approach_height - params_.approach_band;
      if (!low) twist.head<2>() = cappedXy(error_xy);
      if (error_xy.norm() <= params_.descend_within) sweep_looked_ += dt;
      if (sweep_looked_ >= params_.looked_for) {
        sweep_waypoint_ = (sweep_waypoint_ + 1) % sweepWaypoints();
        sweep_looked_ = 0.0;
      }
    }
  } else if (params_.search_forward > 0.0) {
    // No ball seen yet. The supervisor can read the view as top-down before the camera looks
    // into the drawer (ball seed 1: the approach views ended 0.25 m short of the
    // balls, which the front plate hid; turned down, the camera saw the floor in front of the
    // drawer for 115 s). Move horizontally along where the camera looked when this began, at
    // most search_forward, without descending.
    if (!search_started_) {
      search_started_ = true;
      search_start_ = state.tool.translation();
      Eigen::Vector3d look = state.camera.linear().col(2);
      look.z() = 0.0;
      // a camera within ~15 degrees of looking straight down gives no direction to go
      search_direction_ = look.norm() > 0.25 ? look.normalized() : Eigen::Vector3d::Zero();
    }
    const double travelled =
        (state.tool.translation() - search_start_).head<2>().dot(search_direction_.head<2>());
    if (travelled < params_.search_forward)
      twist.head<2>() = std::min(cmd_.speed, params_.max_xy_speed) * search_direction_.head<2>();
  }
  if (guarded) {
    // Yield to the contact: move along the environment's force on the tool (base frame).
    const Eigen::Vector3d f = R * wrench.head<3>();
    const double excess = f.norm() - params_.force_guard;
    twist.head<3>() += std::min(impedance_.force_gain * excess, cmd_.speed) * f.normalized();
  }
  // Force-servoed axes are tool-frame components: replace those.
  Vector6d tool_twist;
  tool_twist.head<3>() = R.transpose() * twist.head<3>();
  tool_twist.tail<3>() = R.transpose() * twist.tail<3>();
  for (int i = 0; i < 6; ++i) {
    if (!cmd_.wrench_servo_axes[i]) continue;
    tool_twist[i] = (i < 3 ? impedance_.force_gain : impedance_.torque_gain) *
                    (wrench[i] - cmd_.desired_wrench[i]);
  }
  out.twist = toBaseAxes(R, tool_twist);
  return out;
}

}  // namespace obs_controllers
