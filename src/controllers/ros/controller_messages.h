// The controller's input messages as the core's plain types (no checks: the core judges them).
#pragma once

#include "online_behavior_selection/BallDetections.h"
#include "online_behavior_selection/ControllerCommand.h"
#include "online_behavior_selection/controllers/types.h"

namespace online_behavior_selection {

inline obs_controllers::CommandSpec toCommandSpec(const ControllerCommand& msg) {
  obs_controllers::CommandSpec c;
  c.sequence = msg.sequence;
  c.state = msg.state;
  c.controller = msg.controller;
  c.type = msg.type;
  c.target_view = msg.target_view;
  c.servo_gain = msg.servo_gain;
  c.motion_direction << msg.motion_direction.x, msg.motion_direction.y, msg.motion_direction.z;
  c.speed = msg.speed;
  c.motion_delay = msg.motion_delay;
  c.target_offset << msg.target_offset.x, msg.target_offset.y, msg.target_offset.z;
  c.center_on_ball = msg.center_on_ball;
  c.center_on_contact = msg.center_on_contact;
  for (int i = 0; i < 6; ++i) {
    c.desired_wrench[i] = msg.desired_wrench[i];
    c.wrench_servo_axes[i] = msg.wrench_servo_axes[i];
    c.stiffness[i] = msg.stiffness[i];
  }
  c.hand_inflation = msg.hand_inflation;
  c.reason = msg.reason;
  return c;
}

// time: the set's time on the controller clock.
inline obs_controllers::BallDetectionSet toBallDetectionSet(const BallDetections& msg,
                                                            double time) {
  obs_controllers::BallDetectionSet set;
  set.time = time;
  for (const auto& b : msg.balls) {
    obs_controllers::BallObservation o;
    o.u = b.u;
    o.v = b.v;
    o.radius_px = b.radius_px;
    o.p_camera = Eigen::Vector3d(b.position.x, b.position.y, b.position.z);
    set.balls.push_back(o);
  }
  return set;
}

}  // namespace online_behavior_selection
