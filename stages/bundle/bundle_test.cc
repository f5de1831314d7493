#include "stages/bundle/bundle.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "core/truth/trajectory_error.h"
#include "formats/changes/changes.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/bundle/viewer_files.h"
#include "tests/support/testing.h"

namespace strata::bundle {
namespace {
namespace fs = std::filesystem;

// The manifest of MakeStage's folder, listing its four files (and a later session's trajectory
// when `session_trajectory`).
void WriteStageManifest(const fs::path& dir, bool session_trajectory = false) {
  Manifest manifest;
  manifest.format = "strata.test_stage";
  manifest.tool = "test";
  for (const char* f : {"grid.pgm", "grid.yaml", "trajectory.tum", "markers.json"}) {
    manifest.AddFile(dir, fs::path(f).stem().string(), f);
  }
  if (session_trajectory) {
    manifest.AddFile(dir, "session_trajectory", "trajectory.session1.tum");
  }
  WriteManifest(dir, manifest);
}

// A stage folder holding a small grid, a trajectory and markers, with its manifest.
fs::path MakeStage(const fs::path& dir) {
  fs::create_directories(dir);
  grid::OccupancyGrid g;
  g.resolution_m = 0.1;
  g.origin_m = {-1.0, -2.0};
  g.width = 40;
  g.height = 30;
  g.cells.assign(g.width * g.height, grid::kFree);
  for (int x = 0; x < g.width; ++x) g.at(x, 0) = g.at(x, g.height - 1) = grid::kOccupied;
  g.at(5, 5) = grid::kUnknown;
  grid::WriteMap(g, dir, "grid");
  trajectory::Trajectory t;
  for (int i = 0; i < 10; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0.2 * i, 0.1 * i, 0.0);
    t.push_back({100.0 + i, pose});
  }
  trajectory::WriteTum(dir / "trajectory.tum", t);
  markers::MarkerSet m;
  markers::Marker baxter;
  baxter.name = "Baxter";
  baxter.position = {1.0, 0.5, 0.8};
  baxter.observations = 3;
  m.markers.push_back(baxter);
  markers::WriteMarkers(dir / "markers.json", m);
  WriteStageManifest(dir);
  return dir;
}

TEST(Bundle, GathersLayersWithHashesAndIsByteIdentical) {
  const fs::path root = testing::ScratchDir();
  const fs::path stage = MakeStage(root / "work/stage");
  for (const char* out : {"a", "b"}) {
    Options options;
    options.stages = {stage};
    options.out = root / out;
    bundle::Run(options);
  }
  const Json manifest = ReadJsonFile(root / "a/manifest.json");
  EXPECT_EQ(manifest["format"], kFormat);
  EXPECT_EQ(manifest["version"], kVersion);
  std::vector<std::string> files;
  for (const Json& layer : manifest["layers"]) files.push_back(layer["file"]);
  EXPECT_EQ(files, (std::vector<std::string>{"grid.pgm", "grid.yaml", "markers.json",
                                             "trajectory.tum", "map.glb", "preview.png"}));
  for (const Json& layer : manifest["layers"]) {
    EXPECT_EQ(layer["sha256"], Sha256OfFile(root / "a" / layer["file"].get<std::string>()));
  }
  // Everything but resources.json and report.html is byte-identical across runs.
  for (const std::string& f : files) {
    EXPECT_EQ(ReadFileText(root / "a" / f), ReadFileText(root / "b" / f)) << f;
  }
  EXPECT_EQ(ReadFileText(root / "a/manifest.json"), ReadFileText(root / "b/manifest.json"));
  EXPECT_TRUE(fs::exists(root / "a/report.html"));
  EXPECT_TRUE(fs::exists(root / "a/resources.json"));
}

// The manifest's metrics hold what the layers say (grid size, poses, markers, loops from the
// loop audit) and what the stages recorded; the report prints them rounded.
TEST(Bundle, MetricsFromTheLayersAndTheStages) {
  const fs::path root = testing::ScratchDir();
  const fs::path stage = MakeStage(root / "work/stage");
  WriteJsonFile(stage / "loops.json", Json{{"format", "strata.loop_audit"},
                                           {"version", 1},
                                           {"candidates_total", 1823},
                                           {"accepted", 25},
                                           {"candidates", Json::array()}});
  Manifest manifest = ReadManifest(stage, "strata.test_stage", {1});
  manifest.AddFile(stage, "loop_audit", "loops.json");
  manifest.extra["metrics"] = {{"stage_figure", 0.038550999999999995}};
  WriteManifest(stage, manifest);
  Options options;
  options.stages = {stage};
  options.out = root / "out";
  bundle::Run(options);
  const Json metrics = ReadJsonFile(root / "out/manifest.json")["metrics"];
  EXPECT_EQ(metrics["grid"]["width"], 40);
  EXPECT_EQ(metrics["grid"]["height"], 30);
  EXPECT_EQ(metrics["grid"]["resolution_m"], 0.1);
  EXPECT_EQ(metrics["trajectory_poses"], 10);
  EXPECT_EQ(metrics["markers"], 1);
  EXPECT_EQ(metrics["loops"]["candidates"], 1823);
  EXPECT_EQ(metrics["loops"]["accepted"], 25);
  EXPECT_EQ(metrics["stage_figure"], 0.038550999999999995);  // as the stage wrote it
  EXPECT_FALSE(metrics.contains("cloud_points"));            // no cloud layer
  const std::string report = ReadFileText(root / "out/report.html");
  EXPECT_NE(report.find("25 accepted of 1823 candidates"), std::string::npos);
  EXPECT_NE(report.find("<td>stage_figure</td><td>0.03855</td>"), std::string::npos);
  EXPECT_EQ(report.find("0.038550999999999995"), std::string::npos);
}

// From one log with a ground truth, the metrics hold the trajectory's ATE and RPE against it, as
// strata-eval's functions (core/truth) give them, and the report shows them.
TEST(Bundle, MetricsHoldTheTrajectoryErrorsAgainstTheLogsTruth) {
  const fs::path root = testing::ScratchDir();
  const fs::path stage = MakeStage(root / "work/stage");
  const trajectory::Trajectory estimate = trajectory::ReadTum(stage / "trajectory.tum");
  trajectory::Trajectory truth = estimate;
  for (size_t i = 0; i < truth.size(); ++i) {
    truth[i].pose.translation() += Eigen::Vector3d(0.0, i % 2 ? 0.03 : -0.03, 0.0);
  }
  // A log of odometry, with the ground truth or without.
  auto write_log = [&](bool with_truth) {
    log::LogInfo info;
    info.name = "truth";
    info.source = "test";
    info.has_odometry = true;
    log::LogWriter w(root / "work/log", info);
    for (const auto& p : estimate) w.AddOdometry({p.stamp, {}});
    if (with_truth) w.SetGroundTruth(truth);
    w.Finish();
  };
  write_log(true);
  Json m = ReadJsonFile(stage / "manifest.json");
  m["inputs"] = Json::array({{{"role", "log"},
                              {"path", "../log/manifest.json"},
                              {"sha256", Sha256OfFile(root / "work/log/manifest.json")}}});
  WriteJsonFile(stage / "manifest.json", m);
  Options options;
  options.stages = {stage};
  options.out = root / "out";
  bundle::Run(options);
  const Json metrics = ReadJsonFile(root / "out/manifest.json")["metrics"];
  // Against the truth as the log holds it (groundtruth.tum, written to 9 decimals).
  const trajectory::Trajectory reference = log::LogReader(root / "work/log").ReadGroundTruth();
  const truth::AteResult ate = truth::ComputeAte(estimate, reference, {});
  const truth::RpeResult rpe = truth::ComputeRpe(estimate, reference, {});
  EXPECT_GT(ate.translation_m.rmse, 0.02);  // the bundle's figures are not zeros
  EXPECT_EQ(metrics["ate"]["rmse_m"], ate.translation_m.rmse);
  EXPECT_EQ(metrics["ate"]["max_m"], ate.translation_m.max);
  EXPECT_EQ(metrics["ate"]["matched_poses"], 10);
  EXPECT_EQ(metrics["rpe"]["delta_s"], 1.0);
  EXPECT_EQ(metrics["rpe"]["translation_rmse_m"], rpe.translation_m.rmse);
  EXPECT_EQ(metrics["rpe"]["rotation_rmse_deg"], rpe.rotation_deg.rmse);
  EXPECT_EQ(metrics["rpe"]["pairs"], 9);
  const std::string report = ReadFileText(root / "out/report.html");
  EXPECT_NE(report.find("<td>ate</td><td>rmse_m "), std::string::npos) << report;
  EXPECT_NE(report.find("<td>rpe</td><td>delta_s 1"), std::string::npos) << report;
  // Without a ground truth (a log of odometry alone), no trajectory errors.
  fs::remove(root / "work/log/groundtruth.tum");
  write_log(false);
  m["inputs"][0]["sha256"] = Sha256OfFile(root / "work/log/manifest.json");
  WriteJsonFile(stage / "manifest.json", m);
  options.out = root / "out2";
  bundle::Run(options);
  const Json plain = ReadJsonFile(root / "out2/manifest.json")["metrics"];
  EXPECT_FALSE(plain.contains("ate"));
  EXPECT_FALSE(plain.contains("rpe"));
}

// The viewer page compiled into strata-bundle lands beside map.glb, byte for byte, listed in the
// manifest; it loads its own script and no page from anywhere else.
TEST(Bundle, ShipsTheViewerPageBesideMapGlb) {
  if (ViewerFiles().empty()) GTEST_SKIP() << "strata-bundle was built without the viewer page";
  const fs::path root = testing::ScratchDir();
  Options options;
  options.stages = {MakeStage(root / "work/stage")};
  options.out = root / "out";
  bundle::Run(options);
  const Json manifest = ReadJsonFile(root / "out/manifest.json");
  std::vector<std::string> names;
  for (const EmbeddedFile& f : ViewerFiles()) {
    names.push_back(f.name);
    EXPECT_EQ(ReadFileText(root / "out" / f.name), std::string(f.bytes)) << f.name;
    const auto listed = std::find_if(manifest["files"].begin(), manifest["files"].end(),
                                     [&](const Json& e) { return e["path"] == f.name; });
    ASSERT_NE(listed, manifest["files"].end()) << f.name;
    EXPECT_EQ((*listed)["sha256"], Sha256OfFile(root / "out" / f.name));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"index.html", "viewer.css", "viewer.js"}));
  EXPECT_EQ(manifest["viewer"]["page"], "index.html");
  EXPECT_EQ(manifest["viewer"]["opens"], "map.glb");
  const std::string html = ReadFileText(root / "out/index.html");
  EXPECT_NE(html.find("src=\"viewer.js\""), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_GT(ViewerFiles()[2].bytes.size(), 100000u);  // three.js is inside
  EXPECT_NE(ViewerFiles()[2].bytes.find("map.glb"), std::string::npos);
}

