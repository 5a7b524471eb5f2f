#include "controller_reconfigure.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace online_behavior_selection {
namespace {

namespace oc = obs_controllers;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// A cap as a limit: with zero_is_off, 0 means none.
double asLimit(const LiveParam& live, double v) {
  return live.zero_is_off && v == 0.0 ? std::numeric_limits<double>::infinity() : v;
}

// The member of CoreParams a live parameter sets.
#define OBS_FIELD(expr) [](oc::CoreParams& p) -> double& { return expr; }

}  // namespace

const std::vector<LiveParam>& liveParams() {
  static const std::vector<LiveParam> params = {
      {"max_joint_velocity", "max_joint_velocity", &ControllerConfig::max_joint_velocity,
       OBS_FIELD(p.safety.max_joint_velocity), true},
      {"max_linear_speed", "max_linear_speed", &ControllerConfig::max_linear_speed,
       OBS_FIELD(p.safety.max_linear_speed), true},
      {"max_angular_speed", "max_angular_speed", &ControllerConfig::max_angular_speed,
       OBS_FIELD(p.safety.max_angular_speed), true},
      {"max_contact_force", "max_contact_force", &ControllerConfig::max_contact_force,
       OBS_FIELD(p.safety.max_contact_force), true, true},
      {"max_joint_acceleration", "max_joint_acceleration",
       &ControllerConfig::max_joint_acceleration, OBS_FIELD(p.safety.max_joint_acceleration), true,
       true},
      {"force_backoff_speed", "force_backoff_speed", &ControllerConfig::force_backoff_speed,
       OBS_FIELD(p.safety.force_backoff_speed)},
      {"impedance_default_stiffness_x", "impedance/default_stiffness[0]",
       &ControllerConfig::impedance_default_stiffness_x,
       OBS_FIELD(p.impedance.default_stiffness[0])},
      {"impedance_default_stiffness_y", "impedance/default_stiffness[1]",
       &ControllerConfig::impedance_default_stiffness_y,
       OBS_FIELD(p.impedance.default_stiffness[1])},
      {"impedance_default_stiffness_z", "impedance/default_stiffness[2]",
       &ControllerConfig::impedance_default_stiffness_z,
       OBS_FIELD(p.impedance.default_stiffness[2])},
      {"impedance_default_stiffness_rx", "impedance/default_stiffness[3]",
       &ControllerConfig::impedance_default_stiffness_rx,
       OBS_FIELD(p.impedance.default_stiffness[3])},
      {"impedance_default_stiffness_ry", "impedance/default_stiffness[4]",
       &ControllerConfig::impedance_default_stiffness_ry,
       OBS_FIELD(p.impedance.default_stiffness[4])},
      {"impedance_default_stiffness_rz", "impedance/default_stiffness[5]",
       &ControllerConfig::impedance_default_stiffness_rz,
       OBS_FIELD(p.impedance.default_stiffness[5])},
      {"impedance_linear_damping", "impedance/linear_damping",
       &ControllerConfig::impedance_linear_damping, OBS_FIELD(p.impedance.linear_damping)},
      {"impedance_angular_damping", "impedance/angular_damping",
       &ControllerConfig::impedance_angular_damping, OBS_FIELD(p.impedance.angular_damping)},
      {"impedance_force_gain", "impedance/force_gain", &ControllerConfig::impedance_force_gain,
       OBS_FIELD(p.impedance.force_gain)},
      {"impedance_torque_gain", "impedance/torque_gain", &ControllerConfig::impedance_torque_gain,
       OBS_FIELD(p.impedance.torque_gain)},
      {"impedance_force_deadband", "impedance/force_deadband",
       &ControllerConfig::impedance_force_deadband, OBS_FIELD(p.impedance.force_deadband)},
      {"impedance_torque_deadband", "impedance/torque_deadband",
       &ControllerConfig::impedance_torque_deadband, OBS_FIELD(p.impedance.torque_deadband)},
      {"impedance_contact_center_gain", "impedance/contact_center_gain",
       &ControllerConfig::impedance_contact_center_gain,
       OBS_FIELD(p.impedance.contact_center_gain)},
      {"impedance_contact_center_min_force", "impedance/contact_center_min_force",
       &ControllerConfig::impedance_contact_center_min_force,
       OBS_FIELD(p.impedance.contact_center_min_force)},
      {"impedance_contact_center_max_speed", "impedance/contact_center_max_speed",
       &ControllerConfig::impedance_contact_center_max_speed,
       OBS_FIELD(p.impedance.contact_center_max_speed)},
      {"ball_servo_xy_gain", "ball_servo/xy_gain", &ControllerConfig::ball_servo_xy_gain,
       OBS_FIELD(p.ball.xy_gain)},
      {"ball_servo_orientation_gain", "ball_servo/orientation_gain",
       &ControllerConfig::ball_servo_orientation_gain, OBS_FIELD(p.ball.orientation_gain)},
      {"ball_servo_max_xy_speed", "ball_servo/max_xy_speed",
       &ControllerConfig::ball_servo_max_xy_speed, OBS_FIELD(p.ball.max_xy_speed)},
      {"ball_servo_force_guard", "ball_servo/force_guard",
       &ControllerConfig::ball_servo_force_guard, OBS_FIELD(p.ball.force_guard)},
      {"ibvs_default_gain", "ibvs/default_gain", &ControllerConfig::ibvs_default_gain,
       OBS_FIELD(p.ibvs.default_gain)},
      {"ibvs_law_damping", "ibvs/law_damping", &ControllerConfig::ibvs_law_damping,
       OBS_FIELD(p.ibvs.law_damping)},
      {"ibvs_twist_time_constant", "ibvs/twist_time_constant",
       &ControllerConfig::ibvs_twist_time_constant, OBS_FIELD(p.ibvs.twist_time_constant)},
      {"ibvs_max_joint_acceleration", "ibvs/max_joint_acceleration",
       &ControllerConfig::ibvs_max_joint_acceleration, OBS_FIELD(p.ibvs.max_joint_acceleration)},
  };
  return params;
}

