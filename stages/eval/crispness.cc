// Grid crispness: how far the scans' end points, placed by the optimised poses, fall from the
// walls of the final grid. A sharp map (consistent poses) puts almost every return on an occupied
// cell; a blurred one (drift, doubled walls) spreads returns off them.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "stages/eval/eval.h"

namespace strata::eval {

CrispnessResult ComputeCrispness(const grid::OccupancyGrid& grid,
                                 const trajectory::Trajectory& map_from_base,
                                 const std::vector<log::LaserScan>& scans,
                                 const log::LaserCalibration& laser,
                                 const CrispnessOptions& options) {
  if (map_from_base.size() != scans.size()) {
    throw Error("crispness: the trajectory has " + std::to_string(map_from_base.size()) +
                " poses for " + std::to_string(scans.size()) +
                " scans (expected one pose per scan, as rasterize's trajectory.tum)");
  }
  // Distance of every cell to the nearest occupied cell, in cells (exact Euclidean transform).
  cv::Mat not_occupied(grid.height, grid.width, CV_8UC1);
  size_t occupied = 0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const bool occ = grid.at(x, y) >= grid::kSaveOccupiedCell;
      occupied += occ;
      not_occupied.at<uint8_t>(y, x) = occ ? 0 : 255;
    }
  }
  if (occupied == 0) throw Error("crispness: the grid has no occupied cell");
  cv::Mat distance;
  cv::distanceTransform(not_occupied, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);

  CrispnessResult r;
  r.scans = scans.size();
  r.resolution_m = grid.resolution_m;
  r.occupied_cells = occupied;
  std::vector<double> d;
  const double max_range = std::min(laser.range_max_m, options.max_range_m);
  for (size_t i = 0; i < scans.size(); ++i) {
    if (std::abs(map_from_base[i].stamp - scans[i].stamp) > 1e-4) {
      throw Error("crispness: pose " + std::to_string(i) + " has stamp " +
                  std::to_string(map_from_base[i].stamp) + ", its scan " +
                  std::to_string(scans[i].stamp));
    }
    const Eigen::Isometry3d& p = map_from_base[i].pose;
    const double yaw = std::atan2(p.linear()(1, 0), p.linear()(0, 0)) + laser.base_from_laser.yaw;
    const Eigen::Vector2d origin =
        p.translation().head<2>() +
        Eigen::Rotation2Dd(std::atan2(p.linear()(1, 0), p.linear()(0, 0))) *
            Eigen::Vector2d(laser.base_from_laser.x, laser.base_from_laser.y);
    for (size_t k = 0; k < scans[i].ranges.size(); ++k) {
      const double range = scans[i].ranges[k];
      if (!std::isfinite(range) || range < laser.range_min_m || range >= max_range) continue;
      const double a =
          yaw + laser.angle_min_rad + static_cast<double>(k) * laser.angle_increment_rad;
      const Eigen::Vector2d end = origin + range * Eigen::Vector2d(std::cos(a), std::sin(a));
      const Eigen::Vector2d cell = (end - grid.origin_m) / grid.resolution_m;
      const int x = static_cast<int>(std::floor(cell.x()));
      const int y = static_cast<int>(std::floor(cell.y()));
      if (x < 0 || y < 0 || x >= grid.width || y >= grid.height) {
        ++r.outside;
        continue;
      }
      d.push_back(distance.at<float>(y, x));
    }
  }
  if (d.empty()) throw Error("crispness: no scan end point falls inside the grid");
  r.points = d.size();
  r.on_occupied = static_cast<size_t>(std::count(d.begin(), d.end(), 0.0));
  r.distance_cells = Stats(d);
  return r;
}

Json ToJson(const CrispnessResult& r) {
  return {{"format", kMetricsFormat},
          {"version", kMetricsVersion},
          {"metric", "crispness"},
          {"scans", r.scans},
          {"points", r.points},
          {"outside_grid", r.outside},
          {"occupied_cells", r.occupied_cells},
          {"resolution_m", r.resolution_m},
          {"on_occupied_share", r.points ? static_cast<double>(r.on_occupied) / r.points : 0.0},
          {"median_distance_cells", r.distance_cells.median},
          {"distance_cells", ToJson(r.distance_cells)}};
}

}  // namespace strata::eval
