#include "stages/sim/sensors.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace strata::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A cheap unit-variance noise for colour: the sum of four 16-bit uniforms (Irwin-Hall),
// centred and scaled; close to Gaussian for image noise and one generator call per draw.
inline double FastNoise(Rng& rng) {
  const uint64_t r = rng.Next();
  const double sum =
      static_cast<double>((r & 0xffff) + ((r >> 16) & 0xffff) + ((r >> 32) & 0xffff) + (r >> 48)) /
      65536.0;
  return (sum - 2.0) * 1.7320508075688772;
}

}  // namespace

std::vector<double> TrueLaserRanges(const Scene& scene, const LaserSpec& spec,
                                    const Pose2& map_from_laser) {
  std::vector<double> ranges(spec.beam_count);
  const Scene::Origin origin =
      scene.RaysFrom(Eigen::Vector3d(map_from_laser.x, map_from_laser.y, spec.height_m));
  for (int i = 0; i < spec.beam_count; ++i) {
    const double a = map_from_laser.yaw + spec.angle_min_rad + i * spec.angle_increment_rad;
    const Hit hit =
        scene.Cast(origin, Eigen::Vector3d(std::cos(a), std::sin(a), 0.0), spec.range_max_m);
    ranges[i] = hit.hit() && hit.t < spec.range_max_m ? hit.t : kInf;
  }
  return ranges;
}

std::vector<float> SimulateScan(const Scene& scene, const LaserSpec& spec,
                                const Pose2& map_from_base, Rng& rng) {
  const std::vector<double> truth =
      TrueLaserRanges(scene, spec, map_from_base * spec.base_from_laser);
  std::vector<float> ranges(truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    const double noise = rng.Normal();  // drawn for every beam: streams stay aligned
    if (!std::isfinite(truth[i])) {
      ranges[i] = std::numeric_limits<float>::infinity();
      continue;
    }
    const double sigma = std::max(spec.range_sigma_min_m, spec.range_sigma_fraction * truth[i]);
    double r = truth[i] + sigma * noise;
    if (spec.range_quantum_m > 0) r = std::round(r / spec.range_quantum_m) * spec.range_quantum_m;
    if (r >= spec.range_max_m) {
      ranges[i] = std::numeric_limits<float>::infinity();
    } else {
      ranges[i] = static_cast<float>(std::max(0.0, r));
    }
  }
  return ranges;
}