// A manifest-only stage folder (e.g. merge, extract, the log) with the given inputs.
fs::path MakeUpstream(const fs::path& dir, const std::string& format,
                      const std::vector<fs::path>& inputs) {
  fs::create_directories(dir);
  WriteFileAtomic(dir / "data.txt", format + "\n");
  Manifest manifest;
  manifest.format = format;
  manifest.tool = "test";
  for (const fs::path& input : inputs) manifest.AddInput(dir, input, "input");
  manifest.AddFile(dir, "data", "data.txt");
  WriteManifest(dir, manifest);
  return dir;
}

// The provenance holds every stage the bundle descends from, not only those whose layers it
// took: stages reached through the manifests' inputs (a manifest.json, or a file another stage
// lists), each after its own inputs, the bundled ones marked gathered.
TEST(Bundle, ProvenanceFollowsInputsToEveryUpstreamStage) {
  const fs::path root = testing::ScratchDir();
  const fs::path w = root / "work";
  MakeUpstream(w / "log", "strata.log", {});
  MakeUpstream(w / "extract", "strata.features", {w / "log/manifest.json"});
  MakeUpstream(w / "merge", "strata.posegraph",
               {w / "extract/manifest.json", w / "log/manifest.json"});
  MakeUpstream(w / "optimize", "strata.posegraph", {w / "merge/data.txt"});
  const fs::path stage = MakeStage(w / "stage");
  {  // the bundled stage names optimize's manifest among its inputs
    Json m = ReadJsonFile(stage / "manifest.json");
    m["inputs"] = Json::array({{{"role", "graph"},
                                {"path", "../optimize/manifest.json"},
                                {"sha256", Sha256OfFile(w / "optimize/manifest.json")}},
                               {{"role", "world"}, {"path", "../../world.json"}, {"sha256", "0"}}});
    WriteJsonFile(stage / "manifest.json", m);
  }
  Options options;
  options.stages = {stage};
  options.out = root / "out";
  bundle::Run(options);
  const Json manifest = ReadJsonFile(root / "out/manifest.json");
  std::vector<std::string> folders;
  for (const Json& s : manifest["stages"]) {
    folders.push_back(s["folder"]);
    EXPECT_EQ(s["gathered"], s["folder"] == "../work/stage") << s.dump();
    EXPECT_EQ(s["manifest_sha256"],
              Sha256OfFile(root / "out" / s["folder"].get<std::string>() / "manifest.json"));
  }
  EXPECT_EQ(folders, (std::vector<std::string>{"../work/log", "../work/extract", "../work/merge",
                                               "../work/optimize", "../work/stage"}));
  EXPECT_EQ(manifest["stages"][2]["format"], "strata.posegraph");
  // An upstream manifest that is not JSON is an error naming it; no bundle is written.
  WriteFileAtomic(w / "extract/manifest.json", "{");
  options.out = root / "out2";
  try {
    bundle::Run(options);
    FAIL() << "accepted a broken upstream manifest";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("extract/manifest.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(root / "out2/manifest.json"));
}

// A strata-changes folder on MakeStage's lattice (0.1 m from (-1, -2), 40 x 30): an appeared
// region of 2 x 4 cells and a disappeared one of 3 cells.
fs::path MakeChangesStage(const fs::path& dir, const std::string& text = "") {
  fs::create_directories(dir);
  changes::ChangeSet set;
  set.geometry = {0.1, {-1.0, -2.0}, 40, 30};
  set.sessions.resize(2);
  for (changes::Session& s : set.sessions) s.geometry = set.geometry;
  changes::Region appeared, gone;
  appeared.runs = {{10, 5, 9}, {11, 5, 9}};
  gone.kind = changes::Kind::kDisappeared;
  gone.runs = {{20, 30, 33}};
  for (changes::Region* r : {&appeared, &gone}) changes::Derive(set.geometry, r);
  set.regions = {appeared, gone};
  set.counts = {1100, 40, 11, 11};
  if (text.empty()) {
    changes::WriteChangesJson(dir / "changes.json", set);
  } else {
    WriteFileAtomic(dir / "changes.json", text);
  }
  WriteFileAtomic(dir / "changes.pgm",
                  grid::EncodePgm(changes::ChangesImage(set, std::vector<uint8_t>(1200, 1))));
  Manifest manifest;
  manifest.format = changes::kFormat;
  manifest.tool = "test";
  manifest.AddFile(dir, "changes", "changes.json");
  manifest.AddFile(dir, "changes_image", "changes.pgm");
  WriteManifest(dir, manifest);
  return dir;
}

// The change layer: both files in the bundle, a node per region in map.glb, its cells on the
// preview in the scene's colours, a section in the report.
TEST(Bundle, TheChangeLayerGoesIntoTheSceneThePreviewAndTheReport) {
  const fs::path root = testing::ScratchDir();
  Options options;
  options.stages = {MakeStage(root / "work/stage"), MakeChangesStage(root / "work/changes")};
  options.out = root / "out";
  bundle::Run(options);
  const Json manifest = ReadJsonFile(root / "out/manifest.json");
  std::vector<std::string> files;
  for (const Json& layer : manifest["layers"]) files.push_back(layer["file"]);
  EXPECT_EQ(files,
            (std::vector<std::string>{"grid.pgm", "grid.yaml", "markers.json", "trajectory.tum",
                                      "changes.json", "changes.pgm", "map.glb", "preview.png"}));
  EXPECT_EQ(ReadFileText(root / "out/changes.json"),
            ReadFileText(root / "work/changes/changes.json"));
  // map.glb's JSON chunk: the group node and one child per region, in order.
  const std::string glb = ReadFileText(root / "out/map.glb");
  const uint32_t json_length = static_cast<uint8_t>(glb[12]) | static_cast<uint8_t>(glb[13]) << 8 |
                               static_cast<uint8_t>(glb[14]) << 16;
  const Json gltf = Json::parse(glb.substr(20, json_length));
  std::vector<std::string> changes_children;
  for (const Json& node : gltf["nodes"]) {
    if (node["name"] != "changes") continue;
    EXPECT_EQ(node["extras"]["regions"], 2);
    for (const Json& child : node["children"]) {
      changes_children.push_back(gltf["nodes"][child.get<int>()]["name"]);
    }
  }
  EXPECT_EQ(changes_children, (std::vector<std::string>{"change_1", "change_2"}));
  // The preview (8 pixels a cell): cell (6, 10) orange, cell (31, 20) violet, (20, 15) not.
  const cv::Mat preview = cv::imread((root / "out/preview.png").string(), cv::IMREAD_COLOR);
  auto at = [&](int x, int y) { return preview.at<cv::Vec3b>((30 - y) * 8 - 4, x * 8 + 4); };
  EXPECT_EQ(at(6, 10), cv::Vec3b(0, 140, 255));
  EXPECT_EQ(at(31, 20), cv::Vec3b(255, 90, 150));
  EXPECT_EQ(at(20, 15), cv::Vec3b(254, 254, 254));
  const std::string report = ReadFileText(root / "out/report.html");
  EXPECT_CONTAINS(report, "<h2>Changes between sessions</h2>");
  EXPECT_CONTAINS(report, "2 regions, 1 appeared");
  EXPECT_CONTAINS(report,
                  "<tr><td>1</td><td>appeared</td><td>0 &rarr; 1</td><td>0.080</td>"
                  "<td>8</td><td>(-0.30, -0.90)</td><td>(-0.50, -1.00) &ndash; (-0.10, "
                  "-0.80)</td></tr>");
  // A changes.json its reader refuses is an error naming it; no bundle is written.
  std::string bad = ReadFileText(root / "work/changes/changes.json");
  bad.replace(bad.find("\"cells\": 8,"), 11, "\"cells\": 9,");
  options.stages[1] = MakeChangesStage(root / "work/bad", bad);
  options.out = root / "out2";
  EXPECT_CONTAINS(testing::ErrorMessage([&] { bundle::Run(options); }),
                  "bad/changes.json: /regions/0/cells: states 9, the runs hold 8");
  EXPECT_FALSE(fs::exists(root / "out2/manifest.json"));
}

// A joint rasterize folder holds trajectory.session<k>.tum beside trajectory.tum: map.glb draws
// it as the trajectory node's child, the preview in its colour, the report counts it; the single
// session bundle of the same stage has no such node (its bytes do not depend on the feature).
TEST(Bundle, EverySessionsTrajectoryIsDrawn) {
  const fs::path root = testing::ScratchDir();
  const fs::path stage = MakeStage(root / "work/stage");
  Options options;
  options.stages = {stage};
  options.out = root / "one";
  bundle::Run(options);
  trajectory::Trajectory t;
  for (int i = 0; i < 10; ++i) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0.5, -1.0 + 0.2 * i, 0.0);  // along x = 0.5 m
    t.push_back({200.0 + i, pose});
  }
  trajectory::WriteTum(stage / "trajectory.session1.tum", t);
  WriteStageManifest(stage, true);
  options.out = root / "two";
  bundle::Run(options);
  auto scene_json = [](const fs::path& glb_path) {
    const std::string glb = ReadFileText(glb_path);
    const uint32_t n = static_cast<uint8_t>(glb[12]) | static_cast<uint8_t>(glb[13]) << 8 |
                       static_cast<uint8_t>(glb[14]) << 16;
    return Json::parse(glb.substr(20, n));
  };
  auto children_of_trajectory = [](const Json& gltf) {
    std::vector<std::string> names;
    for (const Json& node : gltf["nodes"]) {
      if (node["name"] != "trajectory" || !node.contains("children")) continue;
      for (const Json& c : node["children"]) names.push_back(gltf["nodes"][c.get<int>()]["name"]);
    }
    return names;
  };
  EXPECT_TRUE(children_of_trajectory(scene_json(root / "one/map.glb")).empty());
  EXPECT_EQ(children_of_trajectory(scene_json(root / "two/map.glb")),
            (std::vector<std::string>{"trajectory_session1"}));
  // The preview (8 pixels a cell, grid origin (-1, -2)): x = 0.5 m is pixel column 120, y = 0 m
  // row (30 - 20) * 8 = 80; teal (BGR 136, 150, 0) there only with the second session.
  const auto pixel = [](const fs::path& png) {
    return cv::imread(png.string(), cv::IMREAD_COLOR).at<cv::Vec3b>(80, 120);
  };
  EXPECT_EQ(pixel(root / "two/preview.png"), cv::Vec3b(136, 150, 0));
  EXPECT_EQ(pixel(root / "one/preview.png"), cv::Vec3b(254, 254, 254));
  EXPECT_CONTAINS(ReadFileText(root / "two/report.html"),
                  "<tr><td>trajectory of session 1 (drawn in its own colour)</td><td>10 poses");
}

