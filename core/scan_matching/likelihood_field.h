#pragma once
// A likelihood field (Olson 2009): each cell holds exp(-d^2 / (2 sigma^2)) of the distance d to
// the nearest scan point of a submap, so a scan that fits the submap scores near 1.
#include <vector>

#include <Eigen/Core>

#include "common/parallel.h"
#include "core/scan_matching/points.h"
#include "types/pose2.h"

namespace strata::scan_matching {

// A likelihood field over a rectangle of the plane. Cells are row-major, row 0 = lowest y; the
// value of a cell is taken at its centre.
class LikelihoodField {
 public:
  // Covers every point of `map_points` with a margin of `margin_m`.
  LikelihoodField(const Points& map_points, double resolution_m, double sigma_m, double margin_m);
  // Scans (map frame, points in beam order): consecutive points closer than `max_gap_m` are
  // joined by a segment, so surfaces seen at grazing angles stay continuous.
  LikelihoodField(const std::vector<Points>& scans, double resolution_m, double sigma_m,
                  double margin_m, double max_gap_m);
  // The same, the stamping shared among the pool's threads by bands of rows (same values: a
  // cell keeps the maximum of the kernels over it, whatever the order).
  LikelihoodField(const std::vector<Points>& scans, double resolution_m, double sigma_m,
                  double margin_m, double max_gap_m, WorkerPool* pool);
  double resolution_m() const { return resolution_m_; }
  const Eigen::Vector2d& origin_m() const { return origin_m_; }
  int width() const { return width_; }
  int height() const { return height_; }
  float at(int x, int y) const {
    return (x < 0 || y < 0 || x >= width_ || y >= height_) ? 0.0f : values_[size_t(y) * width_ + x];
  }
  const std::vector<float>& values() const { return values_; }
  // Adds a scan (map frame, beam order) to the field. Returns false, leaving the field
  // unchanged, when a point lies outside the field's rectangle (the caller rebuilds).
  bool Add(const Points& scan, double max_gap_m);
  // Cell coordinates (continuous, cell centres at integers) of a point.
  Eigen::Vector2d ToCell(const Eigen::Vector2d& p) const {
    return (p - origin_m_) / resolution_m_ - Eigen::Vector2d(0.5, 0.5);
  }

 private:
  void Init(const std::vector<Points>& scans, double sigma_m, double margin_m, double max_gap_m,
            WorkerPool* pool);
  // Stamps into rows [row_begin, row_end) only.
  void Stamp(const Eigen::Vector2d& p, int row_begin, int row_end);
  void StampScan(const Points& scan, double max_gap_m, int row_begin, int row_end);
  double resolution_m_;
  int radius_ = 0;
  // Kernels for kSubcells x kSubcells sub-cell positions of a point, (2 radius + 1)^2 each.
  static constexpr int kSubcells = 16;
  std::vector<float> kernels_;
  Eigen::Vector2d origin_m_;
  int width_ = 0;
  int height_ = 0;
  std::vector<float> values_;
};

// Mean field value of `points_base` placed at `map_from_base` (nearest cell), in [0, 1].
double Score(const LikelihoodField& field, const Points& points_base, const Pose2& map_from_base);
// Fraction of points whose field value is at least `hit_value`.
double HitRatio(const LikelihoodField& field, const Points& points_base, const Pose2& map_from_base,
                double hit_value = 0.5);

}  // namespace strata::scan_matching
