#include "core/scan_matching/likelihood_field.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "common/error.h"

namespace strata::scan_matching {

LikelihoodField::LikelihoodField(const Points& map_points, double resolution_m, double sigma_m,
                                 double margin_m)
    : resolution_m_(resolution_m) {
  Init({map_points}, sigma_m, margin_m, 0.0, nullptr);
}

LikelihoodField::LikelihoodField(const std::vector<Points>& scans, double resolution_m,
                                 double sigma_m, double margin_m, double max_gap_m)
    : resolution_m_(resolution_m) {
  Init(scans, sigma_m, margin_m, max_gap_m, nullptr);
}

LikelihoodField::LikelihoodField(const std::vector<Points>& scans, double resolution_m,
                                 double sigma_m, double margin_m, double max_gap_m,
                                 WorkerPool* pool)
    : resolution_m_(resolution_m) {
  Init(scans, sigma_m, margin_m, max_gap_m, pool);
}

void LikelihoodField::Init(const std::vector<Points>& scans, double sigma_m, double margin_m,
                           double max_gap_m, WorkerPool* pool) {
  if (!(resolution_m_ > 0) || !(sigma_m > 0)) {
    throw Error("likelihood field: bad resolution or sigma");
  }
  Eigen::Vector2d lo(0, 0), hi(0, 0);
  bool first = true;
  for (const Points& scan : scans) {
    for (const auto& p : scan) {
      if (first) lo = hi = p;
      first = false;
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  lo -= Eigen::Vector2d::Constant(margin_m);
  hi += Eigen::Vector2d::Constant(margin_m);
  // Align the origin to the resolution so fields of the same points agree cell for cell.
  origin_m_ = {std::floor(lo.x() / resolution_m_) * resolution_m_,
               std::floor(lo.y() / resolution_m_) * resolution_m_};
  width_ = static_cast<int>(std::ceil((hi.x() - origin_m_.x()) / resolution_m_)) + 1;
  height_ = static_cast<int>(std::ceil((hi.y() - origin_m_.y()) / resolution_m_)) + 1;
  if (int64_t{width_} * height_ > (int64_t{1} << 28)) {
    throw Error("likelihood field: " + std::to_string(width_) + " x " + std::to_string(height_) +
                " cells is too large (limit the scan range)");
  }
  values_.assign(static_cast<size_t>(width_) * height_, 0.0f);
  radius_ = static_cast<int>(std::ceil(3.0 * sigma_m / resolution_m_));
  const int side = 2 * radius_ + 1;
  const double inv_two_sigma2 = 1.0 / (2.0 * sigma_m * sigma_m);
  kernels_.resize(static_cast<size_t>(kSubcells) * kSubcells * side * side);
  for (int sy = 0; sy < kSubcells; ++sy) {
    for (int sx = 0; sx < kSubcells; ++sx) {
      // The point at sub-cell centre ((sx + 0.5) / S, (sy + 0.5) / S) of cell (0, 0).
      const double px = (sx + 0.5) / kSubcells, py = (sy + 0.5) / kSubcells;
      float* k = &kernels_[(static_cast<size_t>(sy) * kSubcells + sx) * side * side];
      for (int dy = -radius_; dy <= radius_; ++dy) {
        for (int dx = -radius_; dx <= radius_; ++dx) {
          const double ex = (dx + 0.5 - px) * resolution_m_, ey = (dy + 0.5 - py) * resolution_m_;
          k[(dy + radius_) * side + dx + radius_] =
              static_cast<float>(std::exp(-(ex * ex + ey * ey) * inv_two_sigma2));
        }
      }
    }
  }
  if (pool == nullptr || pool->threads() == 1) {
    for (const Points& scan : scans) StampScan(scan, max_gap_m, 0, height_);
    return;
  }
  // Bands of rows, one per thread: every thread walks every point and writes its own rows.
  pool->For(height_, [&](int, int begin, int end) {
    for (const Points& scan : scans) StampScan(scan, max_gap_m, begin, end);
  });
}

void LikelihoodField::StampScan(const Points& scan, double max_gap_m, int row_begin, int row_end) {
  const double step = resolution_m_;
  for (size_t i = 0; i < scan.size(); ++i) {
    Stamp(scan[i], row_begin, row_end);
    if (i + 1 == scan.size()) continue;
    const Eigen::Vector2d d = scan[i + 1] - scan[i];
    const double gap = d.norm();
    if (gap >= max_gap_m || gap <= step) continue;
    const int n = static_cast<int>(gap / step);
    for (int k = 1; k <= n; ++k) {
      Stamp(scan[i] + d * (k / static_cast<double>(n + 1)), row_begin, row_end);
    }
  }
}

bool LikelihoodField::Add(const Points& scan, double max_gap_m) {
  const double margin = (radius_ + 1) * resolution_m_;
  for (const auto& p : scan) {
    const Eigen::Vector2d c = p - origin_m_;
    if (c.x() < margin || c.y() < margin || c.x() > width_ * resolution_m_ - margin ||
        c.y() > height_ * resolution_m_ - margin) {
      return false;
    }
  }
  StampScan(scan, max_gap_m, 0, height_);
  return true;
}

void LikelihoodField::Stamp(const Eigen::Vector2d& p, int row_begin, int row_end) {
  const Eigen::Vector2d c = (p - origin_m_) / resolution_m_;
  const double fx = std::floor(c.x()), fy = std::floor(c.y());
  const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
  const int sx = std::min(kSubcells - 1, static_cast<int>((c.x() - fx) * kSubcells));
  const int sy = std::min(kSubcells - 1, static_cast<int>((c.y() - fy) * kSubcells));
  const int side = 2 * radius_ + 1;
  const float* k = &kernels_[(static_cast<size_t>(sy) * kSubcells + sx) * side * side];
  const int y0 = std::max(row_begin, cy - radius_), y1 = std::min(row_end - 1, cy + radius_);
  if (y0 > y1) return;
  const int x0 = std::max(0, cx - radius_), x1 = std::min(width_ - 1, cx + radius_);
  for (int y = y0; y <= y1; ++y) {
    const float* krow = k + (y - cy + radius_) * side + (x0 - cx + radius_);
    float* row = &values_[static_cast<size_t>(y) * width_ + x0];
    for (int x = 0; x <= x1 - x0; ++x) row[x] = std::max(row[x], krow[x]);
  }
}

double Score(const LikelihoodField& field, const Points& points_base, const Pose2& pose) {
  if (points_base.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : points_base) {
    const Eigen::Vector2d c = field.ToCell(pose * p);
    sum += field.at(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y())));
  }
  return sum / static_cast<double>(points_base.size());
}

double HitRatio(const LikelihoodField& field, const Points& points_base, const Pose2& pose,
                double hit_value) {
  if (points_base.empty()) return 0.0;
  int hits = 0;
  for (const auto& p : points_base) {
    const Eigen::Vector2d c = field.ToCell(pose * p);
    if (field.at(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y()))) >=
        hit_value) {
      ++hits;
    }
  }
  return static_cast<double>(hits) / static_cast<double>(points_base.size());
}

}  // namespace strata::scan_matching
