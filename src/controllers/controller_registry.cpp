#include "online_behavior_selection/controllers/controller_registry.h"

#include "online_behavior_selection/controllers/ball_servo_controller.h"
#include "online_behavior_selection/controllers/ibvs_controller.h"
#include "online_behavior_selection/controllers/impedance_controller.h"

namespace obs_controllers {

const ControllerRegistry& ControllerRegistry::builtin() {
  // Registered here explicitly rather than by static objects in each controller's file: a static
  // library drops object files nothing refers to, and with them such registrations.
  static const ControllerRegistry registry = [] {
    ControllerRegistry r;
    r.add(kIbvs, "IBVS", [](const ControllerContext& c) {
      return std::make_unique<IbvsServoController>(c.params.ibvs, c.views);
    });
    r.add(kBallServo, "BALL_SERVO", [](const ControllerContext& c) {
      return std::make_unique<BallServoController>(c.params.ball, c.params.impedance);
    });
    r.add(kImpedance, "IMPEDANCE", [](const ControllerContext& c) {
      auto impedance = std::make_unique<ImpedanceController>(c.params.impedance);
      impedance->reconfigure(c.params);  // center_on_ball reads the ball servo's parameters
      return impedance;
    });
    return r;
  }();
  return registry;
}

bool ControllerRegistry::add(int type, std::string name, ControllerFactory make) {
  if (type == kHold || type < 0 || type > 255 || !make || find(type)) return false;
  entries_.push_back({type, std::move(name), std::move(make)});
  return true;
}

const ControllerRegistry::Entry* ControllerRegistry::find(int type) const {
  for (const Entry& e : entries_)
    if (e.type == type) return &e;
  return nullptr;
}

const char* ControllerRegistry::name(int type) const {
  if (type == kHold) return "HOLD";
  const Entry* e = find(type);
  return e ? e->name.c_str() : "UNKNOWN";
}

}  // namespace obs_controllers