TEST(Bundle, RefusesAStageWhoseFileChangedAfterItsManifest) {
  const fs::path root = testing::ScratchDir();
  const fs::path stage = MakeStage(root / "stage");
  WriteFileAtomic(stage / "trajectory.tum", "# strata.trajectory 1\n");
  Options options;
  options.stages = {stage};
  options.out = root / "out";
  try {
    bundle::Run(options);
    FAIL() << "accepted a modified stage output";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory.tum: SHA-256 differs"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(root / "out/manifest.json"));
}

// A fleet's building merge lists the logs it left out (strata-fleet's left-out file) in the
// manifest; a malformed file is refused naming it, before anything is written.
TEST(Bundle, ListsTheLogsAFleetMergeLeftOut) {
  const fs::path root = testing::ScratchDir();
  const fs::path stage = MakeStage(root / "stage");
  const Json row = {{"name", "broken"},
                    {"line", 4},
                    {"log", "/logs/broken.clf"},
                    {"state", "failed"},
                    {"exit_code", 1},
                    {"error", "strata-import: error: /logs/broken.clf:2: bad number"}};
  WriteJsonFile(root / "left.json", Json{{"format", "strata.fleet-left-out"},
                                         {"version", 1},
                                         {"building", "east"},
                                         {"left_out", Json::array({row})}});
  Options options;
  options.stages = {stage};
  options.out = root / "out";
  options.left_out = root / "left.json";
  bundle::Run(options);
  EXPECT_EQ(ReadJsonFile(root / "out/manifest.json")["left_out"], Json::array({row}));

  const std::pair<Json, const char*> bad[] = {
      {Json{{"format", "strata.fleet-left-out"}, {"version", 2}, {"left_out", Json::array()}},
       "left.json: strata.fleet-left-out version 2 is not supported"},
      {Json{{"format", "strata.fleet-left-out"}, {"version", 1}, {"left_out", Json::array({1})}},
       "left.json: left_out[0]: expected name, line, log, state, exit_code and error"},
      {Json{{"format", "strata.other"}, {"version", 1}}, "expected a strata.fleet-left-out file"}};
  for (const auto& [json, message] : bad) {
    WriteJsonFile(root / "left.json", json);
    options.out = root / "bad";
    EXPECT_CONTAINS(testing::ErrorMessage([&] { bundle::Run(options); }), message);
    EXPECT_FALSE(fs::exists(root / "bad/manifest.json"));
  }
}

TEST(Bundle, RefusesAnIncompleteStage) {
  const fs::path root = testing::ScratchDir();
  fs::create_directories(root / "half");
  Options options;
  options.stages = {root / "half"};
  options.out = root / "out";
  EXPECT_THROW(bundle::Run(options), Error);
  EXPECT_FALSE(fs::exists(root / "out/manifest.json"));
}

}  // namespace
}  // namespace strata::bundle
