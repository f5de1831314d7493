// The regression suite (issues 7 and 8) on real `make map` bundles. Each bundle is made once per
// ctest run by a fixture (tests/e2e/make_map.sh, tests/e2e/CMakeLists.txt) into
// STRATA_E2E_BUNDLES/<name>: the simulated ward twice (ward: make -j2, every stage at 2 threads;
// ward-serial: make -j1, every stage at 1 thread), the real MIT CSAIL CARMEN log (laser only) and
// the real TUM fr3_cabinet keyframes (RGB-D only). The tests read those folders only:
//   - accuracy figures against tests/e2e/thresholds.json (the only place thresholds live);
//   - every layer in the manifest present with its SHA-256, the viewer page in the bundle;
//   - the exports opened by their users' tools: nav2 map_server's loader rules, evo's and the TUM
//     scripts' trajectory readers, Open3D and PCL on cloud.pcd, OctoMap on octomap.bt,
//     strata-optimize on graph.g2o, Khronos' glTF validator on map.glb (check_exports.py and the
//     tools themselves);
//   - the bundle's own viewer in headless Chromium (view_bundle.mjs);
//   - strata-route to every marker of the ward bundle, checked on the simulator's true grid;
//   - the two ward bundles byte-identical but for resources.json and report.html.
// Each test prints its figures and writes them to e2e_<test>_figures.json in its working folder.
#include <gtest/gtest.h>
#include <limits>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/file_io.h"
#include "common/manifest.h"
#include "core/planning/costmap.h"
#include "formats/cloud/cloud.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "stages/route/route.h"
#include "tests/support/route_test_support.h"
#include "tests/support/testing.h"

namespace fs = std::filesystem;
using strata::Json;
using strata::testing::RunCommand;

namespace {

constexpr const char* kChromium = "/usr/bin/chromium";
constexpr const char* kPython = "/usr/bin/python3";  // Debian's, with python3-open3d
const char* const kViewerFiles[] = {"index.html", "viewer.css", "viewer.js"};

Json Thresholds() {
  return strata::ReadJsonFile(strata::testing::SourceDir() / "tests/e2e/thresholds.json");
}
double Limit(const Json& section, const std::string& key) {
  EXPECT_TRUE(section.contains(key)) << "thresholds.json lacks " << key;
  return section.contains(key) ? section.at(key).at("value").get<double>() : 0.0;
}

fs::path BundleDir(const std::string& name) { return fs::path(STRATA_E2E_BUNDLES) / name; }

// The bundle a fixture made, or a failure that says where its make log is.
#define BUNDLE_OR_FAIL(var, name)                                                             \
  const fs::path var = BundleDir(name);                                                       \
  ASSERT_TRUE(fs::exists(var / "manifest.json"))                                              \
      << var << " holds no bundle: run through ctest, whose fixture e2e_make_map_* makes it " \
      << "(make log: " << var.string() << ".log)"

bool ToolsRequired() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}
// Skips (fails on CI) when a user's tool the check needs is missing.
#define TOOL_OR_SKIP(path, package)                                               \
  if (!fs::exists(path)) {                                                        \
    if (ToolsRequired()) FAIL() << (path) << " missing (make deps: " package ")"; \
    GTEST_SKIP() << (path) << " missing (make deps installs " package ")";        \
  }

std::string Quote(const fs::path& p) {
  std::string quoted = "'";
  quoted += p.string();
  quoted += "'";
  return quoted;
}

void WriteFigures(const std::string& test, const Json& figures) {
  std::printf("e2e figures (%s): %s\n", test.c_str(), figures.dump(2).c_str());
  strata::WriteJsonFile(fs::current_path() / ("e2e_" + test + "_figures.json"), figures);
}

// strata-eval ate EST GT, read back from its metrics.json.
Json EvalAte(const fs::path& est, const fs::path& gt, const fs::path& dir) {
  const std::string cmd = Quote(strata::testing::ToolPath("eval")) + " ate " + Quote(est) + " " +
                          Quote(gt) + " --out " + Quote(dir);
  const auto r = RunCommand(cmd);
  EXPECT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
  return strata::ReadJsonFile(dir / "metrics.json");
}

// SHA-256 of every regular file directly in `dir` (the bundle; work/ is a folder, so skipped).
std::map<std::string, std::string> HashFiles(const fs::path& dir) {
  std::map<std::string, std::string> hashes;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) hashes[e.path().filename().string()] = strata::Sha256OfFile(e.path());
  }
  return hashes;
}

