#include "stages/extract/extract.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>
#include <unordered_map>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/visual/plane.h"
#include "formats/log/log.h"

namespace strata::extract {
namespace fs = std::filesystem;

bool BackProject(const cv::Mat& depth, float u, float v, const features::Intrinsics& intrinsics,
                 double depth_scale, double min_m, double max_m, Eigen::Vector3f* point) {
  const int cu = static_cast<int>(std::lround(u)), cv_ = static_cast<int>(std::lround(v));
  if (cu < 0 || cv_ < 0 || cu >= depth.cols || cv_ >= depth.rows) return false;
  auto valid = [&](int x, int y, double* z) {
    if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) return false;
    const uint16_t raw = depth.at<uint16_t>(y, x);
    if (raw == 0) return false;
    *z = raw / depth_scale;
    return *z >= min_m && *z <= max_m;
  };
  double z = 0.0;
  if (!valid(cu, cv_, &z)) {
    double best = 0.0;
    bool found = false;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        double zz;
        if (valid(cu + dx, cv_ + dy, &zz) && (!found || zz < best)) {
          best = zz;
          found = true;
        }
      }
    }
    if (!found) return false;
    z = best;
  }
  *point = Eigen::Vector3f(static_cast<float>((u - intrinsics.cx) * z / intrinsics.fx),
                           static_cast<float>((v - intrinsics.cy) * z / intrinsics.fy),
                           static_cast<float>(z));
  return true;
}

