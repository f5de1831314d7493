#include "core/scan_matching/scan_matching.h"

#include <ceres/ceres.h>
#include <ceres/cubic_interpolation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <unordered_set>

#include <Eigen/Eigenvalues>

#include "common/error.h"

namespace strata::scan_matching {

Points ScanToPoints(const std::vector<float>& ranges, const ScanGeometry& g, double max_range_m) {
  Points points;
  points.reserve(ranges.size());
  const double limit = std::min(g.range_max_m, max_range_m);
  for (size_t i = 0; i < ranges.size(); ++i) {
    const double r = ranges[i];
    if (!(r >= g.range_min_m) || !(r < limit)) continue;
    const double a = g.angle_min_rad + g.angle_increment_rad * static_cast<double>(i);
    points.push_back(g.base_from_laser * Eigen::Vector2d(r * std::cos(a), r * std::sin(a)));
  }
  return points;
}

Points VoxelFilter(const Points& points, double cell_m) {
  Points out;
  out.reserve(points.size());
  std::unordered_set<uint64_t> seen;
  seen.reserve(points.size() * 2);
  for (const Eigen::Vector2d& p : points) {
    const auto ix = static_cast<int64_t>(std::floor(p.x() / cell_m));
    const auto iy = static_cast<int64_t>(std::floor(p.y() / cell_m));
    const uint64_t key = (static_cast<uint64_t>(ix) << 32) ^ static_cast<uint32_t>(iy);
    if (seen.insert(key).second) out.push_back(p);
  }
  return out;
}

Points Transform(const Pose2& a_from_b, const Points& points_b) {
  Points out;
  out.reserve(points_b.size());
  for (const auto& p : points_b) out.push_back(a_from_b * p);
  return out;
}

// ------------------------------------------------------------------------------ threads

namespace {

// A loop of one match takes tens of microseconds and a match runs several (the fit evaluates
// its residuals a few dozen times): a thread woken through the kernel takes about as long to
// start. So the threads first poll the shared counters for about kSpinNs (yielding the core
// to other processes between polls), then sleep on the condition variables.
constexpr int64_t kSpinNs = 100000;

template <typename Ready>
bool SpinUntil(const Ready& ready) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::nanoseconds(kSpinNs);
  for (int i = 0;; ++i) {
    if (ready()) return true;
    if ((i & 63) == 63) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::yield();
    }
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) {
  for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { Work(t); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  start_.notify_all();
  for (std::thread& w : workers_) w.join();
}

void WorkerPool::For(int n, const std::function<void(int, int, int)>& body) {
  if (n <= 0) return;
  const int chunks = std::min(n, threads());
  if (chunks == 1) {
    body(0, 0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    n_ = n;
    chunks_ = chunks;
    pending_.store(threads() - 1);  // every worker reports, with a chunk or without
    generation_.fetch_add(1);       // publishes the fields above to the polling workers
  }
  start_.notify_all();
  body(0, 0, n / chunks);
  if (!SpinUntil([this] { return pending_.load() == 0; })) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_.load() == 0; });
  }
}

void WorkerPool::Work(int index) {
  int64_t seen = 0;
  while (true) {
    auto ready = [&] { return stop_.load() || generation_.load() != seen; };
    if (!SpinUntil(ready)) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, ready);
    }
    if (stop_.load()) return;
    seen = generation_.load();
    const std::function<void(int, int, int)>* body = body_;
    const int n = n_, chunks = chunks_;
    if (index < chunks) {
      const int begin = static_cast<int>(int64_t{n} * index / chunks);
      const int end = static_cast<int>(int64_t{n} * (index + 1) / chunks);
      (*body)(index, begin, end);
    }
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);  // the waiter checks under the lock
      done_.notify_one();
    }
  }
}

// ------------------------------------------------------------------------------ field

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

