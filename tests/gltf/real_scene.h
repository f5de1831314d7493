#pragma once
// A complete scene made from real data, for the validator and viewer tests: the TUM RGB-D
// fr3_cabinet keyframes (real Kinect depth + colour, motion-capture camera poses) back-projected
// into the world frame (mocap, Z up), shifted so the floor is z = 0.
//   points     every 4th pixel of every keyframe with depth in 0.3-4 m, true colour; label 0
//              (ground) within 6 cm of the floor, else 1 (obstacle)
//   grid       5 cm cells over the cloud: occupied where >= 2 obstacle points lie between 0.1 and
//              1.5 m, free where ground points are, unknown elsewhere (nav2 map_saver pixels)
//   trajectory the camera positions; loop closures: keyframe pairs >= 8 apart whose camera
//              positions are within `loop_radius_m`; markers at the first and last camera
//              position on the floor and at the centroid of the obstacle points; path: the floor
//              projections of keyframes 0, 14 and 28.
#include <filesystem>

#include "formats/gltf/gltf.h"

namespace strata::gltf::testing {

struct RealSceneStats {
  size_t keyframes = 0;
  size_t ground_points = 0;
  size_t obstacle_points = 0;
  double floor_z_m = 0.0;  // the mocap z of the floor that was shifted to 0
};

// Builds the scene from DATA/tum_fr3_cabinet_kf (`dir`). Throws Error on unreadable files.
Scene CabinetScene(const std::filesystem::path& dir, RealSceneStats* stats = nullptr,
                   double loop_radius_m = 1.0);

// True when node and the npm packages (viewer/node_modules, installed by `make deps`) are
// present. When they are not, `why` says what is missing.
bool NodeToolsPresent(const std::filesystem::path& source_dir, std::string* why);

// True on CI (CI=true): a missing tool must fail the test there rather than skip it.
bool ToolsRequired();

}  // namespace strata::gltf::testing
