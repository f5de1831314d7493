#include "tests/gltf/real_scene.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"

namespace strata::gltf::testing {
namespace fs = std::filesystem;

namespace {

struct Keyframe {
  std::string rgb, depth;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

std::vector<Keyframe> ReadKeyframes(const fs::path& dir) {
  // associations.txt: t rgb t depth; groundtruth.txt: t tx ty tz qx qy qz qw (same stamps).
  std::vector<Keyframe> frames;
  std::istringstream assoc(ReadFileText(dir / "associations.txt"));
  std::istringstream truth(ReadFileText(dir / "groundtruth.txt"));
  std::string line;
  int line_no = 0;
  while (std::getline(assoc, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string t1, t2;
    Keyframe k;
    if (!(in >> t1 >> k.rgb >> t2 >> k.depth)) {
      throw ErrorAtLine(dir / "associations.txt", line_no, "expected 't rgb t depth'");
    }
    frames.push_back(k);
  }
  size_t i = 0;
  line_no = 0;
  while (std::getline(truth, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(in >> t >> x >> y >> z >> qx >> qy >> qz >> qw) || i >= frames.size()) {
      throw ErrorAtLine(dir / "groundtruth.txt", line_no, "expected 't tx ty tz qx qy qz qw'");
    }
    frames[i].world_from_camera.linear() =
        Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    frames[i].world_from_camera.translation() = Eigen::Vector3d(x, y, z);
    ++i;
  }
  if (i != frames.size()) throw ErrorInFile(dir / "groundtruth.txt", "fewer poses than frames");
  return frames;
}

}  // namespace

Scene CabinetScene(const fs::path& dir, RealSceneStats* stats, double loop_radius_m) {
  constexpr double kFx = 535.4, kFy = 539.2, kCx = 320.1, kCy = 247.6, kDepthScale = 5000.0;
  constexpr int kStep = 4;
  const std::vector<Keyframe> frames = ReadKeyframes(dir);

  std::vector<Eigen::Vector3d> world;
  std::vector<cv::Vec3b> bgr;
  for (const Keyframe& k : frames) {
    const cv::Mat depth = cv::imread((dir / k.depth).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat colour = cv::imread((dir / k.rgb).string(), cv::IMREAD_COLOR);
    if (depth.type() != CV_16UC1 || colour.size() != depth.size()) {
      throw ErrorInFile(dir / k.depth, "expected a 16-bit depth PNG of the colour image's size");
    }
    for (int v = 0; v < depth.rows; v += kStep) {
      for (int u = 0; u < depth.cols; u += kStep) {
        const double z = depth.at<uint16_t>(v, u) / kDepthScale;
        if (z < 0.3 || z > 4.0) continue;
        const Eigen::Vector3d camera((u - kCx) * z / kFx, (v - kCy) * z / kFy, z);
        world.push_back(k.world_from_camera * camera);
        bgr.push_back(colour.at<cv::Vec3b>(v, u));
      }
    }
  }
  // The floor: the 2nd percentile of z (the floor is the lowest large surface in view).
  std::vector<double> zs(world.size());
  for (size_t i = 0; i < world.size(); ++i) zs[i] = world[i].z();
  std::nth_element(zs.begin(), zs.begin() + zs.size() / 50, zs.end());
  const double floor_z = zs[zs.size() / 50];

  Scene scene;
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  Eigen::Vector3d obstacle_sum = Eigen::Vector3d::Zero();
  size_t ground = 0, obstacle = 0;
  scene.points.reserve(world.size());
  for (size_t i = 0; i < world.size(); ++i) {
    const Eigen::Vector3d p = world[i] - Eigen::Vector3d(0, 0, floor_z);
    ScenePoint q;
    q.p = p.cast<float>();
    q.r = bgr[i][2];
    q.g = bgr[i][1];
    q.b = bgr[i][0];
    q.label = p.z() < 0.06 ? 0 : 1;
    if (q.label == 0) {
      ++ground;
    } else {
      ++obstacle;
      obstacle_sum += p;
    }
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
    scene.points.push_back(q);
  }

  SceneGrid& grid = scene.grid;
  grid.resolution_m = 0.05;
  grid.origin_m = lo - Eigen::Vector2d(0.5, 0.5);
  grid.width = static_cast<int>(std::ceil((hi.x() - lo.x() + 1.0) / grid.resolution_m));
  grid.height = static_cast<int>(std::ceil((hi.y() - lo.y() + 1.0) / grid.resolution_m));
  std::vector<int> hits(static_cast<size_t>(grid.width) * grid.height, 0);
  std::vector<uint8_t> floor_seen(hits.size(), 0);
  for (const ScenePoint& q : scene.points) {
    const int cx = static_cast<int>(std::floor((q.p.x() - grid.origin_m.x()) / grid.resolution_m));
    const int cy = static_cast<int>(std::floor((q.p.y() - grid.origin_m.y()) / grid.resolution_m));
    const size_t cell = static_cast<size_t>(cy) * grid.width + cx;
    if (q.label == 0) floor_seen[cell] = 1;
    if (q.label == 1 && q.p.z() > 0.1 && q.p.z() < 1.5) ++hits[cell];
  }
  grid.rgba_or_gray.resize(hits.size());
  for (size_t c = 0; c < hits.size(); ++c) {
    grid.rgba_or_gray[c] = hits[c] >= 2 ? 0 : floor_seen[c] ? 254 : 205;
  }

  for (const Keyframe& k : frames) {
    scene.trajectory.push_back(k.world_from_camera.translation() - Eigen::Vector3d(0, 0, floor_z));
  }
  const auto& t = scene.trajectory;
  for (size_t i = 0; i < t.size(); ++i) {
    for (size_t j = i + 8; j < t.size(); ++j) {
      if ((t[i] - t[j]).norm() < loop_radius_m) scene.loop_closures.emplace_back(t[i], t[j]);
    }
  }
  auto on_floor = [](Eigen::Vector3d p) {
    p.z() = 0.0;
    return p;
  };
  scene.markers.push_back({"start", on_floor(t.front())});
  scene.markers.push_back({"end", on_floor(t.back())});
  scene.markers.push_back(
      {"cabinet", obstacle_sum / static_cast<double>(std::max<size_t>(obstacle, 1))});
  scene.path = {on_floor(t[0]), on_floor(t[t.size() / 2]), on_floor(t.back())};
  scene.asset_extras["source"] = "tum_fr3_cabinet_kf (TUM RGB-D, CC BY 4.0)";
  if (stats != nullptr) {
    stats->keyframes = frames.size();
    stats->ground_points = ground;
    stats->obstacle_points = obstacle;
    stats->floor_z_m = floor_z;
  }
  return scene;
}

bool NodeToolsPresent(const fs::path& source_dir, std::string* why) {
  if (std::system("command -v node >/dev/null 2>&1") != 0) {
    *why = "node is not installed (make deps installs it)";
    return false;
  }
  for (const char* package : {"gltf-validator", "three", "esbuild", "playwright-core"}) {
    if (!fs::exists(source_dir / "viewer/node_modules" / package / "package.json")) {
      *why = std::string("viewer/node_modules/") + package +
             " is missing: run make deps (npm ci in viewer/)";
      return false;
    }
  }
  return true;
}

bool ToolsRequired() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace strata::gltf::testing
