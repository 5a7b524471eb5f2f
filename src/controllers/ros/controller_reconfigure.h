// The controller nodelet's live parameters (cfg/Controller.cfg): which start-up parameter each
// one is, and the check of a dynamic_reconfigure request. No ROS calls: the nodelet's server
// callback uses it, and test/unit/cpp/ros/test_controller_reconfigure.cpp tests it.
#pragma once

#include <string>
#include <vector>

#include "online_behavior_selection/ControllerConfig.h"
#include "online_behavior_selection/controllers/types.h"

namespace online_behavior_selection {

struct LiveParam {
  const char* name;  // in cfg/Controller.cfg
  const char* key;   // the start-up parameter, as validateParams names it
  double ControllerConfig::*member;
  double& (*field)(obs_controllers::CoreParams&);
  // A cap of the safety envelope: it may be lowered while running, never raised above the value
  // read at start-up (the hard limit).
  bool cap = false;
  // 0 turns the cap off: setting 0 raises it to no cap at all.
  bool zero_is_off = false;
};

// Every live parameter, in cfg/Controller.cfg's order.
const std::vector<LiveParam>& liveParams();

// The live parameters' values in p, over base (a server config: its other members kept).
ControllerConfig toConfig(const obs_controllers::CoreParams& p, ControllerConfig base);

struct ReconfigureOutcome {
  bool accepted = false;
  bool changed = false;  // accepted, and some value differs from current
  // Accepted: the changes, "name old -> new, ..." ("no change" if none). Refused: why, one line
  // starting with the parameter's name ("name = value: why").
  std::string message;
  obs_controllers::CoreParams params;  // accepted: the new parameters; refused: current
};

// A request checked as the start-up parameters are (validateParams on current with the request's
// live values), and each cap against its start-up value in hard.
ReconfigureOutcome checkReconfigure(const obs_controllers::CoreParams& current,
                                    const obs_controllers::SafetyParams& hard,
                                    const ControllerConfig& request);

}  // namespace online_behavior_selection
