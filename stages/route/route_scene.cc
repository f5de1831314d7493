#include "stages/route/route_scene.h"

#include "common/version.h"
#include "formats/gltf/gltf.h"
#include "formats/grid/grid.h"

namespace strata::route {

void WriteRouteScene(const std::filesystem::path& path, const Map& map, const RouteResult& r) {
  gltf::Scene scene;
  scene.grid.width = map.frame.width;
  scene.grid.height = map.frame.height;
  scene.grid.resolution_m = map.frame.resolution_m;
  scene.grid.origin_m = map.frame.origin_m;
  scene.grid.rgba_or_gray.resize(map.occupancy.size());
  for (size_t i = 0; i < map.occupancy.size(); ++i) {
    scene.grid.rgba_or_gray[i] = grid::TrinaryPixel(map.occupancy[i]);
  }
  for (const Eigen::Vector3f& p : map.obstacle_points) {
    gltf::ScenePoint s;
    s.p = p;
    s.r = gltf::kObstacleColour.r;
    s.g = gltf::kObstacleColour.g;
    s.b = gltf::kObstacleColour.b;
    s.label = 1;
    scene.points.push_back(s);
  }
  for (size_t i = 0; i < map.marker_names.size(); ++i) {
    scene.markers.push_back({map.marker_names[i], map.marker_positions[i]});
  }
  for (const Pose2& p : map.trajectory) scene.trajectory.emplace_back(p.x, p.y, 0.0);
  for (const Pose2& p : r.poses) scene.path.emplace_back(p.x, p.y, 0.02);
  scene.asset_extras = {{"producer", {{"tool", "strata-route"}, {"version", kVersion}}},
                        {"path_length_m", r.length_m}};
  gltf::GlbOptions options;
  options.generator = std::string("strata-route ") + kVersion;
  gltf::WriteGlb(path, scene, options);
}

}  // namespace strata::route
