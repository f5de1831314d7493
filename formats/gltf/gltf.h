#pragma once
// The map as one glTF 2.0 binary scene (map.glb). Spec: formats/gltf/README.md.
//
// The input is plain structs of this library's own, so that the bundle stage fills them from the
// grid, cloud, marker, trajectory and pose-graph formats without this library depending on them.
// Everything is given in the right-handed, Z-up map frame (metres); the writer converts every
// position to glTF's Y-up frame with GltfFromMap: map (x, y, z) -> glTF (x, z, -y).
//
// The GLB container is written here, not through tinygltf: tinygltf 2.7 writes an empty `scenes`
// as `[null]` (rejected by Khronos' validator), orders JSON keys by its own maps and is among the
// slowest headers to compile. Our own writer gives byte-identical files for identical scenes and
// puts every key exactly where the spec says. tinygltf is used in the tests as an independent
// reader.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace strata::gltf {

// Written into asset.extras so a reader can tell which layout of nodes a file has.
inline constexpr const char* kFormat = "strata.scene";
inline constexpr int kVersion = 1;

// Names of the nodes (the viewer and the tests find layers by them).
inline constexpr const char* kRootNode = "strata_map";
inline constexpr const char* kGridNode = "grid";
inline constexpr const char* kCloudRgbNode = "cloud_rgb";
inline constexpr const char* kCloudLabelsNode = "cloud_labels";
inline constexpr const char* kMarkersNode = "markers";
inline constexpr const char* kTrajectoryNode = "trajectory";
inline constexpr const char* kLoopClosuresNode = "loop_closures";
inline constexpr const char* kPathNode = "path";
inline constexpr const char* kChangesNode = "changes";  // children "change_<id>", one per region

// Display colours (sRGB, 0-255) of the layers drawn in a single colour. Materials are unlit
// (KHR_materials_unlit), so a viewer that outputs sRGB shows exactly these values.
struct Rgb8 {
  uint8_t r, g, b;
};
inline constexpr Rgb8 kTrajectoryColour{21, 101, 255};   // blue
inline constexpr Rgb8 kLoopClosureColour{255, 212, 0};   // yellow
inline constexpr Rgb8 kPathColour{0, 229, 255};          // cyan
inline constexpr Rgb8 kMarkerColour{255, 0, 200};        // magenta
inline constexpr Rgb8 kGroundColour{51, 204, 51};        // label 0, in cloud_labels
inline constexpr Rgb8 kObstacleColour{229, 57, 53};      // label 1, in cloud_labels
inline constexpr Rgb8 kOtherLabelColour{160, 160, 160};  // any other label value
inline constexpr Rgb8 kAppearedColour{255, 140, 0};      // orange: a change region, occupied later
inline constexpr Rgb8 kDisappearedColour{150, 90, 255};  // violet: a change region, free later
// Later sessions' trajectories (session 1, 2, ...; then again from the first): teal, brown,
// olive, pink, apart from the other layers' colours.
inline constexpr Rgb8 kSessionTrajectoryColours[] = {
    {0, 150, 136}, {121, 85, 72}, {130, 119, 23}, {216, 27, 96}};
inline Rgb8 SessionTrajectoryColour(int session) {
  constexpr int n = sizeof kSessionTrajectoryColours / sizeof kSessionTrajectoryColours[0];
  return kSessionTrajectoryColours[(session - 1 + n) % n];
}

// An image of the floor: the occupancy grid as the viewer shows it.
struct SceneGrid {
  int width = 0;               // cells along x; 0 with height 0 and no pixels: no grid layer
  int height = 0;              // cells along y
  double resolution_m = 0.05;  // side of a cell
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  // lower-left corner of cell (0, 0)
  // width*height*channels bytes, channels 1 (gray), 3 (RGB) or 4 (RGBA), row-major with
  // row 0 = lowest y (as formats/grid stores cells). The writer flips it into the PNG.
  std::vector<uint8_t> rgba_or_gray;
};

