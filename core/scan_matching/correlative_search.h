#pragma once
// The brute-force correlative search over a small window (local matching, odometry-seeded).
#include "common/parallel.h"
#include "core/scan_matching/likelihood_field.h"
#include "core/scan_matching/points.h"
#include "types/pose2.h"

namespace strata::scan_matching {

struct SearchWindow {
  double linear_m = 0.2;          // half-width of the square of translations searched
  double angular_rad = 0.1;       // half-width of the yaw interval searched
  double angular_step_rad = 0.0;  // 0: from the scan's extent (one cell at the farthest point)
};

struct MatchResult {
  Pose2 pose;          // map_from_base
  double score = 0.0;  // mean field value
  bool found = false;
};

// Exhaustive search on the window around `initial`; translations on the field's cells. The
// score is discounted by exp(-(translation_penalty * |dt|^2 + rotation_penalty * dyaw^2)) so that
// flat scores keep the prior. Ties keep the first candidate (deterministic).
MatchResult BruteForceMatch(const LikelihoodField& field, const Points& points_base,
                            const Pose2& initial, const SearchWindow& window,
                            double translation_penalty = 0.0, double rotation_penalty = 0.0);
// The same search with the rotations shared among the pool's threads (same result).
MatchResult BruteForceMatch(const LikelihoodField& field, const Points& points_base,
                            const Pose2& initial, const SearchWindow& window,
                            double translation_penalty, double rotation_penalty, WorkerPool* pool);

// The rotation step of a search: `requested` if positive, else the angle that moves the
// farthest point by one cell of `resolution_m`.
double AngularStep(const Points& points, double resolution_m, double requested);

}  // namespace strata::scan_matching
