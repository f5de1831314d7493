#include "stages/label/geometry.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

namespace strata::label {
namespace {

double Median(std::vector<double> v) {
  const size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  double m = v[n / 2];
  if (n % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + n / 2));
  return m;
}

Eigen::Vector3d MedianPoint(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d m;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> v;
    v.reserve(points.size());
    for (const Eigen::Vector3d& p : points) v.push_back(p[axis]);
    m[axis] = Median(std::move(v));
  }
  return m;
}

}  // namespace

std::optional<Centroid> ObjectCentroid(const cv::Mat& depth, const Intrinsics& k,
                                       const std::array<cv::Point2f, 4>& outline,
                                       double object_depth_m, const CentroidOptions& options,
                                       std::string* why_not) {
  auto reject = [&](const std::string& reason) -> std::optional<Centroid> {
    if (why_not != nullptr) *why_not = reason;
    return std::nullopt;
  };
  if (depth.type() != CV_16UC1) return reject("depth image is not 16-bit");
  cv::Point2f centre(0, 0);
  for (const cv::Point2f& p : outline) centre += 0.25f * p;
  std::vector<cv::Point> polygon;
  for (const cv::Point2f& p : outline) {
    const cv::Point2f q = centre + static_cast<float>(options.shrink) * (p - centre);
    polygon.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
  }
  cv::Mat mask = cv::Mat::zeros(depth.size(), CV_8UC1);
  cv::fillConvexPoly(mask, polygon, cv::Scalar(255));
  std::vector<cv::Point> pixels;
  std::vector<double> z;
  int area = 0;
  for (int v = 0; v < depth.rows; ++v) {
    const uint8_t* m = mask.ptr<uint8_t>(v);
    const uint16_t* d = depth.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (!m[u]) continue;
      ++area;
      if (d[u] == 0) continue;
      const double zm = d[u] / k.depth_scale;
      if (k.depth_max_m > 0 && zm > k.depth_max_m) continue;
      pixels.emplace_back(u, v);
      z.push_back(zm);
    }
  }
  if (static_cast<int>(z.size()) < options.min_pixels) {
    return reject(std::to_string(z.size()) + " depth pixels inside the outline");
  }
  // The surface's depths: a band around the median, robust sigma from the MAD.
  const double median = Median(z);
  std::vector<double> deviation(z.size());
  for (size_t i = 0; i < z.size(); ++i) deviation[i] = std::abs(z[i] - median);
  const double band = std::max(options.min_band_m, 3.0 * 1.4826 * Median(deviation));
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < z.size(); ++i) {
    if (std::abs(z[i] - median) > band) continue;
    points.emplace_back((pixels[i].x - k.cx) * z[i] / k.fx, (pixels[i].y - k.cy) * z[i] / k.fy,
                        z[i]);
  }
  if (static_cast<int>(points.size()) < options.min_pixels ||
      points.size() < options.min_valid_fraction * area) {
    return reject(std::to_string(points.size()) + " of " + std::to_string(area) +
                  " outline pixels have a depth on the surface");
  }
  // A least-squares plane (mean and smallest principal axis) of `pts`.
  auto fit_plane = [](const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d* mean,
                      Eigen::Vector3d* normal) {
    *mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : pts) *mean += p;
    *mean /= static_cast<double>(pts.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& p : pts) cov += (p - *mean) * (p - *mean).transpose();
    cov /= static_cast<double>(pts.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    *normal = eig.eigenvectors().col(0);
    if (normal->dot(-*mean) < 0) *normal = -*normal;  // towards the camera
    return std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
  };
  Eigen::Vector3d mean, normal;
  double rms = fit_plane(points, &mean, &normal);
  // One refit without the points off the plane (background or clutter inside the depth band).
  {
    const double keep = std::max(options.plane_inlier_m, 3.0 * rms);
    std::vector<Eigen::Vector3d> on_plane;
    for (const Eigen::Vector3d& p : points) {
      if (std::abs(normal.dot(p - mean)) <= keep) on_plane.push_back(p);
    }
    if (on_plane.size() < points.size() &&
        static_cast<int>(on_plane.size()) >= options.min_pixels) {
      points = std::move(on_plane);
      rms = fit_plane(points, &mean, &normal);
    }
  }
  Centroid c;
  c.pixels = static_cast<int>(points.size());
  c.median_depth_m = median;
  c.surface_mean_camera = mean;
  c.normal_camera = normal;
  c.plane_rms_m = rms;
  c.face_camera = mean;
  // The face's centre: the image of the reference centre is where the projected outline's
  // diagonals cross (a homography keeps lines and incidence); its ray meets the plane there.
  // The mean of the depth pixels is not it: pixels sample the face unevenly (more of the near
  // part) and only where it is inside the image.
  if (options.centre_on_outline) {
    const Eigen::Vector2d a(outline[0].x, outline[0].y), b(outline[1].x, outline[1].y),
        cc(outline[2].x, outline[2].y), d(outline[3].x, outline[3].y);
    const Eigen::Vector2d r = cc - a, s = d - b;
    const double cross = r.x() * s.y() - r.y() * s.x();
    if (std::abs(cross) > 1e-9) {
      const double t = ((b - a).x() * s.y() - (b - a).y() * s.x()) / cross;
      const Eigen::Vector2d centre_px = a + t * r;
      const Eigen::Vector3d ray((centre_px.x() - k.cx) / k.fx, (centre_px.y() - k.cy) / k.fy, 1.0);
      const double denom = normal.dot(ray);
      // Not for grazing views, where a small normal error moves the point far along the ray.
      if (std::abs(denom) > 0.2 * ray.norm()) {
        const double depth_along = normal.dot(mean) / denom;
        const Eigen::Vector3d hit = depth_along * ray;
        // The hit must stay near the surface that was measured (within the outline's size).
        const double reach = std::max(0.05, 0.5 * (median / k.fx) * (cc - a).norm()) +
                             std::max(0.05, 0.5 * (median / k.fx) * (d - b).norm());
        if (depth_along > 0 && (hit - mean).norm() <= reach) {
          c.face_camera = hit;
          c.centred_on_outline = true;
        }
      }
    }
  }
  c.object_camera = c.face_camera - 0.5 * object_depth_m * normal;
  return c;
}