namespace {

// Averages points per voxel; voxels are output in increasing (x, y, z) key order. The sums
// run over a voxel's samples in scan order, so the result does not depend on the container.
features::NodeCloud VoxelCloud(const cv::Mat& color_bgr, const cv::Mat& depth,
                               const features::Intrinsics& in, double depth_scale,
                               const Options& options) {
  struct Cell {
    double x = 0, y = 0, z = 0;
    int r = 0, g = 0, b = 0, n = 0;
  };
  // Voxel (x, y, z) packed into 63 bits, each offset by 2^20 so that the integer order is the
  // lexicographic order of the triples (|index| < 2^20 voxels: ±2 km at 2 mm).
  constexpr int64_t kBias = int64_t{1} << 20;
  auto pack = [&](int64_t x, int64_t y, int64_t z) {
    return static_cast<uint64_t>(((x + kBias) << 42) | ((y + kBias) << 21) | (z + kBias));
  };
  const int stride = std::max(1, options.cloud_stride);
  const double voxel = options.cloud_voxel_m;
  std::unordered_map<uint64_t, Cell> cells;
  cells.reserve(static_cast<size_t>(depth.rows / stride) * (depth.cols / stride) / 4 + 16);
  uint64_t sequence = 0;  // voxel 0 (no voxel size): every sample is its own cell, in order
  for (int v = 0; v < depth.rows; v += stride) {
    const uint16_t* drow = depth.ptr<uint16_t>(v);
    const cv::Vec3b* crow = color_bgr.ptr<cv::Vec3b>(v);
    for (int u = 0; u < depth.cols; u += stride) {
      if (drow[u] == 0) continue;
      const double z = drow[u] / depth_scale;
      if (z < options.depth_min_m || z > options.depth_max_m) continue;
      const float x = static_cast<float>((u - in.cx) * z / in.fx);
      const float y = static_cast<float>((v - in.cy) * z / in.fy);
      const float zf = static_cast<float>(z);
      uint64_t key;
      if (voxel > 0) {
        key = pack(static_cast<int64_t>(std::floor(x / voxel)),
                   static_cast<int64_t>(std::floor(y / voxel)),
                   static_cast<int64_t>(std::floor(zf / voxel)));
      } else {
        key = sequence++;
      }
      Cell& c = cells[key];
      c.x += x;
      c.y += y;
      c.z += zf;
      c.r += crow[u][2];
      c.g += crow[u][1];
      c.b += crow[u][0];
      ++c.n;
    }
  }
  std::vector<std::pair<uint64_t, const Cell*>> order;
  order.reserve(cells.size());
  for (const auto& [key, cell] : cells) order.emplace_back(key, &cell);
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  features::NodeCloud cloud;
  cloud.voxel_m = static_cast<float>(voxel);
  cloud.points.reserve(order.size());
  cloud.colors.reserve(order.size());
  for (const auto& [key, c] : order) {
    const double n = static_cast<double>(c->n);
    cloud.points.emplace_back(static_cast<float>(c->x / n), static_cast<float>(c->y / n),
                              static_cast<float>(c->z / n));
    const int ni = c->n;
    cloud.colors.push_back({static_cast<uint8_t>((c->r + ni / 2) / ni),
                            static_cast<uint8_t>((c->g + ni / 2) / ni),
                            static_cast<uint8_t>((c->b + ni / 2) / ni)});
  }
  return cloud;
}

void CheckOptions(const Options& o) {
  if (o.every_n < 1) throw UsageError("--every-n must be at least 1");
  if (o.orb_features < 1) throw UsageError("--orb-features must be at least 1");
  if (o.orb_levels < 1 || o.orb_levels > 16) throw UsageError("--orb-levels must be in 1..16");
  if (!(o.orb_scale > 1.0) || o.orb_scale > 2.0) throw UsageError("--orb-scale must be in (1, 2]");
  if (o.orb_fast_threshold < 1) throw UsageError("--orb-fast-threshold must be at least 1");
  if (!(o.depth_min_m >= 0.0) || !(o.depth_max_m > o.depth_min_m)) {
    throw UsageError("depth limits must satisfy 0 <= --depth-min-m < --depth-max-m");
  }
  if (!(o.cloud_voxel_m >= 0.0)) throw UsageError("--cloud-voxel-m must be >= 0");
  if (o.cloud_stride < 1) throw UsageError("--cloud-stride must be at least 1");
  if (!(o.keyframe_translation_m >= 0.0) || !(o.keyframe_rotation_rad >= 0.0)) {
    throw UsageError("keyframe motion thresholds must be >= 0");
  }
}

// Odometry pose at `stamp`, linearly interpolated (yaw along the shorter arc); clamped at ends.
Pose2 OdometryAt(const std::vector<log::OdometrySample>& odometry, double stamp) {
  auto it = std::lower_bound(odometry.begin(), odometry.end(), stamp,
                             [](const log::OdometrySample& s, double t) { return s.stamp < t; });
  if (it == odometry.begin()) return odometry.front().odom_from_base;
  if (it == odometry.end()) return odometry.back().odom_from_base;
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double f = (stamp - a.stamp) / (b.stamp - a.stamp);
  const Pose2& pa = a.odom_from_base;
  const Pose2& pb = b.odom_from_base;
  return {pa.x + f * (pb.x - pa.x), pa.y + f * (pb.y - pa.y),
          NormalizeAngle(pa.yaw + f * NormalizeAngle(pb.yaw - pa.yaw))};
}

// The map frame of an RGB-D-only log: z up with the floor at z = 0 when a floor plane is found
// in the first keyframe's cloud (RANSAC planes whose normal is within floor_max_tilt_rad of the
// camera's up, −y optical; of those with enough inliers and 0.2–3 m below the camera, the
// lowest: the floor, not a table or cabinet top above it), else the first camera's optical
// frame.
struct MapFrame {
  Eigen::Isometry3d map_from_first_camera = Eigen::Isometry3d::Identity();
  std::string description;
  bool floor = false;
};

MapFrame FloorFrame(const features::NodeCloud& cloud, const Options& options) {
  MapFrame frame;
  frame.description = "optical frame of the first camera (no floor plane in keyframe 0)";
  visual::PlaneOptions po;
  po.axis = Eigen::Vector3d(0, -1, 0);
  po.max_angle_rad = options.floor_max_tilt_rad;
  po.inlier_threshold_m = options.floor_threshold_m;
  po.iterations = 500;
  const size_t min_inliers =
      std::max<size_t>(200, static_cast<size_t>(0.05 * static_cast<double>(cloud.points.size())));
  std::vector<uint8_t> used(cloud.points.size(), 0);
  double best_h = -1;
  visual::Plane best;
  for (int round = 0; round < 3; ++round) {
    po.seed = 1 + round;
    const visual::Plane plane = visual::FitPlaneRansac(cloud.points, po, used);
    if (plane.inliers.size() < min_inliers) break;
    for (int i : plane.inliers) used[i] = 1;
    const double h = plane.offset;  // signed distance of the camera (origin) above the plane
    if (plane.found && h >= 0.2 && h <= 3.0 && h > best_h) {
      best_h = h;
      best = plane;
    }
  }
  if (best_h < 0) return frame;
  const Eigen::Vector3d z = best.normal;
  Eigen::Vector3d x = Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ().dot(z) * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  frame.map_from_first_camera.linear() = r;
  frame.map_from_first_camera.translation() = Eigen::Vector3d(0, 0, best_h);
  frame.floor = true;
  char text[200];
  std::snprintf(text, sizeof text,
                "z up, floor at z = 0: plane of %zu points in keyframe 0, camera %.3f m above it, "
                "tilted %.1f deg from its up",
                best.inliers.size(), best_h,
                std::acos(std::clamp(z.dot(Eigen::Vector3d(0, -1, 0)), -1.0, 1.0)) * 180 / M_PI);
  frame.description = text;
  return frame;
}

}  // namespace

