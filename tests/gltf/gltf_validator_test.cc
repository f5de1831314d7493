// Khronos' reference validator (npm gltf-validator, run from Node by validate.mjs) on the scenes
// the writer produces: a real one (TUM fr3_cabinet RGB-D keyframes, every layer), an RGBA grid,
// a decimated cloud and the empty scene. Each must give 0 errors and 0 warnings.
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/file_io.h"
#include "formats/gltf/gltf.h"
#include "tests/gltf/real_scene.h"
#include "tests/support/testing.h"

namespace strata::gltf {
namespace {
namespace fs = std::filesystem;

#define NODE_TOOLS_OR_SKIP()                                                \
  do {                                                                      \
    std::string why;                                                        \
    if (!testing::NodeToolsPresent(::strata::testing::SourceDir(), &why)) { \
      if (testing::ToolsRequired()) FAIL() << why << " (required on CI)";   \
      GTEST_SKIP() << why;                                                  \
    }                                                                       \
  } while (0)

// Validates `files`; returns the report line of each file by name.
std::map<std::string, nlohmann::json> Validate(const std::vector<fs::path>& files) {
  std::string command =
      "node '" + (::strata::testing::SourceDir() / "tests/gltf/validate.mjs").string() + "'";
  for (const fs::path& f : files) command += " '" + f.string() + "'";
  const auto result = ::strata::testing::RunCommand(command);
  EXPECT_EQ(result.exit_code, 0) << result.output;
  std::map<std::string, nlohmann::json> reports;
  std::istringstream lines(result.output);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    const nlohmann::json report = nlohmann::json::parse(line);
    reports[fs::path(report["file"].get<std::string>()).filename().string()] = report;
  }
  return reports;
}

// Prints each report and expects 0 errors and 0 warnings in it.
void ExpectClean(const std::map<std::string, nlohmann::json>& reports, size_t files) {
  ASSERT_EQ(reports.size(), files);
  for (const auto& [name, report] : reports) {
    EXPECT_EQ(report["errors"], 0) << name << ": " << report.dump(1);
    EXPECT_EQ(report["warnings"], 0) << name << ": " << report.dump(1);
    std::cout << name << ": " << report["errors"] << " errors, " << report["warnings"]
              << " warnings, " << report["infos"] << " infos, " << report["hints"]
              << " hints (validator " << report["validator"].get<std::string>() << ")\n";
    for (const auto& m : report["messages"]) std::cout << "  " << m.get<std::string>() << "\n";
  }
}

TEST(GltfValidator, RealSceneHasNoErrorsAndNoWarnings) {
  STRATA_DATA_OR_SKIP(cabinet, "tum_fr3_cabinet_kf");
  NODE_TOOLS_OR_SKIP();
  const fs::path dir = ::strata::testing::ScratchDir();

  testing::RealSceneStats stats;
  const Scene real = testing::CabinetScene(cabinet, &stats);
  EXPECT_EQ(stats.keyframes, 29u);
  EXPECT_GT(real.points.size(), 200000u);
  EXPECT_GT(stats.ground_points, 10000u);
  EXPECT_GT(stats.obstacle_points, 100000u);
  ASSERT_FALSE(real.loop_closures.empty());
  GlbOptions options;
  options.max_scene_points = 100000;
  double voxel_m = 0.0;
  const size_t kept = DecimatePoints(real.points, options.max_scene_points, &voxel_m).size();
  EXPECT_LE(kept, 100000u);
  EXPECT_GT(kept, 97000u);  // a surface cloud: the voxel search must not overshoot
  std::cout << "cabinet decimation: " << real.points.size() << " -> " << kept << " points, voxel "
            << voxel_m << " m\n";
  WriteGlb(dir / "cabinet.glb", real, options);
  EXPECT_EQ(ReadFileBytes(dir / "cabinet.glb"), EncodeGlb(real, options));  // deterministic

  Scene sparse = real;
  sparse.grid = SceneGrid{};
  sparse.path.clear();
  sparse.loop_closures.clear();
  options.max_scene_points = 1000;
  WriteGlb(dir / "decimated.glb", sparse, options);

  ExpectClean(Validate({dir / "cabinet.glb", dir / "decimated.glb"}), 2);
  std::cout << "cabinet: " << real.points.size() << " points (" << stats.ground_points
            << " ground), grid " << real.grid.width << "x" << real.grid.height << ", "
            << real.loop_closures.size() << " loop closures, " << fs::file_size(dir / "cabinet.glb")
            << " bytes\n";
}

TEST(GltfValidator, SyntheticScenesHaveNoErrorsAndNoWarnings) {
  NODE_TOOLS_OR_SKIP();
  const fs::path dir = ::strata::testing::ScratchDir();
  GlbOptions options;

  // Every layer, an RGB grid, a label outside 0/1, two markers with the same name, and a
  // power-of-two texture (no NPOT info).
  Scene full;
  full.grid.width = 8;
  full.grid.height = 4;
  full.grid.resolution_m = 0.25;
  full.grid.origin_m = {-1.0, -0.5};
  for (int i = 0; i < 8 * 4 * 3; ++i) full.grid.rgba_or_gray.push_back(static_cast<uint8_t>(7 * i));
  full.points = {{{0.1f, 0.2f, 0.0f}, 1, 2, 3, 0},
                 {{0.5f, 0.2f, 1.0f}, 200, 100, 50, 1},
                 {{0.9f, 0.2f, 0.4f}, 9, 9, 9, 7}};
  full.markers = {{"door", {0, 0, 0}}, {"door", {1, 0, 0}}};
  full.trajectory = {{0, 0, 0}, {0.5, 0.1, 0}, {1, 0, 0}};
  full.session_trajectories = {{1, {{0, 1, 0}, {1, 1, 0}}}, {2, {{0, 2, 0}, {1, 2, 0}}}};
  full.loop_closures = {{{0, 0, 0}, {1, 0, 0}}};
  full.path = {{1, 0, 0}, {0, 0, 0}};
  SceneChange appeared{1, true, 0, 1, 0.0125, {}}, gone{2, false, 0, 1, 0.125, {}};
  appeared.rectangles = {{{0.0, 0.0}, {0.25, 0.05}}};
  gone.rectangles = {{{0.5, 0.5}, {1.0, 0.6}}, {{0.5, 0.6}, {0.75, 0.65}}};
  full.changes = {appeared, gone};
  WriteGlb(dir / "full.glb", full, options);

  // RGBA grid and one marker; a single-pose trajectory (not drawn), so a later session's
  // trajectory goes under a trajectory group node.
  Scene rgba;
  rgba.grid.width = 3;
  rgba.grid.height = 2;
  rgba.grid.resolution_m = 1.0;
  rgba.grid.rgba_or_gray.assign(3 * 2 * 4, 200);
  rgba.markers = {{"only", {1, 1, 0}}};
  rgba.trajectory = {{0, 0, 0}};
  rgba.session_trajectories = {{1, {{0, 0, 0}, {1, 1, 0}}}};
  WriteGlb(dir / "rgba_grid.glb", rgba, options);

  WriteGlb(dir / "empty.glb", Scene{}, options);
  ExpectClean(Validate({dir / "full.glb", dir / "rgba_grid.glb", dir / "empty.glb"}), 3);
}

TEST(GltfValidator, ValidatorCatchesABrokenFile) {
  // The check must be able to fail: a GLB whose JSON declares a buffer larger than its BIN chunk.
  NODE_TOOLS_OR_SKIP();
  const fs::path dir = ::strata::testing::ScratchDir();
  Scene scene;
  scene.trajectory = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}};
  std::vector<uint8_t> glb = EncodeGlb(scene, GlbOptions{});
  // Drop the last 4 bytes of the BIN chunk and fix the lengths so the container stays parseable.
  ASSERT_GT(glb.size(), 100u);
  glb.erase(glb.end() - 4, glb.end());
  auto put = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) glb[at + i] = static_cast<uint8_t>(v >> (8 * i));
  };
  const uint32_t json_length = glb[12] | glb[13] << 8 | glb[14] << 16 | glb[15] << 24;
  const size_t bin = 20 + json_length;
  const uint32_t bin_length =
      glb[bin] | glb[bin + 1] << 8 | glb[bin + 2] << 16 | glb[bin + 3] << 24;
  put(8, static_cast<uint32_t>(glb.size()));
  put(bin, bin_length - 4);
  WriteFileAtomic(dir / "broken.glb",
                  std::string_view(reinterpret_cast<const char*>(glb.data()), glb.size()));
  const auto reports = Validate({dir / "broken.glb"});
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_GT(reports.at("broken.glb")["errors"].get<int>(), 0) << reports.at("broken.glb").dump(1);
}

}  // namespace
}  // namespace strata::gltf