struct ScenePoint {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();  // map frame, metres
  uint8_t r = 0, g = 0, b = 0;                  // true colour, sRGB
  uint8_t label = 0;                            // 0 ground, 1 obstacle, other values grey
};

struct SceneMarker {
  std::string name;  // shown as the label; node name and extras.name
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // map frame
};

// A region of cells that changed between two sessions (formats/changes), drawn flat on the floor.
struct SceneChange {
  int id = 0;            // the region's id; the node is named "change_<id>"
  bool appeared = true;  // occupied in the later session (else: free in it)
  int from_session = 0;  // the earlier observation
  int to_session = 1;    // the later one
  double area_m2 = 0;    // as the region states it
  // The region's cells as rectangles (lower-left, upper-right corner, map frame), e.g. one per
  // run of cells.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> rectangles;
};

// A later session's trajectory in a multi-session map (session 0's is Scene::trajectory).
struct SceneTrajectory {
  int session = 1;                      // its index; the node is "trajectory_session<k>"
  std::vector<Eigen::Vector3d> points;  // poses' positions in time order (LINE_STRIP)
};

struct Scene {
  SceneGrid grid;
  std::vector<ScenePoint> points;
  std::vector<SceneMarker> markers;
  std::vector<Eigen::Vector3d> trajectory;  // poses' positions in time order (LINE_STRIP)
  // Later sessions' trajectories, children of the trajectory node (one toggle for all).
  std::vector<SceneTrajectory> session_trajectories;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> loop_closures;  // segment ends (LINES)
  std::vector<Eigen::Vector3d> path;  // optional planned path (LINE_STRIP); may be empty
  std::vector<SceneChange> changes;   // optional change regions between sessions
  // Merged into asset.extras after "format", "version", "frame" and "units" (provenance, e.g.
  // the producing tool and its inputs). Must not set those four keys.
  nlohmann::ordered_json asset_extras = nlohmann::ordered_json::object();
};

struct GlbOptions {
  // Most points in the scene: larger clouds are voxel-decimated for the scene only
  // (DecimatePoints). 0 keeps every point.
  size_t max_scene_points = 200000;
  // Size of the octahedron drawn at each marker, metres (its width and its height).
  double marker_size_m = 0.4;
  // Height of the grid quad in the map frame (slightly below the floor so that ground points
  // at z = 0 are not hidden by it).
  double grid_z_m = -0.01;
  // Height of the change regions in the map frame (above the grid and the floor's points).
  double changes_z_m = 0.02;
  // Generator string in asset.generator.
  std::string generator = "strata";
};

// map (x, y, z), Z up -> glTF (x, y, z), Y up: (x, z, -y). A rotation (det +1), so handedness is
// kept.
inline Eigen::Vector3d GltfFromMap(const Eigen::Vector3d& p) { return {p.x(), p.z(), -p.y()}; }
inline Eigen::Vector3f GltfFromMap(const Eigen::Vector3f& p) { return {p.x(), p.z(), -p.y()}; }

// Indices of the points the scene keeps, ascending: all of them if there are at most
// `max_points` (or max_points is 0), else the first point (in input order) of each occupied
// voxel, for the smallest voxel size that keeps at most `max_points` (found by doubling/halving
// from the size that would give `max_points` voxels over the bounding box, then 12 geometric
// bisections). Deterministic: depends only on the points' order and coordinates. `voxel_m`
// receives the voxel size used (0 when nothing was dropped).
std::vector<size_t> DecimatePoints(const std::vector<ScenePoint>& points, size_t max_points,
                                   double* voxel_m = nullptr);

// The GLB file's bytes. Throws Error (prefixed by `name`) on inconsistent or non-finite input.
std::vector<uint8_t> EncodeGlb(const Scene& scene, const GlbOptions& options,
                               const std::filesystem::path& name = "map.glb");

// Writes EncodeGlb's bytes to `path` atomically (nothing is written on error).
void WriteGlb(const std::filesystem::path& path, const Scene& scene, const GlbOptions& options);
void WriteGlb(const std::filesystem::path& path, const Scene& scene, size_t max_scene_points);

}  // namespace strata::gltf