FrameResult ExtractFrame(const cv::Mat& color_bgr, const cv::Mat& depth,
                         const features::Intrinsics& intrinsics, double depth_scale,
                         const Options& options) {
  FrameResult result;
  cv::Mat gray;
  cv::cvtColor(color_bgr, gray, cv::COLOR_BGR2GRAY);
  auto orb = cv::ORB::create(options.orb_features, static_cast<float>(options.orb_scale),
                             options.orb_levels, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31,
                             options.orb_fast_threshold);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  // A canonical order (position, then octave) so the file does not depend on OpenCV internals.
  std::vector<int> order(keypoints.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const auto& ka = keypoints[a];
    const auto& kb = keypoints[b];
    return std::tie(ka.pt.y, ka.pt.x, ka.octave, ka.angle, a) <
           std::tie(kb.pt.y, kb.pt.x, kb.octave, kb.angle, b);
  });
  features::Keyframe& k = result.keyframe;
  for (int i : order) {
    const cv::KeyPoint& kp = keypoints[i];
    k.keypoints.push_back({kp.pt.x, kp.pt.y, kp.size, kp.angle, kp.response, kp.octave});
    visual::Descriptor d;
    std::memcpy(d.data(), descriptors.ptr<uint8_t>(i), visual::kDescriptorBytes);
    k.descriptors.push_back(d);
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    const bool ok = BackProject(depth, kp.pt.x, kp.pt.y, intrinsics, depth_scale,
                                options.depth_min_m, options.depth_max_m, &p);
    k.valid.push_back(ok ? 1 : 0);
    k.points.push_back(ok ? p : Eigen::Vector3f::Zero());
  }
  result.cloud = VoxelCloud(color_bgr, depth, intrinsics, depth_scale, options);
  return result;
}

