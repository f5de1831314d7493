#pragma once
// The laser loop closer's submaps: runs of consecutive keyframes whose scans, placed at their
// current poses in the frame of the middle keyframe (the anchor), make the likelihood field and
// the branch-and-bound stack that queries are matched against.
#include <cstddef>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/scan_matching/scan_matching.h"
#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "stages/loopclose/loopclose.h"

namespace strata::loopclose {

// The front end's keyframes in scan order, with their scans and trajectory length.
struct Keyframes {
  std::vector<const posegraph::Node*> nodes;  // sorted by id (= scan index)
  std::vector<scan_matching::Points> points;  // each one's scan, base frame
  std::vector<double> s;                      // trajectory length from the first node
};

// The graph's nodes with their scans; throws Error when a node is not a scan of the log.
Keyframes KeyframesOf(const posegraph::Graph& graph, const log::LaserCalibration& laser,
                      const std::vector<log::LaserScan>& scans, const LaserOptions& options);

struct Submap {
  std::vector<size_t> nodes;  // indices into the sorted node list
  size_t anchor = 0;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double extent_m = 0.0;  // largest distance of a node from the centre
  double s_first = 0.0, s_last = 0.0, s_anchor = 0.0;
};

std::vector<Submap> BuildSubmaps(const Keyframes& keyframes, const LaserOptions& options);

// The submap's likelihood field (anchor frame) and its multi-resolution stack.
std::unique_ptr<scan_matching::MultiResolutionField> BuildStack(const Keyframes& keyframes,
                                                                const Submap& submap,
                                                                const LaserOptions& options);

}  // namespace strata::loopclose
