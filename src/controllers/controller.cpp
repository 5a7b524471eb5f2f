#include "online_behavior_selection/controllers/controller.h"

#include <sstream>

namespace obs_controllers {

std::string staleReasonText(const char* what, double seconds) {
  std::ostringstream s;
  s.precision(3);
  s << what << " stale (" << seconds << " s old)";
  return s.str();
}

}  // namespace obs_controllers