ControllerConfig toConfig(const oc::CoreParams& p, ControllerConfig base) {
  oc::CoreParams copy = p;  // the accessors take a mutable CoreParams
  for (const LiveParam& live : liveParams()) base.*live.member = live.field(copy);
  return base;
}

ReconfigureOutcome checkReconfigure(const oc::CoreParams& current, const oc::SafetyParams& hard,
                                    const ControllerConfig& request) {
  ReconfigureOutcome out;
  out.params = current;
  oc::CoreParams wanted = current;
  oc::CoreParams limits;
  limits.safety = hard;
  std::string changes;
  for (const LiveParam& live : liveParams()) {
    const double value = request.*live.member;
    const double before = live.field(wanted);
    // (NaN is left to validateParams, whose message says what is wrong with it)
    if (live.cap && !std::isnan(value) &&
        asLimit(live, value) > asLimit(live, live.field(limits))) {
      const double start = live.field(limits);
      out.message = std::string(live.name) + " = " + num(value) +
                    (live.zero_is_off && value == 0.0 ? " (off)" : "") +
                    ": above its start-up value " + num(start) +
                    (live.zero_is_off && start == 0.0 ? " (off)" : "") +
                    ", the hard limit (caps may only be lowered while running)";
      return out;
    }
    if (value != before)
      changes += (changes.empty() ? "" : ", ") + std::string(live.name) + " " + num(before) +
                 " -> " + num(value);
    live.field(wanted) = value;
  }
  // The start-up validation, on every parameter; its message names the start-up key.
  if (std::string error = oc::validateParams(wanted); !error.empty()) {
    for (const LiveParam& live : liveParams()) {
      const std::string key = std::string(live.key) + " = ";
      if (error.compare(0, key.size(), key) == 0) {
        error = std::string(live.name) + error.substr(std::string(live.key).size());
        break;
      }
    }
    out.message = error;
    return out;
  }
  out.accepted = true;
  out.changed = !changes.empty();
  out.params = wanted;
  out.message = changes.empty() ? "no change" : changes;
  return out;
}

}  // namespace online_behavior_selection