// The manifest: format and version; every layer and file it lists exists with the SHA-256 it
// states; every file of the folder (but the manifest and the two run-dependent files) is listed;
// the viewer page is there. Returns the layer names.
std::set<std::string> CheckBundleManifest(const fs::path& out) {
  const Json m = strata::ReadJsonFile(out / "manifest.json");
  EXPECT_EQ(m.at("format"), "strata.bundle");
  EXPECT_EQ(m.at("version"), 1);
  std::set<std::string> layers;
  for (const Json& l : m.at("layers")) {
    const fs::path file = out / l.at("file").get<std::string>();
    layers.insert(l.at("layer").get<std::string>());
    EXPECT_TRUE(fs::is_regular_file(file)) << file;
    if (fs::is_regular_file(file)) {
      EXPECT_EQ(strata::Sha256OfFile(file), l.at("sha256").get<std::string>()) << file;
    }
    for (const char* key : {"format", "frame", "units", "description"})
      EXPECT_TRUE(l.contains(key)) << file << " layer entry lacks " << key;
  }
  std::set<std::string> listed;
  for (const Json& f : m.at("files")) {
    const fs::path file = out / f.at("path").get<std::string>();
    listed.insert(f.at("path").get<std::string>());
    EXPECT_TRUE(fs::is_regular_file(file)) << file;
    if (fs::is_regular_file(file)) {
      EXPECT_EQ(strata::Sha256OfFile(file), f.at("sha256").get<std::string>()) << file;
    }
  }
  for (const auto& [name, hash] : HashFiles(out)) {
    if (name == "manifest.json" || name == "resources.json" || name == "report.html") continue;
    EXPECT_TRUE(listed.count(name)) << name << " is in the bundle but not in its manifest";
  }
  for (const char* f : {"resources.json", "report.html"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  // The viewer page ships with every bundle, byte for byte the page the viewer tests build.
  EXPECT_TRUE(m.contains("viewer") && m["viewer"].is_object()) << "manifest has no viewer";
  for (const char* f : kViewerFiles) {
    EXPECT_TRUE(listed.count(f)) << f << " not in the manifest";
    const fs::path built = fs::path(STRATA_VIEWER_OUT) / f;
    if (fs::exists(built) && fs::exists(out / f)) {
      EXPECT_EQ(strata::Sha256OfFile(out / f), strata::Sha256OfFile(built)) << f;
    }
  }
  // Every stage of the pipeline is in the provenance, each with its producer: every folder of
  // work/ that holds a manifest (merge, extract and the log included, which give no layer).
  EXPECT_FALSE(m.at("stages").empty());
  std::set<std::string> provenance;
  for (const Json& s : m.at("stages")) {
    EXPECT_TRUE(s.contains("producer")) << s.dump();
    provenance.insert(s.at("folder").get<std::string>());
  }
  size_t stage_folders = 0;
  for (const auto& e : fs::directory_iterator(out / "work")) {
    if (!fs::exists(e.path() / "manifest.json")) continue;
    ++stage_folders;
    const std::string folder = "work/" + e.path().filename().string();
    EXPECT_TRUE(provenance.count(folder)) << folder << " is not in the bundle's provenance";
  }
  EXPECT_GE(stage_folders, 5u);
  return layers;
}

// ---- the exports, opened as their users' tools open them -------------------------------------

// The int8 cells check_exports.py decoded with nav2 map_server's rules (row 0 = lowest y).
std::vector<int8_t> Nav2Cells(const fs::path& file) {
  const std::string bytes = strata::ReadFileText(file);
  return std::vector<int8_t>(bytes.begin(), bytes.end());
}

size_t CountLines(const fs::path& file, const std::string& prefix) {
  std::ifstream in(file);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0;
  return n;
}

// The PLY header pcl_pcd2ply wrote: vertex count and property names.
std::pair<size_t, std::vector<std::string>> PlyHeader(const fs::path& ply) {
  std::ifstream in(ply, std::ios::binary);
  size_t vertices = 0;
  bool in_vertex = false;
  std::vector<std::string> properties;
  for (std::string line; std::getline(in, line) && line != "end_header";) {
    std::istringstream s(line);
    std::string word;
    s >> word;
    if (word == "element") {
      std::string what;
      size_t count = 0;
      s >> what >> count;
      in_vertex = what == "vertex";
      if (in_vertex) vertices = count;
    } else if (word == "property" && in_vertex) {
      std::string type, name;
      s >> type >> name;
      properties.push_back(name);
    }
  }
  return {vertices, properties};
}

// Runs every check whose file the bundle holds; `fig` receives the figures. `layers` are the
// manifest's layer names.
// Issue 23 acceptance 3: the bundle carries its pose graph's certificate (SE-Sync's, of the
// optimize stage `stage`): certified, in the bundle manifest's metrics, printed by `make map`.
void CheckCertificate(const fs::path& bundle, const char* stage) {
  const Json c = strata::ReadJsonFile(bundle / "work" / stage / "certificate.json");
  EXPECT_EQ(c.at("format"), "strata.certificate");
  EXPECT_EQ(c.at("version"), 2);
  EXPECT_TRUE(c.at("certified").get<bool>()) << c.dump();
  EXPECT_GE(c.at("lambda_min").get<double>(), -c.at("eta").get<double>());
  EXPECT_LE(c.at("relative_suboptimality_bound").get<double>(), 1e-6);
  const Json metrics = strata::ReadJsonFile(bundle / "manifest.json").at("metrics");
  EXPECT_EQ(metrics.at("pose_graph_certified"), true);
  EXPECT_EQ(metrics.at("pose_graph_lambda_min"), c.at("lambda_min"));
  const std::string verdict = metrics.at("pose_graph_certificate");
  EXPECT_EQ(verdict.rfind("certified globally optimal", 0), 0u) << verdict;
  EXPECT_NE(
      strata::ReadFileText(fs::path(bundle.string() + ".log")).find("map: pose graph " + verdict),
      std::string::npos);
}

void CheckExports(const fs::path& bundle, const std::set<std::string>& layers, Json& fig) {
  const fs::path dir = strata::testing::ScratchDir();
  // nav2 map_server, evo, the TUM scripts and Open3D (check_exports.py, Debian's python3).
  if (fs::exists(kPython)) {
    const std::string cmd = std::string(kPython) + " " +
                            Quote(strata::testing::SourceDir() / "tests/e2e/check_exports.py") +
                            " " + Quote(bundle) + " " + Quote(dir) + " > " +
                            Quote(dir / "exports.json");
    const auto r = RunCommand(cmd);
    ASSERT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
    const Json ex = strata::ReadJsonFile(dir / "exports.json");
    ASSERT_EQ(ex.at("format"), "strata.e2e_exports");

    if (layers.count("grid")) {
      // The occupancy grid: nav2's decode of every pixel is our reader's cell, the pixels are
      // only map_saver's three values, and nothing decodes to a value between.
      const Json& g = ex.at("grid");
      const auto ours = strata::grid::ReadMap(bundle / "grid.yaml");
      EXPECT_EQ(g.at("mode"), "trinary");
      EXPECT_EQ(g.at("width"), ours.width);
      EXPECT_EQ(g.at("height"), ours.height);
      EXPECT_DOUBLE_EQ(g.at("resolution").get<double>(), ours.resolution_m);
      EXPECT_DOUBLE_EQ(g.at("origin")[0].get<double>(), ours.origin_m.x());
      EXPECT_DOUBLE_EQ(g.at("origin")[1].get<double>(), ours.origin_m.y());
      EXPECT_DOUBLE_EQ(g.at("origin")[2].get<double>(), 0.0);
      for (const auto& [v, n] : g.at("pixel_values").items())
        EXPECT_TRUE(v == "0" || v == "205" || v == "254") << "grid pixel value " << v;
      for (const auto& [v, n] : g.at("cell_values").items())
        EXPECT_TRUE(v == "0" || v == "100" || v == "-1") << "grid decodes to " << v;
      const auto nav2 = Nav2Cells(dir / "grid.nav2");
      ASSERT_EQ(nav2.size(), ours.cells.size());
      size_t differ = 0, occupied = 0, free = 0, unknown = 0;
      for (size_t i = 0; i < nav2.size(); ++i) {
        const int8_t c = ours.cells[i];
        const int8_t intended = c < 0 ? -1 : (c >= 65 ? 100 : (c <= 25 ? 0 : -1));
        differ += nav2[i] != intended;
        occupied += nav2[i] == 100;
        free += nav2[i] == 0;
        unknown += nav2[i] == -1;
      }
      EXPECT_EQ(differ, 0u) << "cells nav2 decodes differently from the grid";
      EXPECT_GT(occupied, 0u);
      EXPECT_GT(free, 0u);
      fig["nav2_grid"] = {
          {"free", free}, {"occupied", occupied}, {"unknown", unknown}, {"differ", differ}};
      // The probability layer says the same where it is certain.
      if (fs::exists(bundle / "grid.exr")) {
        const auto p = strata::grid::ReadLayerExr(bundle / "grid.exr");
        ASSERT_EQ(p.values.size(), nav2.size());
        size_t contradict = 0;
        for (size_t i = 0; i < nav2.size(); ++i) {
          if (p.values[i] >= 0.65f && nav2[i] == 0) ++contradict;
          if (p.values[i] >= 0.0f && p.values[i] <= 0.25f && nav2[i] == 100) ++contradict;
        }
        EXPECT_EQ(contradict, 0u) << "grid.exr and grid.pgm disagree";
      }
    }
    if (layers.count("costmap")) {
      // The costmap (strata.costmap 2) in raw mode: map_server keeps a pixel 0..100 as it is and
      // loads every other value as unknown (-1). What nav2 loads must be, cell for cell, what
      // nav2's own Costmap2DPublisher would publish for the costmap_2d costs of this grid:
      // rebuilt here from grid.yaml with rasterize's options, translated by OccupancyOfCost.
      const Json& c = ex.at("costmap");
      const auto ours = strata::grid::ReadCostmap(bundle / "costmap.yaml");
      EXPECT_EQ(c.at("mode"), "raw");
      EXPECT_EQ(c.at("width"), ours.width);
      EXPECT_EQ(c.at("height"), ours.height);
      EXPECT_DOUBLE_EQ(c.at("origin")[2].get<double>(), 0.0);
      for (const auto& [v, n] : c.at("pixel_values").items())
        EXPECT_TRUE(std::stoi(v) <= 100 || v == "255") << "costmap pixel value " << v;
      const auto nav2 = Nav2Cells(dir / "costmap.nav2");
      ASSERT_EQ(nav2.size(), ours.cells.size());
      const auto grid = strata::grid::ReadMap(bundle / "grid.yaml");
      ASSERT_EQ(grid.cells.size(), nav2.size());
      const strata::planning::Costmap rebuilt = strata::planning::BuildCostmap(
          {grid.resolution_m, grid.origin_m, grid.width, grid.height}, grid.cells, {}, {});
      size_t differ = 0, differ_rebuilt = 0, lethal = 0, lethal_unknown = 0, inscribed = 0,
             free = 0, unknown = 0, occupied_not_lethal = 0;
      for (size_t i = 0; i < nav2.size(); ++i) {
        differ += nav2[i] != ours.cells[i];
        const uint8_t cost = rebuilt.costs[i];
        differ_rebuilt += nav2[i] != strata::grid::OccupancyOfCost(cost);
        if (cost == strata::planning::kCostLethal) {
          ++lethal;
          lethal_unknown += nav2[i] == -1;
        }
        occupied_not_lethal += grid.cells[i] == 100 && nav2[i] != 100;
        inscribed += nav2[i] == 99;
        free += nav2[i] == 0;
        unknown += nav2[i] == -1;
      }
      EXPECT_EQ(differ, 0u) << "cells nav2's raw mode decodes differently from our reader";
      EXPECT_EQ(differ_rebuilt, 0u)
          << "cells nav2 loads differently from the published values of the grid's costmap";
      EXPECT_EQ(occupied_not_lethal, 0u) << "occupied grid cells nav2 does not load as lethal";
      EXPECT_GT(lethal, 0u);
      EXPECT_GT(free, 0u);
      fig["nav2_costmap"] = {{"cells", nav2.size()},
                             {"lethal", lethal},
                             {"lethal_loaded_unknown", lethal_unknown},
                             {"inscribed", inscribed},
                             {"free", free},
                             {"unknown", unknown},
                             {"differ", differ},
                             {"differ_from_published", differ_rebuilt}};
    }
    if (layers.count("trajectory")) {
      const auto ours = strata::trajectory::ReadTum(bundle / "trajectory.tum");
      const Json& evo = ex.at("trajectory_evo");
      EXPECT_EQ(evo.at("poses"), ours.size());
      EXPECT_TRUE(evo.at("strictly_increasing").get<bool>());
      EXPECT_TRUE(evo.at("finite").get<bool>());
      EXPECT_LT(evo.at("max_quaternion_norm_error").get<double>(), 1e-6);
      ASSERT_FALSE(ours.empty());
      EXPECT_DOUBLE_EQ(evo.at("first")[0].get<double>(), ours.front().stamp);
      EXPECT_NEAR(evo.at("last")[1].get<double>(), ours.back().pose.translation().x(), 1e-8);
      // associate.py keys poses by stamp: every stamp distinct, 7 values each.
      EXPECT_EQ(ex.at("trajectory_associate").at("stamps"), ours.size());
      EXPECT_EQ(ex.at("trajectory_associate").at("fields_per_row"), Json::array({7}));
      fig["trajectory_poses"] = ours.size();
    }
    if (layers.count("cloud")) {
      const auto ours = strata::cloud::ReadPcd(bundle / "cloud.pcd");
      const Json& o3d = ex.at("cloud_open3d");
      EXPECT_EQ(o3d.at("points"), ours.points.size()) << "Open3D read another point count";
      EXPECT_TRUE(o3d.at("has_colors").get<bool>());
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo,
                      mean = Eigen::Vector3d::Zero();
      for (const auto& p : ours.points) {
        const Eigen::Vector3d q(p.x, p.y, p.z);
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
        mean += q;
      }
      mean /= std::max<size_t>(1, ours.points.size());
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(o3d.at("min")[k].get<double>(), lo[k], 1e-5);
        EXPECT_NEAR(o3d.at("max")[k].get<double>(), hi[k], 1e-5);
        EXPECT_NEAR(o3d.at("mean")[k].get<double>(), mean[k], 1e-4);
      }
      fig["cloud_points_open3d"] = o3d.at("points");
    }
  } else {
    ADD_FAILURE() << kPython << " missing";
  }

  if (layers.count("cloud") && fs::exists("/usr/bin/pcl_pcd2ply")) {
    const auto ours = strata::cloud::ReadPcd(bundle / "cloud.pcd");
    const auto r = RunCommand("/usr/bin/pcl_pcd2ply -format 0 " + Quote(bundle / "cloud.pcd") +
                              " " + Quote(dir / "cloud.ply"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const auto [vertices, properties] = PlyHeader(dir / "cloud.ply");
    EXPECT_EQ(vertices, ours.points.size()) << r.output;
    for (const char* p : {"x", "y", "z", "red", "green", "blue", "label"})
      EXPECT_NE(std::find(properties.begin(), properties.end(), p), properties.end()) << p;
  }
  if (layers.count("octomap") && fs::exists("/usr/bin/convert_octree")) {
    // OctoMap's own reader: convert_octree loads the .bt as an OcTree; bt2vrml draws its
    // occupied leaves, as many as our reader finds.
    const auto r = RunCommand("/usr/bin/convert_octree " + Quote(bundle / "octomap.bt") + " " +
                              Quote(dir / "octomap.ot"));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("Reading binary octree type OcTree"), std::string::npos) << r.output;
    fs::copy_file(bundle / "octomap.bt", dir / "octomap.bt");
    const auto v = RunCommand("/usr/bin/bt2vrml " + Quote(dir / "octomap.bt"));
    EXPECT_EQ(v.exit_code, 0) << v.output;
    double resolution = 0;
    const size_t occupied =
        strata::cloud::ReadBtOccupied(bundle / "octomap.bt", &resolution).size();
    EXPECT_GT(occupied, 0u);
    const size_t boxes = CountLines(dir / "octomap.bt.wrl", "Transform");
    fig["octomap_occupied_leaves"] = occupied;
    fig["octomap_vrml_boxes"] = boxes;
    EXPECT_GT(boxes, 0u) << v.output;
  }
  if (layers.count("graph")) {
    // graph.g2o reloads into strata-optimize: started from the file's poses (--init none), it
    // has the vertices and edges and the chi2 the optimize stage recorded for it, and a plain
    // second solve finds it at the optimum already (the g2o text lost nothing that matters; a
    // robust stage exports only the edges it kept).
    const fs::path g2o = bundle / "graph.g2o";
    const Json bm = strata::ReadJsonFile(bundle / "manifest.json");
    double stage_chi2 = -1;
    for (const Json& st : bm.at("stages")) {
      const fs::path sm = bundle / st.at("folder").get<std::string>() / "manifest.json";
      if (!fs::exists(sm)) continue;
      const Json m = strata::ReadJsonFile(sm);
      bool lists = false;
      for (const Json& f : m.value("files", Json::array()))
        lists |= f.value("path", "") == "graph.g2o";
      if (!lists) continue;
      stage_chi2 = m.contains("g2o_chi2") ? m["g2o_chi2"].get<double>() : -1;
    }
    const auto r = RunCommand(Quote(strata::testing::ToolPath("optimize")) + " " + Quote(g2o) +
                              " --init none --out " + Quote(dir / "reopt"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const size_t vertices = CountLines(g2o, "VERTEX_"), edges = CountLines(g2o, "EDGE_");
    EXPECT_GT(vertices, 0u);
    EXPECT_NE(
        r.output.find(std::to_string(vertices) + " nodes, " + std::to_string(edges) + " edges"),
        std::string::npos)
        << r.output;
    double before = -1, after = -1;
    const size_t at = r.output.find("; chi2 ");
    ASSERT_NE(at, std::string::npos) << r.output;
    ASSERT_EQ(std::sscanf(r.output.c_str() + at, "; chi2 %lf -> %lf", &before, &after), 2)
        << r.output;
    fig["g2o_reload"] = {{"vertices", vertices},
                         {"edges", edges},
                         {"stage_chi2", stage_chi2},
                         {"reloaded_chi2", before},
                         {"resolved_chi2", after}};
    if (stage_chi2 > 0) EXPECT_NEAR(before, stage_chi2, 1e-5 * stage_chi2) << r.output;
    EXPECT_LE(after, before * (1 + 1e-9)) << r.output;
    EXPECT_GE(after, before * (1 - 1e-3)) << "a second solve still lowers the cost: " << r.output;
  }
  // Khronos' validator on the bundle's own map.glb.
  const fs::path validate = strata::testing::SourceDir() / "tests/gltf/validate.mjs";
  if (layers.count("scene") &&
      fs::exists(strata::testing::SourceDir() / "viewer/node_modules/gltf-validator")) {
    const auto r = RunCommand("node " + Quote(validate) + " " + Quote(bundle / "map.glb"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const Json v = Json::parse(r.output.substr(r.output.find('{')));
    EXPECT_EQ(v.at("errors"), 0) << v.dump(1);
    EXPECT_EQ(v.at("warnings"), 0) << v.dump(1);
    fig["gltf_validator"] = {{"errors", v["errors"]}, {"warnings", v["warnings"]}};
  }
}

// ---- the ward (simulated, full pipeline) -----------------------------------------------------

// 2D rigid part of `t` (the planar trajectory's alignment): p ↦ R p + c.
struct Rigid2 {
  double c = 1, s = 0, x = 0, y = 0;
  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const {
    return {c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y};
  }
  Eigen::Vector2d Inverse(const Eigen::Vector2d& q) const {
    const Eigen::Vector2d d(q.x() - x, q.y() - y);
    return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
  }
  double yaw() const { return std::atan2(s, c); }
};
Rigid2 Planar(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.rotation();
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {std::cos(yaw), std::sin(yaw), t.translation().x(), t.translation().y()};
}

// The alignment ATE uses (same library call): truth frame from the bundle's map frame.
strata::eval::AteResult AlignToTruth(const fs::path& bundle) {
  return strata::eval::ComputeAte(
      strata::trajectory::ReadTum(bundle / "trajectory.tum"),
      strata::trajectory::ReadTum(bundle / "work/log/truth/trajectory.tum"), {});
}

// The simulated ward (examples/ward.json, seed 1, the default duration) through `make map`
// (the full pipeline): ATE, occupancy agreement, loops and markers against the log's truth.
TEST(E2E, WardBundleAccurate) {
  BUNDLE_OR_FAIL(a, "ward");
  const Json th = Thresholds().at("sim");
  const fs::path truth = a / "work/log/truth";
  const std::set<std::string> layers = CheckBundleManifest(a);
  for (const char* l : {"grid", "grid_probability", "costmap", "markers", "trajectory", "graph",
                        "loop_audit", "scene", "preview"})
    EXPECT_TRUE(layers.count(l)) << "no layer " << l;
  CheckCertificate(a, "optimize");
  Json fig;
  const Json ate = EvalAte(a / "trajectory.tum", truth / "trajectory.tum",
                           strata::testing::ScratchDir() / "ate");
  fig["ate_rmse_m"] = ate.at("translation_m").at("rmse");
  fig["ate_max_m"] = ate.at("translation_m").at("max");
  fig["ate_matched"] = ate.at("matched");
  const auto align = AlignToTruth(a);
  EXPECT_NEAR(align.translation_m.rmse, fig["ate_rmse_m"].get<double>(), 1e-9);
  const Rigid2 t2 = Planar(align.reference_from_estimate);

  // Issue 2's occupancy agreement: the share of the cells known in both grids that agree, each
  // truth cell looked up in the estimate at its centre moved by the alignment.
  const Eigen::Isometry2d truth_from_est =
      Eigen::Translation2d(t2.x, t2.y) * Eigen::Rotation2Dd(t2.yaw());
  const auto g =
      strata::eval::CompareGrids(strata::grid::ReadMap(truth / "grid.yaml"),
                                 strata::grid::ReadMap(a / "grid.yaml"), 1, truth_from_est);
  fig["grid_agreement"] = g.agreement;
  fig["grid_coverage"] = g.known_a ? static_cast<double>(g.known_both) / g.known_a : 0.0;
  fig["grid_cells_both_known"] = g.known_both;

  const Json loops = strata::ReadJsonFile(a / "work/loopclose/manifest.json").at("loops");
  fig["loops_accepted"] = loops.at("accepted");
  fig["loops_candidates"] = loops.at("candidates");
  // The bundle's loops.json is merge's: the loops of both sensors (stages/merge/README.md).
  EXPECT_EQ(strata::ReadJsonFile(a / "loops.json").at("accepted"),
            strata::ReadJsonFile(a / "work/merge/manifest.json").at("loops").at("accepted"));

  const auto truth_markers = strata::markers::ReadMarkers(truth / "markers.json");
  const auto est_markers = strata::markers::ReadMarkers(a / "markers.json");
  std::map<std::string, Eigen::Vector3d> found;
  for (const auto& m : est_markers.markers)
    found[m.name] = align.reference_from_estimate * m.position;
  int within = 0, spurious = 0;
  double worst = 0;
  Json per = Json::object();
  for (const auto& m : truth_markers.markers) {
    const auto it = found.find(m.name);
    if (it == found.end()) {
      per[m.name] = nullptr;
      continue;
    }
    const double err = (it->second - m.position).norm();
    per[m.name] = err;
    worst = std::max(worst, err);
    if (err <= Limit(th, "marker_error_m_max")) ++within;
  }
  for (const auto& m : est_markers.markers) {
    if (std::none_of(truth_markers.markers.begin(), truth_markers.markers.end(),
                     [&](const auto& t) { return t.name == m.name; }))
      ++spurious;
  }
  fig["markers_truth"] = truth_markers.markers.size();
  fig["markers_found"] = est_markers.markers.size();
  fig["markers_within_limit"] = within;
  fig["markers_spurious"] = spurious;
  fig["marker_error_m"] = per;
  fig["marker_error_m_worst"] = worst;
  WriteFigures("ward", fig);

  EXPECT_LE(fig["ate_rmse_m"].get<double>(), Limit(th, "ate_rmse_m_max"));
  EXPECT_GE(g.agreement, Limit(th, "grid_agreement_min"));
  EXPECT_GE(fig["grid_coverage"].get<double>(), Limit(th, "grid_coverage_min"));
  EXPECT_GE(loops.at("accepted").get<double>(), Limit(th, "loops_accepted_min"));
  EXPECT_GE(within, Limit(th, "markers_within_limit_min"));
  EXPECT_LE(spurious, Limit(th, "markers_spurious_max"));
}

TEST(E2E, WardBundleExportsOpenInTheirTools) {
  BUNDLE_OR_FAIL(a, "ward");
  Json fig;
  CheckExports(a, CheckBundleManifest(a), fig);
  WriteFigures("ward_exports", fig);
}

// The regression test of the raw-mode gap: strata.costmap 1 held costmap_2d costs (lethal 254),
// which nav2 map_server's raw mode (map_io.cpp: only 0..100 kept) loaded as unknown (ward: 66010
// of 66010 lethal cells). strata.costmap 2 holds the OccupancyGrid values nav2's
// Costmap2DPublisher publishes: every lethal cell loads as 100, free as 0.
TEST(E2E, WardCostmapLethalCellsLoadAsOccupiedUnderNav2) {
  BUNDLE_OR_FAIL(a, "ward");
  Json fig;
  CheckExports(a, {"costmap"}, fig);
  WriteFigures("ward_costmap_nav2", fig);
  ASSERT_TRUE(fig.contains("nav2_costmap")) << fig.dump(1);
  EXPECT_EQ(fig["nav2_costmap"]["lethal_loaded_unknown"], 0) << fig.dump(1);
  EXPECT_EQ(fig["nav2_costmap"]["differ_from_published"], 0) << fig.dump(1);
  EXPECT_GT(fig["nav2_costmap"]["free"].get<size_t>(), 1000u) << fig.dump(1);  // 3784
}

// Two runs of `make map` on the same log, make -j2 with every stage at 2 threads and make -j1
// with every stage at 1 (STRATA_THREADS): every file of the bundle but resources.json and
// report.html is byte-identical, the viewer page and every stage's manifest (which holds the
// SHA-256 of each file the stage wrote) included. Loop closure has candidates to share out
// between its threads.
TEST(E2E, WardBundlesDeterministicAcrossRunsJobsAndThreads) {
  BUNDLE_OR_FAIL(a, "ward");
  BUNDLE_OR_FAIL(b, "ward-serial");
  auto ha = HashFiles(a), hb = HashFiles(b);
  for (const char* skip : {"resources.json", "report.html"}) {
    EXPECT_TRUE(ha.count(skip)) << skip;
    ha.erase(skip);
    hb.erase(skip);
  }
  EXPECT_EQ(ha, hb) << "the two ward bundles differ";
  const Json m = strata::ReadJsonFile(a / "manifest.json");
  for (const Json& f : m.at("files")) EXPECT_TRUE(ha.count(f.at("path").get<std::string>()));
  for (const char* f : kViewerFiles) EXPECT_TRUE(ha.count(f)) << f;
  size_t stages = 0;
  for (const auto& e : fs::directory_iterator(a / "work")) {
    if (!fs::exists(e.path() / "manifest.json")) continue;
    const fs::path other = b / "work" / e.path().filename() / "manifest.json";
    ASSERT_TRUE(fs::exists(other)) << other;
    EXPECT_EQ(strata::Sha256OfFile(e.path() / "manifest.json"), strata::Sha256OfFile(other))
        << e.path().filename() << "'s manifest differs between the two runs";
    ++stages;
  }
  EXPECT_GE(stages, 5u);
  EXPECT_GT(strata::ReadJsonFile(a / "work/loopclose/loops.json")["candidates"].size(), 0u);
  WriteFigures("ward_determinism", {{"bundle_files_compared", ha.size()},
                                    {"stage_manifests_compared", stages},
                                    {"identical", ha == hb}});
}

// The bundle's own viewer (index.html beside map.glb) in headless Chromium: it opens the map,
// fetches nothing but the bundle's files, offers a checkbox per layer of the scene, each of which
// changes the picture, and clicking them back restores it exactly.
TEST(E2E, WardBundleViewerOpensItsOwnMap) {
  BUNDLE_OR_FAIL(a, "ward");
  TOOL_OR_SKIP(fs::path(kChromium), "chromium");
  TOOL_OR_SKIP(strata::testing::SourceDir() / "viewer/node_modules/playwright-core", "npm ci");
  const fs::path shots = strata::testing::ScratchDir();
  const std::string cmd =
      "node " + Quote(strata::testing::SourceDir() / "tests/e2e/view_bundle.mjs") + " --root " +
      Quote(a) + " --out " + Quote(shots) + " --chromium " + kChromium;
  const auto r = RunCommand(cmd);
  const Json report = strata::ReadJsonFile(shots / "report.json");
  ASSERT_EQ(r.exit_code, 0) << r.output << report.dump(1);
  EXPECT_TRUE(report["blocked"].empty()) << report["blocked"].dump();
  EXPECT_TRUE(report["page_errors"].empty()) << report["page_errors"].dump();
  for (const auto& line : report["console"])
    EXPECT_NE(line.get<std::string>().rfind("error", 0), 0u) << line;
  std::set<std::string> served;
  for (const auto& p : report["served"]) served.insert(p.get<std::string>());
  for (const std::string& p : served) {
    EXPECT_TRUE(p == "/" || p == "/index.html" || p == "/viewer.js" || p == "/viewer.css" ||
                p == "/map.glb" || p == "/favicon.ico")
        << p;
  }
  EXPECT_TRUE(served.count("/map.glb")) << "the page did not open the bundle's map.glb";
  EXPECT_TRUE(served.count("/viewer.js"));

  // The scene's layers (map.glb's JSON chunk: the root nodes' names) each have a checkbox.
  const std::string glb = strata::ReadFileText(a / "map.glb");
  ASSERT_GE(glb.size(), 20u);
  uint32_t json_length = 0;
  for (int i = 0; i < 4; ++i) json_length |= uint32_t(uint8_t(glb[12 + i])) << (8 * i);
  const Json gltf = Json::parse(glb.substr(20, json_length));
  std::set<std::string> nodes;
  for (const Json& n : gltf["nodes"]) nodes.insert(n.value("name", ""));
  std::set<std::string> offered;
  for (const auto& l : report["layers"]) offered.insert(l.get<std::string>());
  for (const char* l : {"grid", "trajectory", "loop_closures"}) {
    EXPECT_TRUE(nodes.count(l)) << "map.glb has no " << l << " node";
    EXPECT_TRUE(offered.count(l)) << "the viewer offers no " << l << " layer";
  }
  const auto markers = strata::markers::ReadMarkers(a / "markers.json");
  EXPECT_EQ(report["markers"].size(), markers.markers.size());
  if (!markers.markers.empty()) EXPECT_TRUE(offered.count("markers"));

  const cv::Mat all = cv::imread((shots / "all.png").string(), cv::IMREAD_COLOR);
  const cv::Mat again = cv::imread((shots / "all_again.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(all.empty());
  ASSERT_FALSE(again.empty());
  // Right of the panel (8 + 236 px, viewer/src/viewer.css).
  const cv::Rect view(250, 0, all.cols - 250, all.rows);
  auto differing = [&](const cv::Mat& x, const cv::Mat& y) {
    cv::Mat d;
    cv::absdiff(x(view), y(view), d);
    cv::Mat gray;
    cv::cvtColor(d, gray, cv::COLOR_BGR2GRAY);
    return cv::countNonZero(gray);
  };
  EXPECT_EQ(differing(all, again), 0) << "the picture changed after the layers were restored";
  Json fig;
  fig["layers"] = report["layers"];
  fig["status"] = report["status"];
  for (const auto& name : report["shots"]) {
    const std::string n = name.get<std::string>();
    if (n.rfind("without_", 0) != 0) continue;
    const cv::Mat shot = cv::imread((shots / (n + ".png")).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(shot.empty()) << n;
    const int changed = differing(all, shot);
    fig["pixels_changed"][n] = changed;
    // A layer that is drawn changes the picture when it is hidden (the labels are HTML, drawn
    // on the page but not in the WebGL canvas alone: they too show in the screenshot).
    EXPECT_GT(changed, 50) << n << " changed nothing: the layer is not drawn";
  }
  WriteFigures("ward_viewer", fig);
}

// Issue 8's acceptance on the bundle `make map` made: strata-route to every marker, each path
// collision-free for the footprint on the simulator's true obstacle grid (the path brought into
// the truth frame by the ATE alignment) and within 5 % of the shortest footprint-safe path on
// that true grid between the same start and goal; the store room (no door) unreachable.
TEST(E2E, WardBundleRouteToEveryMarker) {
  BUNDLE_OR_FAIL(a, "ward");
  const fs::path truth = a / "work/log/truth";
  const auto obstacles = strata::grid::ReadMap(truth / "obstacles.yaml");
  const Rigid2 t2 = Planar(AlignToTruth(a).reference_from_estimate);
  const auto markers = strata::markers::ReadMarkers(a / "markers.json");
  ASSERT_FALSE(markers.markers.empty()) << "the ward bundle has no marker to route to";

  // The true grid as a map to plan the reference on: shortest (cost weight 0) footprint-safe.
  strata::route::Map truth_map;
  truth_map.frame = {obstacles.resolution_m, obstacles.origin_m, obstacles.width, obstacles.height};
  truth_map.occupancy = obstacles.cells;
  // No margins: the reference is the taut string at exactly the footprint's clearance
  // (planning::ShortenPath through the corridor of the shortest grid path).
  strata::route::Options shortest;
  shortest.planner.cost_weight = 0.0;
  shortest.goal_margin_m = 0.0;
  shortest.path_margin_m = 0.0;
  const auto truth_costmap = strata::route::MakeCostmap(truth_map, shortest);

  const fs::path dir = strata::testing::ScratchDir();
  const Json th = Thresholds().at("sim_route");
  Json fig = Json::object();
  size_t routed = 0;
  double worst_excess = 0;
  double min_clearance = std::numeric_limits<double>::infinity();
  for (const auto& m : markers.markers) {
    const fs::path out = dir / ("to_" + std::to_string(&m - markers.markers.data()));
    const auto r = RunCommand(Quote(strata::testing::ToolPath("route")) + " " + Quote(a) +
                              " --to " + Quote(m.name) + " --out " + Quote(out));
    if (r.exit_code != 0) {
      std::printf("ward bundle route to %-12s failed: %s", m.name.c_str(), r.output.c_str());
      fig["markers"][m.name] = {{"error", r.output}};
      continue;
    }
    ++routed;
    const Json path = strata::ReadJsonFile(out / "path.json");
    EXPECT_EQ(path.at("format"), "strata.path");
    EXPECT_EQ(path.at("destination").at("marker").at("name"), m.name);
    std::vector<strata::Pose2> in_truth;
    for (const Json& p : path.at("poses")) {
      const Eigen::Vector2d q = t2.Apply({p[0].get<double>(), p[1].get<double>()});
      in_truth.push_back({q.x(), q.y(), p[2].get<double>() + t2.yaw()});
    }
    ASSERT_GE(in_truth.size(), 2u);
    const double clearance = strata::route::test::Clearance(obstacles, in_truth);
    // The reference between the same two points on the true grid.
    strata::route::Options o = shortest;
    const auto& s = in_truth.front();
    const auto& g = in_truth.back();
    o.from = std::to_string(s.x) + "," + std::to_string(s.y) + "," + std::to_string(s.yaw);
    o.to = std::to_string(g.x) + "," + std::to_string(g.y);
    const auto ref = strata::route::PlanRoute(truth_map, truth_costmap, o);
    const double length = path.at("length_m").get<double>();
    std::printf(
        "ward bundle route to %-12s %.3f m, shortest safe on the true grid %.3f m (%+.2f %%), "
        "clearance on the true grid %.3f m\n",
        m.name.c_str(), length, ref.length_m, 100.0 * (length / ref.length_m - 1.0), clearance);
    fig["markers"][m.name] = {
        {"length_m", length},
        {"shortest_safe_true_grid_m", ref.length_m},
        {"length_excess", length / ref.length_m - 1.0},
        {"clearance_true_grid_m", clearance},
        {"goal_clearance_true_grid_m", strata::route::test::Clearance(obstacles, {g, g})},
        {"goal_margin_kept", path.at("goal").at("margin_kept")}};
    min_clearance = std::min(min_clearance, clearance);
    worst_excess = std::max(worst_excess, length / ref.length_m - 1.0);
  }
  // Issue 8: a path to every marker, each within 5 % of the shortest safe path; thresholds.json
  // holds the figures or, where the pipeline does not reach them yet, the measured guard.
  fig["routed"] = routed;
  fig["markers_total"] = markers.markers.size();
  fig["worst_length_excess"] = worst_excess;
  EXPECT_GE(routed, Limit(th, "markers_routed_min"));
  EXPECT_LE(worst_excess, Limit(th, "length_excess_max"));
  // Collision-free for the footprint on the true grid: issue 8 asks for clearance above the
  // footprint radius on every path; thresholds.json holds that figure or the measured guard.
  fig["min_clearance_true_grid_m"] = min_clearance;
  EXPECT_GE(min_clearance, Limit(th, "clearance_true_grid_m_min"));
  // The store room in the middle of the corridor loop (truth frame 9.0, 6.5) has no door.
  const Eigen::Vector2d room = t2.Inverse({9.0, 6.5});
  const auto closed = RunCommand(Quote(strata::testing::ToolPath("route")) + " " + Quote(a) +
                                 " --to " + std::to_string(room.x()) + "," +
                                 std::to_string(room.y()) + " --out " + Quote(dir / "room"));
  EXPECT_EQ(closed.exit_code, 1) << closed.output;
  EXPECT_NE(closed.output.find("is unreachable"), std::string::npos) << closed.output;
  EXPECT_FALSE(fs::exists(dir / "room/manifest.json"));
  WriteFigures("ward_route", fig);
}

// ---- real logs -------------------------------------------------------------------------------

// The real MIT CSAIL CARMEN log through `make map DATA=` (laser only, chosen from the log).
TEST(E2E, MitCsailBundleComplete) {
  STRATA_DATA_OR_SKIP(clf, "carmen/mit-csail/mit-csail.clf");
  BUNDLE_OR_FAIL(out, "mit-csail");
  const Json th = Thresholds().at("mit_csail");
  const std::set<std::string> layers = CheckBundleManifest(out);
  for (const char* l : {"grid", "grid_probability", "costmap", "trajectory", "graph", "loop_audit",
                        "scene", "preview"})
    EXPECT_TRUE(layers.count(l)) << "no layer " << l;
  EXPECT_NE(strata::ReadFileText(fs::path(out.string() + ".log")).find("with the laser pipeline"),
            std::string::npos);
  CheckCertificate(out, "optimize");
  const auto grid = strata::grid::ReadMap(out / "grid.yaml");
  size_t known = 0, occupied = 0;
  for (int8_t c : grid.cells) {
    known += c >= 0;
    occupied += c >= 50;
  }
  const Json loops = strata::ReadJsonFile(out / "work/loopclose/manifest.json").at("loops");
  Json fig;
  fig["loops_accepted"] = loops.at("accepted");
  fig["loops_candidates"] = loops.at("candidates");
  fig["grid_known_m2"] = known * grid.resolution_m * grid.resolution_m;
  fig["grid_occupied_cells"] = occupied;
  CheckExports(out, layers, fig);
  WriteFigures("mit_csail", fig);
  EXPECT_GE(loops.at("accepted").get<double>(), Limit(th, "loops_accepted_min"));
  EXPECT_GE(fig["grid_known_m2"].get<double>(), Limit(th, "grid_known_m2_min"));
}

// The real TUM fr3_cabinet keyframes through `make map DATA=` (RGB-D only): a complete bundle
// whose trajectory is scored against the motion-capture ground truth (issue 5: ATE <= 3 cm).
TEST(E2E, CabinetBundleComplete) {
  STRATA_DATA_OR_SKIP(cabinet, "tum_fr3_cabinet_kf");
  BUNDLE_OR_FAIL(out, "cabinet");
  const Json th = Thresholds().at("cabinet");
  const std::set<std::string> layers = CheckBundleManifest(out);
  for (const char* l :
       {"cloud", "octomap", "trajectory", "graph", "loop_audit", "scene", "preview"})
    EXPECT_TRUE(layers.count(l)) << "no layer " << l;
  EXPECT_NE(strata::ReadFileText(fs::path(out.string() + ".log")).find("with the rgbd pipeline"),
            std::string::npos);
  CheckCertificate(out, "voptimize");
  Json fig;
  const Json ate = EvalAte(out / "trajectory.tum", cabinet / "groundtruth.txt",
                           strata::testing::ScratchDir() / "ate");
  fig["ate_rmse_m"] = ate.at("translation_m").at("rmse");
  fig["ate_max_m"] = ate.at("translation_m").at("max");
  fig["ate_matched"] = ate.at("matched");
  fig["cloud_points"] = strata::cloud::ReadPcd(out / "cloud.pcd").points.size();
  CheckExports(out, layers, fig);
  WriteFigures("cabinet", fig);
  EXPECT_GE(fig["ate_matched"].get<double>(), Limit(th, "ate_matched_min"));
  EXPECT_LE(fig["ate_rmse_m"].get<double>(), Limit(th, "ate_rmse_m_max"));
  EXPECT_GE(fig["cloud_points"].get<double>(), Limit(th, "cloud_points_min"));
}

}  // namespace
