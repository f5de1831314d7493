#pragma once
// map.glb with the planned path as the scene's "path" layer (formats/gltf), beside the grid, the
// cloud's obstacle points, the markers and the trajectory the route was planned on.
#include <filesystem>

#include "stages/route/route.h"

namespace strata::route {

void WriteRouteScene(const std::filesystem::path& path, const Map& map, const RouteResult& result);

}  // namespace strata::route