const cli::OptionTable<Options>& OptionTable() {
  static const cli::OptionTable<Options> table = {
      {"every_n", "--every-n", &Options::every_n, "Without odometry: keep every N-th frame"},
      {"by_motion", "--by-motion", &Options::by_motion,
       "With odometry: keyframes by motion (else every N-th)"},
      {"keyframe_translation_m", "--keyframe-translation-m", &Options::keyframe_translation_m,
       "Odometry motion that makes a new keyframe, metres"},
      {"keyframe_rotation_rad", "--keyframe-rotation-rad", &Options::keyframe_rotation_rad,
       "Odometry turn that makes a new keyframe, radians"},
      {"orb_features", "--orb-features", &Options::orb_features, "ORB keypoints per keyframe"},
      {"orb_levels", "--orb-levels", &Options::orb_levels, "ORB pyramid levels"},
      {"orb_scale", "--orb-scale", &Options::orb_scale, "ORB pyramid scale factor"},
      {"orb_fast_threshold", "--orb-fast-threshold", &Options::orb_fast_threshold,
       "FAST corner threshold"},
      {"depth_min_m", "--depth-min-m", &Options::depth_min_m, "Depths below are invalid, metres"},
      {"depth_max_m", "--depth-max-m", &Options::depth_max_m,
       "Depths beyond are invalid, metres (the log's limit if lower)"},
      {"cloud_voxel_m", "--cloud-voxel-m", &Options::cloud_voxel_m,
       "Voxel edge of the per-node cloud, metres"},
      {"cloud_stride", "--cloud-stride", &Options::cloud_stride,
       "Pixel stride of the per-node cloud"},
      {"floor", "--floor", &Options::floor,
       "RGB-D-only logs: z-up map frame on the floor plane of keyframe 0", cli::kOnOff},
      {"floor_max_tilt_rad", "--floor-max-tilt-rad", &Options::floor_max_tilt_rad,
       "Floor normal at most this far from the camera's up, radians"},
      {"floor_threshold_m", "--floor-threshold-m", &Options::floor_threshold_m,
       "RANSAC inlier distance to the floor plane, metres"}};
  return table;
}