std::vector<FusedObject> FuseObservations(const std::vector<Observation>& observations,
                                          const FusionOptions& options) {
  std::map<int, std::vector<Observation>> by_object;
  for (const Observation& o : observations) by_object[o.object].push_back(o);
  std::vector<FusedObject> out;
  for (auto& [object, list] : by_object) {
    // A canonical order: the best-supported observations first, then by keyframe and position.
    std::sort(list.begin(), list.end(), [](const Observation& a, const Observation& b) {
      return std::make_tuple(-a.inliers, a.keyframe, a.position.x(), a.position.y(),
                             a.position.z()) < std::make_tuple(-b.inliers, b.keyframe,
                                                               b.position.x(), b.position.y(),
                                                               b.position.z());
    });
    // Each observation seeds a candidate cluster: everything within the radius of it, then
    // the centre moved to the members' median and the members re-collected (twice). The
    // candidate with most members wins (ties: the earlier seed in the canonical order).
    std::vector<int> best_members;
    for (const Observation& seed : list) {
      Eigen::Vector3d centre = seed.position;
      std::vector<int> members;
      for (int round = 0; round < 3; ++round) {
        members.clear();
        std::vector<Eigen::Vector3d> points;
        for (size_t i = 0; i < list.size(); ++i) {
          if ((list[i].position - centre).norm() <= options.radius_m) {
            members.push_back(static_cast<int>(i));
            points.push_back(list[i].position);
          }
        }
        if (points.empty()) break;
        centre = MedianPoint(points);
      }
      if (members.size() > best_members.size()) best_members = members;
    }
    if (static_cast<int>(best_members.size()) < options.min_observations) continue;
    FusedObject f;
    f.object = object;
    f.observations = static_cast<int>(best_members.size());
    f.dropped = static_cast<int>(list.size() - best_members.size());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const int i : best_members) mean += list[i].position;
    mean /= static_cast<double>(best_members.size());
    double sq = 0.0;
    for (const int i : best_members) {
      sq += (list[i].position - mean).squaredNorm();
      f.keyframes.push_back(list[i].keyframe);
    }
    f.position = mean;
    f.spread_m = std::sqrt(sq / best_members.size());
    std::sort(f.keyframes.begin(), f.keyframes.end());
    f.keyframes.erase(std::unique(f.keyframes.begin(), f.keyframes.end()), f.keyframes.end());
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace strata::label
