// Which controller runs for which ControllerCommand.type (msg/ControllerCommand.msg): a factory
// per type code. The core builds one controller of every registered type and runs the one the
// command names; HOLD (0) is the core's own and never registered.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller.h"

namespace obs_controllers {

using ControllerFactory = std::function<std::unique_ptr<Controller>(const ControllerContext&)>;

class ControllerRegistry {
 public:
  struct Entry {
    int type;
    std::string name;  // the message constant's name, for logs
    ControllerFactory make;
  };

  // The built-in controllers: IBVS, BALL_SERVO, IMPEDANCE (controller_registry.cpp).
  static const ControllerRegistry& builtin();

  // False (nothing added) if type is HOLD, outside 0..255 (the message's uint8) or taken.
  bool add(int type, std::string name, ControllerFactory make);
  const Entry* find(int type) const;
  const std::vector<Entry>& entries() const { return entries_; }
  // "HOLD", the registered name, or "UNKNOWN".
  const char* name(int type) const;

 private:
  std::vector<Entry> entries_;
};

}  // namespace obs_controllers
