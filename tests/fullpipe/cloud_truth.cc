#include "tests/fullpipe/cloud_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "stages/sim/scene.h"

namespace strata::fullpipe {

double LabelScore::precision() const {
  const size_t n = true_positive + false_positive;
  return n == 0 ? 0.0 : static_cast<double>(true_positive) / n;
}
double LabelScore::recall() const {
  const size_t n = true_positive + false_negative;
  return n == 0 ? 0.0 : static_cast<double>(true_positive) / n;
}

namespace {

// Distance from p to the boundary of the prism (inside or outside).
double PrismDistance(const sim::Prism& b, const Eigen::Vector3d& p) {
  const double dx = p.x() - b.cx, dy = p.y() - b.cy;
  const double lx = std::abs(b.cos_yaw * dx + b.sin_yaw * dy);
  const double ly = std::abs(-b.sin_yaw * dx + b.cos_yaw * dy);
  const double hz = 0.5 * (b.z1 - b.z0);
  const double lz = std::abs(p.z() - 0.5 * (b.z0 + b.z1));
  const double ox = lx - b.hx, oy = ly - b.hy, oz = lz - hz;
  if (ox <= 0 && oy <= 0 && oz <= 0) return -std::max({ox, oy, oz});  // inside: nearest face
  const double cx = std::max(ox, 0.0), cy = std::max(oy, 0.0), cz = std::max(oz, 0.0);
  return std::sqrt(cx * cx + cy * cy + cz * cz);
}

struct PrismIndex {
  std::vector<sim::Prism> prisms;
  std::vector<double> radius;  // floor-plan bounding radius
};

double Distance(const sim::World& world, const PrismIndex& index, const Eigen::Vector3d& p,
                bool* floor_nearest) {
  double best = std::abs(p.z());
  *floor_nearest = true;
  if (world.ceiling_height_m > 0 && std::abs(p.z() - world.ceiling_height_m) < best) {
    best = std::abs(p.z() - world.ceiling_height_m);
    *floor_nearest = false;
  }
  for (size_t i = 0; i < index.prisms.size(); ++i) {
    const sim::Prism& b = index.prisms[i];
    const double planar = std::hypot(p.x() - b.cx, p.y() - b.cy) - index.radius[i];
    if (planar > best) continue;  // the prism lies farther than the best surface
    const double d = PrismDistance(b, p);
    if (d < best) {
      best = d;
      *floor_nearest = false;
    }
  }
  return best;
}

PrismIndex IndexOf(const sim::World& world) {
  PrismIndex index;
  index.prisms = sim::Scene(world).prisms();
  for (const sim::Prism& b : index.prisms) index.radius.push_back(std::hypot(b.hx, b.hy));
  return index;
}

}  // namespace

double DistanceToSurface(const sim::World& world, const Eigen::Vector3d& p, bool* floor_nearest) {
  return Distance(world, IndexOf(world), p, floor_nearest);
}

Eigen::Isometry3d WorldFromMap(const std::filesystem::path& estimate_tum,
                               const std::filesystem::path& truth_tum) {
  return eval::ComputeAte(trajectory::ReadTum(estimate_tum), trajectory::ReadTum(truth_tum), {})
      .reference_from_estimate;
}

CloudTruth ScoreCloud(const cloud::Cloud& cloud, const sim::World& world, double tolerance_m,
                      const Eigen::Isometry3d& world_from_map) {
  const PrismIndex index = IndexOf(world);
  CloudTruth t;
  std::vector<double> distances;
  distances.reserve(cloud.points.size());
  for (const cloud::Point& q : cloud.points) {
    bool floor = false;
    const double d =
        Distance(world, index, world_from_map * Eigen::Vector3d(q.x, q.y, q.z), &floor);
    distances.push_back(d);
    t.within += d <= tolerance_m;
    if (q.label != cloud::kLabelGround && q.label != cloud::kLabelObstacle) continue;
    ++t.labelled;
    const bool said_ground = q.label == cloud::kLabelGround;
    LabelScore& said = said_ground ? t.ground : t.obstacle;
    LabelScore& other = said_ground ? t.obstacle : t.ground;
    if (said_ground == floor) {
      ++said.true_positive;
    } else {
      ++said.false_positive;
      ++other.false_negative;
    }
  }
  t.points = cloud.points.size();
  t.within_share = t.points == 0 ? 0.0 : static_cast<double>(t.within) / t.points;
  if (!distances.empty()) {
    std::sort(distances.begin(), distances.end());
    t.median_distance_m = distances[distances.size() / 2];
    t.p95_distance_m = distances[std::min(distances.size() - 1, distances.size() * 95 / 100)];
  }
  return t;
}

std::string Describe(const CloudTruth& t, double tolerance_m) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer,
                "%zu points, %.4f within %.3f m of a true surface (median %.4f m, p95 %.4f m); "
                "ground precision %.4f recall %.4f, obstacle precision %.4f recall %.4f "
                "(%zu labelled)",
                t.points, t.within_share, tolerance_m, t.median_distance_m, t.p95_distance_m,
                t.ground.precision(), t.ground.recall(), t.obstacle.precision(),
                t.obstacle.recall(), t.labelled);
  return buffer;
}

}  // namespace strata::fullpipe
