// strata-eval crispness on a grid and scans whose distances are known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "stages/eval/eval.h"
#include "tests/support/testing.h"

namespace strata::eval {
namespace {

// A 100 x 100 grid of 0.05 m cells, free but for the occupied column x = 60 (a wall at
// x = 3.00..3.05 m from the origin).
grid::OccupancyGrid Wall() {
  grid::OccupancyGrid g;
  g.resolution_m = 0.05;
  g.width = g.height = 100;
  g.cells.assign(100 * 100, 0);
  for (int y = 0; y < 100; ++y) g.at(60, y) = 100;
  return g;
}

log::LaserCalibration Laser() {
  log::LaserCalibration l;
  l.beam_count = 3;
  l.angle_min_rad = 0.0;
  l.angle_increment_rad = 0.0;  // three beams straight ahead
  l.range_min_m = 0.1;
  l.range_max_m = 10.0;
  return l;
}

trajectory::StampedPose At(double stamp, double x, double y) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(x, y, 0);
  return {stamp, p};
}

TEST(Crispness, MedianCellDistanceOfEndPointsToTheWall) {
  // From (1.0, 2.5): returns at 2.025 m (on the wall cell), 1.925 m (two cells before it) and
  // 1.725 m (six cells before it); one no-return beam and one beyond the grid are not scored.
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<log::LaserScan> scans = {{1.0, {2.025f, 1.925f, 1.725f}},
                                       {2.0, {2.025f, inf, 9.0f}}};
  const trajectory::Trajectory poses = {At(1.0, 1.0, 2.5), At(2.0, 1.0, 2.5)};
  const CrispnessResult r = ComputeCrispness(Wall(), poses, scans, Laser());
  EXPECT_EQ(r.points, 4u);
  EXPECT_EQ(r.outside, 1u);
  EXPECT_EQ(r.on_occupied, 2u);
  EXPECT_DOUBLE_EQ(r.distance_cells.median, 1.0);  // median of 0, 0, 2, 6
  EXPECT_DOUBLE_EQ(r.distance_cells.max, 6.0);
  // Shifting the poses by 2 cells moves every return off the wall.
  const trajectory::Trajectory shifted = {At(1.0, 0.9, 2.5), At(2.0, 0.9, 2.5)};
  EXPECT_DOUBLE_EQ(ComputeCrispness(Wall(), shifted, scans, Laser()).distance_cells.median, 3.0);
}

TEST(Crispness, PosesThatDoNotMatchTheScansAreAnError) {
  std::vector<log::LaserScan> scans = {{1.0, {2.0f, 2.0f, 2.0f}}};
  EXPECT_NE(testing::ErrorMessage([&] {
              ComputeCrispness(Wall(), {At(1.5, 1.0, 2.5)}, scans, Laser());
            }).find("pose 0 has stamp"),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessage([&] { ComputeCrispness(Wall(), {}, scans, Laser()); })
                .find("0 poses for 1 scans"),
            std::string::npos);
}

}  // namespace
}  // namespace strata::eval
