#pragma once
// 2D laser scan matching shared by strata-match and strata-loopclose:
//  - scan points in the base frame, voxel-filtered;
//  - a likelihood field (Olson 2009): each cell holds exp(-d^2 / (2 sigma^2)) of the distance d
//    to the nearest scan point of a submap, so a scan that fits the submap scores near 1;
//  - a brute-force correlative search over a small window (local matching, odometry-seeded);
//  - a multi-resolution branch-and-bound correlative search (Hess et al. 2016, section V.C, as
//    Cartographer's FastCorrelativeScanMatcher2D) for loop closures over large windows;
//  - a Ceres refinement on the bicubic-interpolated field, whose Gauss-Newton Hessian gives the
//    information matrix of the match and, through its eigenvalues, detects degenerate scans
//    (corridors) where the fit constrains one translation direction poorly.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/pose2.h"

namespace strata::scan_matching {

using Points = std::vector<Eigen::Vector2d>;

// Worker threads for the data-parallel loops of one match (the correlative search over
// rotations, the curvature's score evaluations, the field's stamping). Each loop is cut into one
// contiguous chunk per thread and every chunk writes only its own outputs, combined afterwards in
// chunk order: the results do not depend on the thread count. Unlike common/parallel.h's
// ParallelFor (threads started per call, for work items of milliseconds), the threads live as long
// as the pool: a match runs dozens of loops of tens of microseconds each.
class WorkerPool {
 public:
  explicit WorkerPool(int threads);  // threads <= 1: every loop runs on the calling thread
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs body(chunk, begin, end) over [0, n) cut into min(threads, n) contiguous chunks, chunk 0
  // on the calling thread; returns when every chunk is done.
  void For(int n, const std::function<void(int chunk, int begin, int end)>& body);

 private:
  void Work(int index);
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  // Written under mutex_ before generation_ is advanced; read by the workers after they see it.
  const std::function<void(int, int, int)>* body_ = nullptr;
  int n_ = 0;
  int chunks_ = 0;
  std::atomic<int64_t> generation_{0};  // one per loop
  std::atomic<int> pending_{0};         // worker chunks of the current loop not yet done
  std::atomic<bool> stop_{false};
};

// How beams become points (laser intrinsics and mount).
struct ScanGeometry {
  Pose2 base_from_laser;
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;  // readings at or beyond are "no return"
};

// Points (base frame) of the beams with range_min <= r < min(range_max, max_range_m).
Points ScanToPoints(const std::vector<float>& ranges, const ScanGeometry& geometry,
                    double max_range_m);
// Keeps the first point of each `cell_m` square (in input order): deterministic thinning.
Points VoxelFilter(const Points& points, double cell_m);
Points Transform(const Pose2& a_from_b, const Points& points_b);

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

// The precomputed multi-resolution stack of a field for branch and bound: level h holds, at
// each cell, the maximum of level 0 over the 2^h x 2^h block whose lower-left cell it is.
class MultiResolutionField {
 public:
  MultiResolutionField(const LikelihoodField& field, int depth);
  const LikelihoodField& base() const { return base_; }
  int depth() const { return static_cast<int>(levels_.size()); }
  // Value of level h at cell (x, y); cells outside are 0.
  float at(int level, int x, int y) const;
  // Level h as a padded row-major array: cell (x, y) at (y + pad) * padded_width + x + pad, for
  // 0 <= x + pad < padded_width and 0 <= y + pad < padded_height (0 elsewhere, as at()).
  const float* level_data(int level) const { return levels_[level].data(); }
  int pad() const { return pad_; }
  int padded_width() const { return padded_width_; }
  int padded_height() const { return padded_height_; }

 private:
  LikelihoodField base_;
  int pad_;  // low-side padding of every level, 2^(depth-1) - 1 cells
  int padded_width_ = 0;
  int padded_height_ = 0;
  std::vector<std::vector<float>> levels_;
};

struct BranchAndBoundStats {
  int64_t scored_candidates = 0;  // candidates whose bound or score was computed
};

// Finds the pose in the window with the best score >= min_score, exactly as an exhaustive
// search on the same discretisation would (bounds from the precomputed stack prune the rest).
MatchResult BranchAndBoundMatch(const MultiResolutionField& field, const Points& points_base,
                                const Pose2& center, const SearchWindow& window, double min_score,
                                BranchAndBoundStats* stats = nullptr);

struct RefineOptions {
  double translation_weight = 0.0;  // pull towards `prior`, per metre (Cartographer's)
  double rotation_weight = 0.0;     // pull towards `prior`, per radian
  int max_iterations = 20;
};

struct RefineResult {
  Pose2 pose;  // map_from_base
  // Curvature of the fit at the solution over (x, y, yaw), map frame: -d2S/dpose2 of the summed
  // bicubic field value S. Each point on a surface contributes about n n^T / sigma^2 (n its
  // surface normal), the information of a point-to-line fit with noise sigma; points off any
  // surface contribute nothing. (J^T J of the residuals 1 - F is useless here: at the optimum
  // every point sits on a peak of F, where its gradient vanishes.)
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  double score = 0.0;  // mean bicubic field value at the solution
  int point_count = 0;
};

// Minimises sum_i (1 - F(map_from_base * p_i)) (F bicubic; residual sqrt(1 - F), which is
// proportional to the distance to the nearest surface near one and saturates far from it) plus
// the optional prior terms.
RefineResult Refine(const LikelihoodField& field, const Points& points_base, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options);
// The same with the curvature's score evaluations shared among the pool's threads (same result;
// the Ceres solve itself stays on one thread).
RefineResult Refine(const LikelihoodField& field, const Points& points_base, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options, WorkerPool* pool);

// Curvature of the fit (see RefineResult::hessian) by central differences of the bicubic score.
Eigen::Matrix3d ScoreHessian(const LikelihoodField& field, const Points& points_base,
                             const Pose2& map_from_base);
// The information of a match in the map frame (x, y, yaw): the fit's curvature times `scale`
// (scale < 1 accounts for the correlation between neighbouring beams), made positive definite.
Eigen::Matrix3d MatchInformation(const RefineResult& result, double scale);

struct Degeneracy {
  bool degenerate = false;
  double ratio = 1.0;                                    // smallest / largest eigenvalue (x, y)
  Eigen::Vector2d weak_axis = Eigen::Vector2d::UnitX();  // unit, map frame
};
// Degenerate when the translational block of the Hessian has eigenvalue ratio < min_ratio.
Degeneracy DetectDegeneracy(const Eigen::Matrix3d& hessian, double min_ratio);

// The information with nothing left along the weak translation axis `weak` (unit, same frame):
// used for degenerate fits, whose pose along that axis comes from elsewhere (odometry).
Eigen::Matrix3d WithoutWeakAxis(const Eigen::Matrix3d& information, const Eigen::Vector2d& weak);

// Rotates a map-frame information (x, y, yaw) into the frame of a pose with yaw `yaw_rad`.
Eigen::Matrix3d InformationInFrame(const Eigen::Matrix3d& map_information, double yaw_rad);

}  // namespace strata::scan_matching
