#include "core/scan_matching/branch_and_bound.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace strata::scan_matching {

namespace {

struct DiscreteScan {
  double yaw_offset = 0.0;
  std::vector<Eigen::Vector2i> cells;
};

std::vector<DiscreteScan> DiscretiseScans(const LikelihoodField& field, const Points& points,
                                          const Pose2& center, double angular_rad,
                                          double step_rad) {
  const int n = static_cast<int>(std::ceil(angular_rad / step_rad));
  std::vector<DiscreteScan> scans;
  scans.reserve(2 * n + 1);
  for (int k = -n; k <= n; ++k) {
    DiscreteScan s;
    s.yaw_offset = k * step_rad;
    const Pose2 pose{center.x, center.y, center.yaw + s.yaw_offset};
    s.cells.reserve(points.size());
    for (const auto& p : points) {
      const Eigen::Vector2d c = field.ToCell(pose * p);
      s.cells.emplace_back(static_cast<int>(std::lround(c.x())),
                           static_cast<int>(std::lround(c.y())));
    }
    scans.push_back(std::move(s));
  }
  return scans;
}

}  // namespace

MultiResolutionField::MultiResolutionField(const LikelihoodField& field, int depth) : base_(field) {
  depth = std::clamp(depth, 1, 12);
  pad_ = (1 << (depth - 1)) - 1;
  padded_width_ = field.width() + pad_;
  padded_height_ = field.height() + pad_;
  const size_t size = static_cast<size_t>(padded_width_) * padded_height_;
  levels_.resize(depth);
  levels_[0].assign(size, 0.0f);
  for (int y = 0; y < field.height(); ++y) {
    for (int x = 0; x < field.width(); ++x) {
      levels_[0][static_cast<size_t>(y + pad_) * padded_width_ + x + pad_] = field.at(x, y);
    }
  }
  for (int h = 1; h < depth; ++h) {
    const int s = 1 << (h - 1);
    const std::vector<float>& prev = levels_[h - 1];
    std::vector<float>& cur = levels_[h];
    cur.assign(size, 0.0f);
    auto get = [&](int px, int py) -> float {
      return (px >= padded_width_ || py >= padded_height_)
                 ? 0.0f
                 : prev[static_cast<size_t>(py) * padded_width_ + px];
    };
    for (int py = 0; py < padded_height_; ++py) {
      for (int px = 0; px < padded_width_; ++px) {
        cur[static_cast<size_t>(py) * padded_width_ + px] = std::max(
            std::max(get(px, py), get(px + s, py)), std::max(get(px, py + s), get(px + s, py + s)));
      }
    }
  }
}

float MultiResolutionField::at(int level, int x, int y) const {
  const int px = x + pad_, py = y + pad_;
  if (px < 0 || py < 0 || px >= padded_width_ || py >= padded_height_) return 0.0f;
  return levels_[level][static_cast<size_t>(py) * padded_width_ + px];
}

namespace {

struct Candidate {
  int scan = 0;  // index into the discretised scans
  int dx = 0;
  int dy = 0;
  double score = 0.0;
};

bool Better(const Candidate& a, const Candidate& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.scan != b.scan) return a.scan < b.scan;
  if (a.dy != b.dy) return a.dy < b.dy;
  return a.dx < b.dx;
}

}  // namespace

MatchResult BranchAndBoundMatch(const MultiResolutionField& mr, const Points& points,
                                const Pose2& center, const SearchWindow& window, double min_score,
                                BranchAndBoundStats* stats) {
  MatchResult result;
  result.pose = center;
  if (points.empty()) return result;
  const LikelihoodField& field = mr.base();
  const double step = AngularStep(points, field.resolution_m(), window.angular_step_rad);
  const std::vector<DiscreteScan> scans =
      DiscretiseScans(field, points, center, window.angular_rad, step);
  const int w = static_cast<int>(std::ceil(window.linear_m / field.resolution_m()));
  const double inv_n = 1.0 / static_cast<double>(points.size());
  int64_t scored = 0;
  // The sum of mr.at(level, cell + (dx, dy)) over the scan's cells, in the same order (the same
  // value), on the padded arrays directly: one unsigned comparison per axis for "outside".
  const int pad = mr.pad();
  const auto pw = static_cast<unsigned>(mr.padded_width());
  const auto ph = static_cast<unsigned>(mr.padded_height());
  auto score_at = [&](int level, const Candidate& c) {
    ++scored;
    const float* data = mr.level_data(level);
    const int ox = c.dx + pad, oy = c.dy + pad;
    double sum = 0.0;
    for (const auto& cell : scans[c.scan].cells) {
      const auto px = static_cast<unsigned>(cell.x() + ox);
      const auto py = static_cast<unsigned>(cell.y() + oy);
      if (px < pw && py < ph) sum += data[static_cast<size_t>(py) * pw + px];
    }
    return sum * inv_n;
  };
  const int top = mr.depth() - 1;
  const int top_step = 1 << top;
  std::vector<Candidate> candidates;
  for (int k = 0; k < static_cast<int>(scans.size()); ++k) {
    for (int dy = -w; dy <= w; dy += top_step) {
      for (int dx = -w; dx <= w; dx += top_step) {
        Candidate c{k, dx, dy, 0.0};
        c.score = score_at(top, c);
        candidates.push_back(c);
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), Better);
  Candidate best{0, 0, 0, min_score};
  bool found = false;
  // Depth-first: expand the most promising candidate first, prune by the bound.
  std::function<void(const std::vector<Candidate>&, int)> search =
      [&](const std::vector<Candidate>& level_candidates, int level) {
        for (const Candidate& c : level_candidates) {
          if (c.score <= best.score) break;  // sorted: no later candidate can do better
          if (level == 0) {
            best = c;
            found = true;
            continue;
          }
          const int half = 1 << (level - 1);
          std::vector<Candidate> children;
          children.reserve(4);
          for (int oy = 0; oy < 2; ++oy) {
            if (c.dy + oy * half > w) break;
            for (int ox = 0; ox < 2; ++ox) {
              if (c.dx + ox * half > w) break;
              Candidate child{c.scan, c.dx + ox * half, c.dy + oy * half, 0.0};
              child.score = score_at(level - 1, child);
              children.push_back(child);
            }
          }
          std::sort(children.begin(), children.end(), Better);
          search(children, level - 1);
        }
      };
  search(candidates, top);
  if (stats != nullptr) stats->scored_candidates = scored;
  if (!found) return result;
  const double res = field.resolution_m();
  result.found = true;
  result.score = best.score;
  result.pose = {center.x + best.dx * res, center.y + best.dy * res,
                 NormalizeAngle(center.yaw + scans[best.scan].yaw_offset)};
  return result;
}

}  // namespace strata::scan_matching
