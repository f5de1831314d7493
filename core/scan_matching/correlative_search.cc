#include "core/scan_matching/correlative_search.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace strata::scan_matching {

double AngularStep(const Points& points, double resolution_m, double requested) {
  if (requested > 0) return requested;
  double max_range = 0.0;
  for (const auto& p : points) max_range = std::max(max_range, p.norm());
  if (max_range < resolution_m) return 0.05;
  const double c = 1.0 - resolution_m * resolution_m / (2.0 * max_range * max_range);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

namespace {

struct SearchBest {
  double value = -1.0;  // discounted score
  double score = 0.0;
  Pose2 pose;
  bool found = false;
};

// Rotations [begin, end) of the 2n + 1 offsets k · step (k = −n … n) of the exhaustive search:
// the first best candidate in (rotation, dy, dx) order.
void SearchRotations(const LikelihoodField& field, const Points& points, const Pose2& initial,
                     int n, double step, int w, double translation_penalty, double rotation_penalty,
                     int begin, int end, SearchBest* best) {
  const double inv_n = 1.0 / static_cast<double>(points.size());
  const double res = field.resolution_m();
  std::vector<Eigen::Vector2i> cells;
  cells.reserve(points.size());
  for (int r = begin; r < end; ++r) {
    const double yaw_offset = (r - n) * step;
    const Pose2 pose{initial.x, initial.y, initial.yaw + yaw_offset};
    cells.clear();
    for (const auto& p : points) {
      const Eigen::Vector2d c = field.ToCell(pose * p);
      cells.emplace_back(static_cast<int>(std::lround(c.x())),
                         static_cast<int>(std::lround(c.y())));
    }
    for (int dy = -w; dy <= w; ++dy) {
      for (int dx = -w; dx <= w; ++dx) {
        double sum = 0.0;
        for (const auto& c : cells) sum += field.at(c.x() + dx, c.y() + dy);
        const double score = sum * inv_n;
        const double t2 = (dx * dx + dy * dy) * res * res;
        const double value =
            score *
            std::exp(-(translation_penalty * t2 + rotation_penalty * yaw_offset * yaw_offset));
        if (value > best->value) {
          best->value = value;
          best->score = score;
          best->pose = {initial.x + dx * res, initial.y + dy * res,
                        NormalizeAngle(initial.yaw + yaw_offset)};
          best->found = true;
        }
      }
    }
  }
}

}  // namespace

MatchResult BruteForceMatch(const LikelihoodField& field, const Points& points,
                            const Pose2& initial, const SearchWindow& window,
                            double translation_penalty, double rotation_penalty) {
  return BruteForceMatch(field, points, initial, window, translation_penalty, rotation_penalty,
                         nullptr);
}

MatchResult BruteForceMatch(const LikelihoodField& field, const Points& points,
                            const Pose2& initial, const SearchWindow& window,
                            double translation_penalty, double rotation_penalty, WorkerPool* pool) {
  MatchResult result;
  result.pose = initial;
  if (points.empty()) return result;
  const double step = AngularStep(points, field.resolution_m(), window.angular_step_rad);
  const int n = static_cast<int>(std::ceil(window.angular_rad / step));
  const int w = static_cast<int>(std::ceil(window.linear_m / field.resolution_m()));
  const int rotations = 2 * n + 1;
  // One best per chunk of rotations, combined in chunk order keeping the first of equal values:
  // the candidate a single sequential pass keeps.
  std::vector<SearchBest> bests(pool != nullptr ? pool->threads() : 1);
  if (pool != nullptr) {
    pool->For(rotations, [&](int chunk, int begin, int end) {
      SearchRotations(field, points, initial, n, step, w, translation_penalty, rotation_penalty,
                      begin, end, &bests[chunk]);
    });
  } else {
    SearchRotations(field, points, initial, n, step, w, translation_penalty, rotation_penalty, 0,
                    rotations, &bests[0]);
  }
  SearchBest best;
  for (const SearchBest& b : bests) {
    if (b.found && b.value > best.value) best = b;
  }
  if (!best.found) return result;
  result.pose = best.pose;
  result.score = best.score;
  result.found = true;
  return result;
}

}  // namespace strata::scan_matching