Summary Run(const Options& input_options) {
  Options options = input_options;
  CheckOptions(options);
  const log::LogReader reader(options.log);
  if (!reader.info().camera) {
    throw ErrorInFile(reader.manifest_path(), "the log has no RGB-D camera: nothing to extract");
  }
  const log::CameraCalibration& camera = *reader.info().camera;
  if (camera.depth_max_m > 0.0)
    options.depth_max_m = std::min(options.depth_max_m, camera.depth_max_m);
  if (!(options.depth_max_m > options.depth_min_m)) {
    throw UsageError("the log's depth limit is below --depth-min-m");
  }
  const features::Intrinsics intrinsics{camera.width, camera.height, camera.fx,
                                        camera.fy,    camera.cx,     camera.cy};
  const std::vector<log::RgbdFrame> frames = reader.ReadRgbdIndex();
  // Keyframe selection.
  std::vector<int> selected;
  const bool use_motion = options.by_motion && reader.info().has_odometry;
  if (use_motion) {
    const auto odometry = reader.ReadOdometry();
    if (odometry.empty()) throw ErrorInFile(reader.manifest_path(), "odometry stream is empty");
    Pose2 last;
    for (size_t i = 0; i < frames.size(); ++i) {
      const Pose2 now = OdometryAt(odometry, frames[i].stamp);
      const Pose2 delta = Between(last, now);
      if (selected.empty() || delta.translation().norm() >= options.keyframe_translation_m ||
          std::abs(delta.yaw) >= options.keyframe_rotation_rad) {
        selected.push_back(static_cast<int>(i));
        last = now;
      }
    }
  } else {
    for (size_t i = 0; i < frames.size(); i += options.every_n)
      selected.push_back(static_cast<int>(i));
  }
  EnsureWritableDirectory(options.out);
  EnsureWritableDirectory(options.out / features::kCloudFolder);

  const int threads =
      std::max(1, std::min<int>(options.threads > 0 ? options.threads : cli::DefaultThreads(),
                                static_cast<int>(selected.size())));
  if (threads > 1) cv::setNumThreads(1);  // parallel over frames instead
  // Streaming: keyframes are written to features.feat in node order as they are done; at most
  // `window` finished keyframes wait for their predecessors: memory O(threads), not O(frames).
  const size_t window = 2 * static_cast<size_t>(threads);
  std::vector<std::string> cloud_paths(selected.size());
  size_t total = 0, valid = 0;  // keypoints written, and those with a 3D point
  features::WriteFeaturesStreamed(
      options.out / features::kFileName, intrinsics, selected.size(),
      [&](features::FeatureWriter& writer) {
        Progress progress = options.progress
                                ? Progress("strata-extract", "keyframes", selected.size())
                                : Progress::Silent();
        ParallelForOrdered<features::Keyframe>(
            selected.size(), threads, window,
            [&](int, size_t n) {
              const log::RgbdFrame& frame = frames[selected[n]];
              FrameResult r;
              {
                const cv::Mat color = reader.LoadColor(frame);
                const cv::Mat depth = reader.LoadDepth(frame);
                r = ExtractFrame(color, depth, intrinsics, camera.depth_scale, options);
              }
              r.keyframe.node_id = static_cast<int64_t>(n);
              r.keyframe.stamp = frame.stamp;
              r.keyframe.frame_index = selected[n];
              r.cloud.node_id = static_cast<int64_t>(n);
              r.cloud.stamp = frame.stamp;
              cloud_paths[n] = features::NodeCloudPath(static_cast<int64_t>(n));
              features::WriteNodeCloud(options.out / cloud_paths[n], r.cloud);
              return std::move(r.keyframe);
            },
            [&](size_t n, features::Keyframe&& k) {
              writer.Add(k);
              total += k.keypoints.size();
              for (uint8_t v : k.valid) valid += v;
              progress.Update(n + 1);
            });
        progress.Finish();
      });

  // The map frame (see FloorFrame): chosen here for RGB-D-only logs, whose base is the camera;
  // logs with odometry or a camera mount keep their base frame (z up by the log's convention).
  MapFrame map_frame;
  const bool rgbd_only = !reader.info().has_odometry && !reader.info().laser &&
                         camera.base_from_camera.isApprox(Eigen::Isometry3d::Identity());
  if (!rgbd_only) {
    map_frame.description = "base frame of the first keyframe (the log's base_from_camera)";
  } else if (!options.floor) {
    map_frame.description = "optical frame of the first camera (floor detection off)";
  } else if (!selected.empty()) {
    map_frame = FloorFrame(features::ReadNodeCloud(options.out / cloud_paths[0]), options);
  }

  Manifest m;
  m.format = features::kManifestFormat;
  m.version = features::kManifestVersion;
  m.tool = "strata-extract";
  m.tool_version = kVersion;
  m.AddInput(options.out, reader.manifest_path(), "log");
  m.options = OptionTable().ToJson(options);
  m.units = {{"length", "m"}, {"time", "s"}, {"pixel", "px (centres at integers)"}};
  m.frames = Json::object({{"camera", "optical: z forward, x right, y down"}});
  m.AddFile(options.out, "features", features::kFileName);
  for (const std::string& p : cloud_paths) m.AddFile(options.out, "cloud", p);
  Summary summary;
  summary.frames = static_cast<int>(frames.size());
  summary.keyframes = static_cast<int>(selected.size());
  if (!selected.empty()) {
    summary.mean_keypoints = static_cast<double>(total) / selected.size();
    summary.mean_valid_keypoints = static_cast<double>(valid) / selected.size();
  }
  m.extra = {{"keyframe_selection", use_motion ? "odometry motion" : "every n-th frame"},
             {"log_frames", summary.frames},
             {"keyframes", summary.keyframes},
             {"keypoints", total},
             {"valid_keypoints", valid},
             {"depth_scale", camera.depth_scale},
             {"base_from_camera", features::IsometryToJson(camera.base_from_camera)},
             {"map_frame", map_frame.description},
             {"map_from_first_base", features::IsometryToJson(map_frame.map_from_first_camera)}};
  WriteManifest(options.out, m);
  return summary;
}

}  // namespace strata::extract