Eigen::Isometry3d MapFromCamera(const CameraSpec& spec, const Pose2& map_from_base) {
  Eigen::Isometry3d map_from_base3 = Eigen::Isometry3d::Identity();
  map_from_base3.linear() =
      Eigen::AngleAxisd(map_from_base.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  map_from_base3.translation() = Eigen::Vector3d(map_from_base.x, map_from_base.y, 0.0);
  return map_from_base3 * spec.base_from_camera;
}

namespace {

// Casts every pixel of a frame; `per_pixel(row, col, ray, hit)` consumes the hits.
template <typename F>
void CastFrame(const Scene& scene, const CameraSpec& spec, const Pose2& map_from_base, double t_max,
               F&& per_pixel) {
  const Eigen::Isometry3d map_from_camera = MapFromCamera(spec, map_from_base);
  const Eigen::Matrix3d r = map_from_camera.linear();
  const Scene::Origin origin = scene.RaysFrom(map_from_camera.translation());
  std::vector<double> column(spec.width);  // (u - cx) / fx, the same for every row
  for (int u = 0; u < spec.width; ++u) column[u] = (u - spec.cx) / spec.fx;
  for (int v = 0; v < spec.height; ++v) {
    const Eigen::Vector3d row_dir = r.col(1) * ((v - spec.cy) / spec.fy) + r.col(2);
    for (int u = 0; u < spec.width; ++u) {
      const Eigen::Vector3d d = row_dir + r.col(0) * column[u];
      per_pixel(v, u, d, scene.Cast(origin, d, t_max));
    }
  }
}

}  // namespace

cv::Mat TrueDepth(const Scene& scene, const CameraSpec& spec, const Pose2& map_from_base) {
  cv::Mat depth(spec.height, spec.width, CV_64F);
  CastFrame(scene, spec, map_from_base, 1e3,
            [&](int v, int u, const Eigen::Vector3d&, const Hit& hit) {
              depth.at<double>(v, u) = hit.t;
            });
  return depth;
}

RgbdImages SimulateRgbd(const Scene& scene, const CameraSpec& spec, const Pose2& map_from_base,
                        Rng& rng) {
  RgbdImages out;
  out.color.create(spec.height, spec.width, CV_8UC3);
  out.depth.create(spec.height, spec.width, CV_16UC1);
  const double cos_grazing = std::cos(spec.grazing_angle_rad);
  const double disparity_k = spec.disparity_focal_px * spec.disparity_baseline_m;
  const double dropout_span = std::max(1e-6, spec.depth_max_m - spec.depth_dropout_start_m);
  CastFrame(scene, spec, map_from_base, 100.0,
            [&](int v, int u, const Eigen::Vector3d& d, const Hit& hit) {
              const double ray_norm = d.norm();
              float bgr[3];
              scene.Shade(hit, d, ray_norm, hit.t * ray_norm / spec.fx, bgr);
              uint8_t* c = out.color.ptr<uint8_t>(v) + 3 * u;
              for (int k = 0; k < 3; ++k) {
                c[k] = cv::saturate_cast<uint8_t>(bgr[k] + spec.color_noise_sigma * FastNoise(rng));
              }
              // Depth: the hit's z in the optical frame is t, as rays have z = 1. Draws are made
              // only for pixels that can have depth; the geometry decides which, so the stream
              // stays a function of (seed, frame) alone.
              const double z = hit.t;
              const double cos_inc = std::abs(hit.normal.dot(d)) / ray_norm;
              uint16_t value = 0;
              if (hit.hit() && z >= spec.depth_min_m && z <= spec.depth_max_m &&
                  cos_inc >= cos_grazing &&
                  !(z > spec.depth_dropout_start_m &&
                    rng.Uniform() < (z - spec.depth_dropout_start_m) / dropout_span)) {
                double zn = z + spec.depth_sigma_coeff * z * z * rng.Normal();
                if (spec.disparity_subpixel > 0 && zn > 0) {
                  // Disparity in 1/subpixel steps; x + 0.5 truncated rounds a positive x.
                  const double steps = static_cast<double>(
                      static_cast<int64_t>(disparity_k / zn * spec.disparity_subpixel + 0.5));
                  zn = steps > 0 ? disparity_k * spec.disparity_subpixel / steps : 0.0;
                }
                const double units = zn * spec.depth_scale + 0.5;
                value = units >= 65535.0 ? 65535 : units < 1.0 ? 0 : static_cast<uint16_t>(units);
              }
              out.depth.at<uint16_t>(v, u) = value;
            });
  return out;
}

std::vector<Pose2> SimulateOdometry(const std::vector<Pose2>& truth, const OdometrySpec& spec,
                                    uint64_t seed) {
  std::vector<Pose2> odom;
  if (truth.empty()) return odom;
  Rng rng(MixSeed(seed, kStreamOdometry, 0));
  odom.reserve(truth.size());
  odom.push_back(Pose2{});
  for (size_t k = 1; k < truth.size(); ++k) {
    const Pose2 delta = Between(truth[k - 1], truth[k]);
    const double dist = std::hypot(delta.x, delta.y);
    const double rot = delta.yaw;
    const double n_long = rng.Normal(), n_lat = rng.Normal(), n_rot = rng.Normal();
    const double ux = dist > 1e-12 ? delta.x / dist : 1.0;
    const double uy = dist > 1e-12 ? delta.y / dist : 0.0;
    const double along = dist * (1.0 + spec.translation_scale_bias) +
                         spec.translation_sigma_per_sqrt_m * std::sqrt(dist) * n_long;
    const double lateral = spec.lateral_sigma_per_sqrt_m * std::sqrt(dist) * n_lat;
    const double yaw_sigma = std::sqrt(
        spec.rotation_sigma_per_sqrt_rad * spec.rotation_sigma_per_sqrt_rad * std::abs(rot) +
        spec.rotation_sigma_per_sqrt_m * spec.rotation_sigma_per_sqrt_m * dist);
    const double yaw = rot + spec.yaw_bias_rad_per_m * dist + yaw_sigma * n_rot;
    const Pose2 noisy{ux * along - uy * lateral, uy * along + ux * lateral, yaw};
    odom.push_back(odom.back() * noisy);
  }
  return odom;
}

}  // namespace strata::sim
