#include "stages/import/import.h"

#include <algorithm>

#include "common/error.h"
#include "stages/import/import_util.h"

namespace strata::import {

Eigen::Isometry3d Pose3FromPose2(const Pose2& p) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
  return pose;
}

void CheckChoice(const std::string& value, const std::vector<std::string>& allowed,
                 const char* option) {
  if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : "|") + a;
    throw UsageError(std::string(option) + " must be one of " + list + ", not '" + value + "'");
  }
}

void Run(const Options& options, const std::string& tool) {
  if (options.source == "bag" && options.bag.list) {
    ImportBag(options, tool);
    return;
  }
  if (options.out.empty()) throw UsageError("--out is required");
  if (options.source == "carmen") {
    ImportCarmen(options, tool);
  } else if (options.source == "tum") {
    ImportTum(options, tool);
  } else if (options.source == "icl") {
    ImportIcl(options, tool);
  } else if (options.source == "g2o" || options.source == "toro") {
    ImportGraph(options, tool);
  } else if (options.source == "cut") {
    CutLog(options, tool);
  } else if (options.source == "bag") {
    ImportBag(options, tool);
  } else {
    throw UsageError("unknown source '" + options.source +
                     "' (carmen, tum, icl, g2o, toro, bag or cut)");
  }
}

}  // namespace strata::import
