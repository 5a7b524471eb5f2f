#include "online_behavior_selection/controllers/types.h"

#include <cmath>
#include <sstream>

namespace obs_controllers {
std::string formatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool sameSelection(const CommandSpec& a, const CommandSpec& b) {
  return a.sequence == b.sequence && a.type == b.type && a.controller == b.controller &&
         a.state == b.state && a.target_view == b.target_view;
}

std::string validateParams(const CoreParams& p) {
  // The declared ranges (cfg/controller_parameters.yaml), then what relates several entries.
  if (std::string error = parameters::checkCoreRanges(p); !error.empty()) return error;
  for (int i = 0; i < 3; ++i) {
    const double lo = p.safety.workspace_min[i], hi = p.safety.workspace_max[i];
    // NaN fails the comparison; +-inf are allowed (the default box is off)
    if (!(lo < hi))
      return "workspace/min[" + std::to_string(i) + "] = " + formatNumber(lo) +
             ": must be < workspace/max[" + std::to_string(i) + "] (" + formatNumber(hi) + ")";
  }
  return validateTracking(p.tracking, static_cast<int>(p.tracking.position_gain.size()));
}

std::string jointStateToChainOrder(const std::vector<std::string>& names,
                                   const std::vector<double>& positions,
                                   const std::vector<std::string>& chain_names,
                                   Eigen::VectorXd* q) {
  if (names.size() != positions.size())
    return std::to_string(names.size()) + " names but " + std::to_string(positions.size()) +
           " positions";
  q->resize(chain_names.size());
  for (size_t j = 0; j < chain_names.size(); ++j) {
    size_t i = 0;
    while (i < names.size() && names[i] != chain_names[j]) ++i;
    if (i == names.size()) return "joint '" + chain_names[j] + "' missing";
    if (!std::isfinite(positions[i])) return "joint '" + chain_names[j] + "' position not finite";
    (*q)[j] = positions[i];
  }
  return "";
}

}  // namespace obs_controllers