namespace {

double AngularStep(const Points& points, double resolution_m, double requested) {
  if (requested > 0) return requested;
  double max_range = 0.0;
  for (const auto& p : points) max_range = std::max(max_range, p.norm());
  if (max_range < resolution_m) return 0.05;
  const double c = 1.0 - resolution_m * resolution_m / (2.0 * max_range * max_range);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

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

// --------------------------------------------------------------- multi-resolution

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

// ---------------------------------------------------------------------- refinement

namespace {

// The field as a ceres grid: row = y cell, column = x cell; 0 outside.
struct FieldGrid {
  enum { DATA_DIMENSION = 1 };
  explicit FieldGrid(const LikelihoodField& f) : field(f) {}
  void GetValue(int row, int col, double* value) const { *value = field.at(col, row); }
  const LikelihoodField& field;
};

// r_i = sqrt(1 - F(R(yaw) p_i + t)), F the bicubic interpolation of the field at cell coordinates
// ((x - origin_x) / res - 1/2, (y - origin_y) / res - 1/2).
// With a pool, the points are shared among its threads: each residual (and its derivatives) is
// computed alone and written to its own slot, so the values do not depend on the threads.
struct FieldCost {
  FieldCost(const ceres::BiCubicInterpolator<FieldGrid>& interpolator, const Points& points,
            const LikelihoodField& field, WorkerPool* pool)
      : interpolator(interpolator), points(points), field(field), pool(pool) {}
  template <typename T>
  bool operator()(const T* const pose, T* residuals) const {
    const T c = ceres::cos(pose[2]);
    const T s = ceres::sin(pose[2]);
    const int n = static_cast<int>(points.size());
    if (pool != nullptr && pool->threads() > 1) {
      pool->For(n, [&](int, int begin, int end) { Residuals(pose, c, s, begin, end, residuals); });
    } else {
      Residuals(pose, c, s, 0, n, residuals);
    }
    return true;
  }
  template <typename T>
  void Residuals(const T* const pose, const T& c, const T& s, int begin, int end,
                 T* residuals) const {
    const double inv_res = 1.0 / field.resolution_m();
    for (int i = begin; i < end; ++i) {
      const T x = c * points[i].x() - s * points[i].y() + pose[0];
      const T y = s * points[i].x() + c * points[i].y() + pose[1];
      const T col = (x - field.origin_m().x()) * inv_res - 0.5;
      const T row = (y - field.origin_m().y()) * inv_res - 0.5;
      T value;
      interpolator.Evaluate(row, col, &value);
      // sqrt(1 - F) ~ d / (sqrt(2) sigma) near a surface (a point-to-line residual, quadratic
      // cost) and saturates at 1 far from any (robust). The epsilon keeps the root smooth.
      T u = 1.0 - value;
      if (u < T(0.0)) u = T(0.0);
      residuals[i] = ceres::sqrt(u + 1e-4);
    }
  }
  const ceres::BiCubicInterpolator<FieldGrid>& interpolator;
  const Points& points;
  const LikelihoodField& field;
  WorkerPool* pool;
};

struct PriorCost {
  PriorCost(const Pose2& prior, double wt, double wr) : prior(prior), wt(wt), wr(wr) {}
  template <typename T>
  bool operator()(const T* const pose, T* r) const {
    r[0] = wt * (pose[0] - prior.x);
    r[1] = wt * (pose[1] - prior.y);
    // Angle difference wrapped to (-pi, pi] for values near the prior.
    T d = pose[2] - prior.yaw;
    const double two_pi = 2.0 * 3.14159265358979323846;
    while (d > T(3.14159265358979323846)) d -= two_pi;
    while (d < T(-3.14159265358979323846)) d += two_pi;
    r[2] = wr * d;
    return true;
  }
  Pose2 prior;
  double wt, wr;
};

double BicubicScore(const ceres::BiCubicInterpolator<FieldGrid>& interpolator,
                    const LikelihoodField& field, const Points& points, const double* pose) {
  const double c = std::cos(pose[2]), s = std::sin(pose[2]);
  const double inv_res = 1.0 / field.resolution_m();
  double sum = 0.0;
  for (const auto& p : points) {
    const double x = c * p.x() - s * p.y() + pose[0];
    const double y = s * p.x() + c * p.y() + pose[1];
    double v = 0.0;
    interpolator.Evaluate((y - field.origin_m().y()) * inv_res - 0.5,
                          (x - field.origin_m().x()) * inv_res - 0.5, &v);
    sum += v;
  }
  return sum;
}

}  // namespace

namespace {

// The curvature by central differences of the bicubic score (ScoreHessian): the 19 score
// evaluations (the centre, ±h on each axis, the four corners of each pair of axes) are shared
// among the pool's threads, each written to its own slot, then combined in one fixed order.
// `centre_sum`, when given, receives the summed score at `pose` (the centre evaluation).
Eigen::Matrix3d ScoreHessian(const ceres::BiCubicInterpolator<FieldGrid>& interpolator,
                             const LikelihoodField& field, const Points& points, const Pose2& pose,
                             WorkerPool* pool, double* centre_sum) {
  double mean_range = 0.0;
  for (const auto& p : points) mean_range += p.norm();
  mean_range = std::max(1.0, mean_range / points.size());
  const double ht = 0.4 * field.resolution_m();
  const double step[3] = {ht, ht, ht / mean_range};
  const double x0[3] = {pose.x, pose.y, pose.yaw};
  // Evaluation k moves axis i by di, then axis j by dj.
  struct Offset {
    int i;
    double di;
    int j;
    double dj;
  };
  std::vector<Offset> offsets;
  offsets.reserve(19);
  offsets.push_back({0, 0.0, 0, 0.0});  // the centre (unmoved)
  for (int i = 0; i < 3; ++i) {
    offsets.push_back({i, step[i], i, 0.0});
    offsets.push_back({i, -step[i], i, 0.0});
    for (int j = i + 1; j < 3; ++j) {
      offsets.push_back({i, step[i], j, step[j]});
      offsets.push_back({i, step[i], j, -step[j]});
      offsets.push_back({i, -step[i], j, step[j]});
      offsets.push_back({i, -step[i], j, -step[j]});
    }
  }
  std::vector<double> f(offsets.size());
  auto evaluate = [&](int, int begin, int end) {
    for (int k = begin; k < end; ++k) {
      double x[3] = {x0[0], x0[1], x0[2]};
      if (k > 0) {
        x[offsets[k].i] += offsets[k].di;
        x[offsets[k].j] += offsets[k].dj;
      }
      f[k] = BicubicScore(interpolator, field, points, x);
    }
  };
  if (pool != nullptr) {
    pool->For(static_cast<int>(offsets.size()), evaluate);
  } else {
    evaluate(0, 0, static_cast<int>(offsets.size()));
  }
  const double f0 = f[0];
  if (centre_sum != nullptr) *centre_sum = f0;
  Eigen::Matrix3d h;
  int k = 1;
  for (int i = 0; i < 3; ++i) {
    h(i, i) = (f[k] - 2 * f0 + f[k + 1]) / (step[i] * step[i]);
    k += 2;
    for (int j = i + 1; j < 3; ++j) {
      h(i, j) = h(j, i) = (f[k] - f[k + 1] - f[k + 2] + f[k + 3]) / (4 * step[i] * step[j]);
      k += 4;
    }
  }
  // Information = minus the curvature of the summed score, projected onto the PSD cone.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(-h);
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

RefineResult Refine(const LikelihoodField& field, const Points& points, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options) {
  return Refine(field, points, initial, prior, options, nullptr);
}

RefineResult Refine(const LikelihoodField& field, const Points& points, const Pose2& initial,
                    const Pose2& prior, const RefineOptions& options, WorkerPool* pool) {
  RefineResult result;
  result.pose = initial;
  result.point_count = static_cast<int>(points.size());
  if (points.size() < 4) return result;
  const FieldGrid grid(field);
  const ceres::BiCubicInterpolator<FieldGrid> interpolator(grid);
  double pose[3] = {initial.x, initial.y, initial.yaw};
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  auto* field_cost = new ceres::AutoDiffCostFunction<FieldCost, ceres::DYNAMIC, 3>(
      new FieldCost(interpolator, points, field, pool), static_cast<int>(points.size()));
  problem.AddResidualBlock(field_cost, nullptr, pose);
  if (options.translation_weight > 0 || options.rotation_weight > 0) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(new PriorCost(
                                 prior, options.translation_weight, options.rotation_weight)),
                             nullptr, pose);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.pose = {pose[0], pose[1], NormalizeAngle(pose[2])};
  // The score is the curvature's centre evaluation (the same pose and points).
  double sum = 0.0;
  result.hessian = ScoreHessian(interpolator, field, points, result.pose, pool, &sum);
  result.score = sum / points.size();
  return result;
}

Eigen::Matrix3d ScoreHessian(const LikelihoodField& field, const Points& points,
                             const Pose2& pose) {
  if (points.empty()) return Eigen::Matrix3d::Zero();
  const FieldGrid grid(field);
  const ceres::BiCubicInterpolator<FieldGrid> interpolator(grid);
  return ScoreHessian(interpolator, field, points, pose, nullptr, nullptr);
}

Eigen::Matrix3d MatchInformation(const RefineResult& result, double scale) {
  Eigen::Matrix3d info = result.hessian * scale;
  info = 0.5 * (info + info.transpose()).eval();
  // Keep it positive definite for the graph: a small ridge relative to its size.
  const double ridge = 1e-6 * std::max(1.0, info.trace());
  info += ridge * Eigen::Matrix3d::Identity();
  return info;
}

Degeneracy DetectDegeneracy(const Eigen::Matrix3d& hessian, double min_ratio) {
  Degeneracy d;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(hessian.topLeftCorner<2, 2>());
  const double lo = std::max(0.0, es.eigenvalues()[0]);
  const double hi = es.eigenvalues()[1];
  d.ratio = hi > 0 ? lo / hi : 0.0;
  d.weak_axis = es.eigenvectors().col(0).normalized();
  if (d.weak_axis.x() < 0 || (d.weak_axis.x() == 0 && d.weak_axis.y() < 0))
    d.weak_axis = -d.weak_axis;
  d.degenerate = d.ratio < min_ratio;
  return d;
}

Eigen::Matrix3d WithoutWeakAxis(const Eigen::Matrix3d& info, const Eigen::Vector2d& weak) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a.topLeftCorner<2, 2>() -= weak * weak.transpose();
  const Eigen::Matrix3d out = a.transpose() * info * a;
  return out + 1e-6 * std::max(1.0, out.trace()) * Eigen::Matrix3d::Identity();
}

Eigen::Matrix3d InformationInFrame(const Eigen::Matrix3d& map_information, double yaw_rad) {
  // delta_map = A delta_local with A = blockdiag(R(yaw), 1): Omega_local = A^T Omega_map A.
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  a(0, 0) = c;
  a(0, 1) = -s;
  a(1, 0) = s;
  a(1, 1) = c;
  return a.transpose() * map_information * a;
}

}  // namespace strata::scan_matching
