#pragma once
// Issue 5 acceptance 4 on simulated logs: a fused cloud (formats/cloud, map frame) scored
// against the simulator's true world (stages/sim/scene.h: vertical prisms, the floor z = 0 and
// the ceiling). For every point: the distance to the nearest true surface (the boundary of a
// prism, the floor or the ceiling plane), and its true label — ground when that nearest surface
// is the floor, obstacle otherwise — against the label cloudfuse gave it.
#include <cstddef>
#include <filesystem>
#include <string>

#include <Eigen/Geometry>

#include "formats/cloud/cloud.h"
#include "stages/sim/world.h"

namespace strata::fullpipe {

struct LabelScore {
  size_t true_positive = 0, false_positive = 0, false_negative = 0;
  double precision() const;
  double recall() const;
};

struct CloudTruth {
  size_t points = 0;
  size_t within = 0;        // points within the tolerance of a true surface
  double within_share = 0;  // within / points
  double median_distance_m = 0;
  double p95_distance_m = 0;
  size_t labelled = 0;  // points labelled ground or obstacle (unknown ones left out)
  LabelScore ground, obstacle;
};

// Distance from `p` (map frame) to the nearest true surface of `world`; *floor_nearest says
// whether that surface is the floor.
double DistanceToSurface(const sim::World& world, const Eigen::Vector3d& p, bool* floor_nearest);

// `world_from_map` moves the cloud into the world frame: the SLAM map frame starts at the first
// estimated pose, so it is the SE(3) alignment of the estimated trajectory onto the true one
// (WorldFromMap).
CloudTruth ScoreCloud(const cloud::Cloud& cloud, const sim::World& world, double tolerance_m,
                      const Eigen::Isometry3d& world_from_map);

// The rigid alignment (Umeyama, as for the ATE) of an estimated trajectory onto the true one.
Eigen::Isometry3d WorldFromMap(const std::filesystem::path& estimate_tum,
                               const std::filesystem::path& truth_tum);

// The figures as one line of text (for test output and reports).
std::string Describe(const CloudTruth& t, double tolerance_m);

}  // namespace strata::fullpipe
