#include "stages/bundle/bundle.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <set>

#include "common/error.h"
#include "common/file_io.h"
#include "common/version.h"
#include "core/truth/trajectory_error.h"
#include "formats/log/log.h"
#include "stages/bundle/layers_view.h"
#include "stages/bundle/viewer_files.h"

namespace strata::bundle {
namespace fs = std::filesystem;

const std::vector<LayerSpec>& Layers() {
  static const std::vector<LayerSpec> kLayers = {
      {"grid.pgm", "grid", "PGM (P5), nav2 map_server", "2D occupancy grid image"},
      {"grid.yaml", "grid", "YAML, nav2 map_server", "2D occupancy grid metadata"},
      {"grid.exr", "grid_probability", "OpenEXR float", "occupancy probability per cell"},
      {"costmap.pgm", "costmap", "PGM (P5), nav2 costmap values", "inflated costmap image"},
      {"costmap.yaml", "costmap", "YAML, nav2 map_server", "costmap metadata"},
      {"cloud.pcd", "cloud", "PCD binary_compressed (PCL)", "coloured 3D point cloud with labels"},
      {"octomap.bt", "octomap", "OctoMap binary tree", "3D occupancy"},
      {"octomap.ot", "octomap_color", "OctoMap ColorOcTree", "3D coloured occupancy"},
      {"markers.json", "markers", "strata.markers JSON", "semantic markers: name + 3D centroid"},
      {"trajectory.tum", "trajectory", "TUM trajectory", "optimised trajectory, log stamps"},
      {"graph.g2o", "graph", "g2o", "optimised pose graph"},
      {"loops.json", "loop_audit", "strata.loop_audit JSON", "every loop-closure candidate"},
      {"changes.json", "changes", "strata.changes JSON",
       "regions that changed between sessions: kind, sessions, area, cells"},
      {"changes.pgm", "changes_image", "PGM (P5)", "each cell's change between sessions"},
  };
  return kLayers;
}

namespace {

const LayerSpec* FindLayer(const std::string& file) {
  for (const LayerSpec& spec : Layers()) {
    if (file == spec.file) return &spec;
  }
  return nullptr;
}

// Session k's trajectory in the map frame (k >= 1), strata-rasterize's over a joint graph:
// trajectory.session<k>.tum.
const LayerSpec kSessionTrajectory = {"trajectory.session<k>.tum", "session_trajectory",
                                      "TUM trajectory",
                                      "a later session's optimised trajectory, log stamps"};
bool IsSessionTrajectory(const std::string& file) { return SessionOfTrajectory(file) > 0; }

// A stage folder's manifest, checked: every listed file exists with the SHA-256 the manifest
// records, so a half-written output is never taken for a complete one.
struct StageOutput {
  fs::path dir;
  fs::path manifest_path;
  Json manifest;
};

StageOutput ReadStage(const fs::path& dir) {
  StageOutput stage;
  stage.dir = ManifestDir(dir);
  stage.manifest_path = stage.dir / "manifest.json";
  if (!fs::exists(stage.manifest_path)) {
    throw ErrorInFile(stage.dir, "no manifest.json: the stage did not complete");
  }
  stage.manifest = ReadJsonFile(stage.manifest_path);
  JsonString(stage.manifest, "format", stage.manifest_path);
  JsonInteger(stage.manifest, "version", stage.manifest_path);
  if (stage.manifest.contains("files")) {
    const Json& files = JsonArray(stage.manifest, "files", stage.manifest_path);
    for (size_t i = 0; i < files.size(); ++i) {
      const std::string where = "/files/" + std::to_string(i);
      const std::string rel = JsonString(files[i], "path", stage.manifest_path, where);
      const fs::path path = ResolveInside(stage.dir, rel, stage.manifest_path);
      if (!fs::is_regular_file(path)) throw ErrorInFile(path, "listed in the manifest but missing");
      const std::string expected = JsonString(files[i], "sha256", stage.manifest_path, where);
      if (Sha256OfFile(path) != expected) {
        throw ErrorInFile(path, "SHA-256 differs from " + stage.manifest_path.string() +
                                    ": the file changed after the stage wrote it");
      }
    }
  }
  return stage;
}

fs::path Canonical(const fs::path& p) { return fs::weakly_canonical(fs::absolute(p)); }

// The stage folder an input of a manifest names, if it is one: a `manifest.json` path, or a file
// listed by the manifest of the folder holding it (e.g. ../rasterize/trajectory.tum).
std::optional<fs::path> InputStage(const fs::path& manifest_dir, const std::string& input) {
  const fs::path path = (manifest_dir / input).lexically_normal();
  if (path.filename() == "manifest.json") {
    if (fs::is_regular_file(path)) return path.parent_path();
    return std::nullopt;
  }
  const fs::path dir = path.parent_path();
  const fs::path manifest = dir / "manifest.json";
  if (!fs::is_regular_file(manifest)) return std::nullopt;
  const Json m = ReadJsonFile(manifest);
  if (!m.contains("files") || !m["files"].is_array()) return std::nullopt;
  for (const Json& f : m["files"]) {
    if (f.is_object() && f.contains("path") && f["path"].is_string() &&
        (dir / f["path"].get<std::string>()).lexically_normal() == path) {
      return dir;
    }
  }
  return std::nullopt;
}

// A stage upstream of the bundled ones: its manifest is read and its format and version checked;
// its files are not taken into the bundle, so they are not re-hashed (the manifest's SHA-256 in
// the provenance pins them).
StageOutput ReadUpstreamStage(const fs::path& dir) {
  StageOutput stage;
  stage.dir = dir;
  stage.manifest_path = dir / "manifest.json";
  stage.manifest = ReadJsonFile(stage.manifest_path);
  JsonString(stage.manifest, "format", stage.manifest_path);
  JsonInteger(stage.manifest, "version", stage.manifest_path);
  return stage;
}

// Every stage the bundle descends from, in an order where each stage comes after its inputs:
// depth first through each manifest's `inputs` (in their order), from the bundled stages in
// command-line order. `gathered` marks the bundled ones (the others are upstream only, e.g.
// merge, extract, the log).
struct ProvenanceStage {
  const StageOutput* stage;
  StageOutput upstream;  // when not gathered
  bool gathered = false;
};
void VisitUpstream(const StageOutput& stage, std::set<fs::path>& seen,
                   std::vector<ProvenanceStage>& order) {
  if (!stage.manifest.contains("inputs") || !stage.manifest["inputs"].is_array()) return;
  for (const Json& input : stage.manifest["inputs"]) {
    if (!input.is_object() || !input.contains("path") || !input["path"].is_string()) continue;
    const auto dir = InputStage(stage.dir, input["path"].get<std::string>());
    if (!dir || !seen.insert(Canonical(*dir)).second) continue;
    ProvenanceStage p{nullptr, ReadUpstreamStage(*dir), false};
    VisitUpstream(p.upstream, seen, order);
    order.push_back(std::move(p));
  }
}
std::vector<ProvenanceStage> ProvenanceOrder(const std::vector<StageOutput>& stages) {
  std::set<fs::path> seen;
  for (const StageOutput& stage : stages) seen.insert(Canonical(stage.dir));
  std::vector<ProvenanceStage> order;
  for (const StageOutput& stage : stages) {
    VisitUpstream(stage, seen, order);
    order.push_back({&stage, {}, true});
  }
  return order;
}

Json Provenance(const StageOutput& stage, const fs::path& out) {
  Json p = Json::object();
  p["folder"] = fs::weakly_canonical(fs::absolute(stage.dir))
                    .lexically_relative(fs::weakly_canonical(fs::absolute(out)))
                    .generic_string();
  p["format"] = stage.manifest["format"];
  p["version"] = stage.manifest["version"];
  p["manifest_sha256"] = Sha256OfFile(stage.manifest_path);
  for (const char* key : {"producer", "inputs", "options"}) {
    if (stage.manifest.contains(key)) p[key] = stage.manifest[key];
  }
  return p;
}

// ATE and RPE (core/truth, as strata-eval computes them: SE(3) alignment, 0.02 s association,
// pairs 1 s apart) of the bundle's trajectory against the ground truth of the log it comes
// from, when it comes from one log and that log has one.
void AddTruthMetrics(const std::vector<ProvenanceStage>& order, const LayersView& view, Json& m) {
  std::vector<const StageOutput*> logs;
  for (const ProvenanceStage& p : order) {
    const StageOutput& stage = p.gathered ? *p.stage : p.upstream;
    if (stage.manifest.value("format", std::string()) == log::kFormat) logs.push_back(&stage);
  }
  if (logs.size() != 1 || view.trajectory.empty()) return;
  const Json files = logs.front()->manifest.value("files", Json::array());
  if (std::none_of(files.begin(), files.end(), [](const Json& f) {
        return f.is_object() && f.value("role", std::string()) == "groundtruth";
      })) {
    return;
  }
  const trajectory::Trajectory reference = log::LogReader(logs.front()->dir).ReadGroundTruth();
  try {
    const truth::AteResult ate = truth::ComputeAte(view.trajectory, reference, {});
    m["ate"] = {{"rmse_m", ate.translation_m.rmse},
                {"max_m", ate.translation_m.max},
                {"matched_poses", ate.translation_m.count}};
  } catch (const Error& e) {
    m["ate"] = {{"unavailable", e.what()}};
  }
  try {
    const truth::RpeOptions options;
    const truth::RpeResult rpe = truth::ComputeRpe(view.trajectory, reference, options);
    m["rpe"] = {{"delta_s", options.delta_s},
                {"translation_rmse_m", rpe.translation_m.rmse},
                {"rotation_rmse_deg", rpe.rotation_deg.rmse},
                {"pairs", rpe.translation_m.count}};
  } catch (const Error& e) {
    m["rpe"] = {{"unavailable", e.what()}};
  }
}

// The bundle's metrics: first the figures its layers hold, then the trajectory's errors against
// the log's truth, then what the stages measured and recorded in their manifests' "metrics"
// objects (each key as the stage wrote it: optimize adds its certificate verdict there,
// loopclose its loop recall against the log's truth).
Json Metrics(const LayersView& view, const std::map<std::string, fs::path>& sources,
             const std::vector<ProvenanceStage>& order, const Json& stage_metrics) {
  Json m = Json::object();
  if (view.grid) {
    m["grid"] = {{"width", view.grid->width},
                 {"height", view.grid->height},
                 {"resolution_m", view.grid->resolution_m}};
  }
  if (sources.count("trajectory.tum")) m["trajectory_poses"] = view.trajectory.size();
  if (sources.count("cloud.pcd")) m["cloud_points"] = view.points.size();
  if (sources.count("markers.json")) m["markers"] = view.markers.markers.size();
  if (const auto it = sources.find("loops.json"); it != sources.end()) {
    const Json audit = ReadJsonFile(it->second);
    m["loops"] = {{"candidates", JsonInteger(audit, "candidates_total", it->second)},
                  {"accepted", JsonInteger(audit, "accepted", it->second)}};
  }
  AddTruthMetrics(order, view, m);
  for (const auto& [key, value] : stage_metrics.items()) m[key] = value;
  return m;
}

}  // namespace

namespace {

// The rows a fleet's building merge left out (stages/fleet: name, line, log, state, exit code,
// first error line), checked field by field.
Json ReadLeftOut(const fs::path& path) {
  const Json j = ReadJsonFile(path);
  if (!j.is_object() || j.value("format", "") != "strata.fleet-left-out") {
    throw ErrorInFile(path, "expected a strata.fleet-left-out file");
  }
  if (j.value("version", -1) != 1) {
    throw ErrorInFile(path, "strata.fleet-left-out version " + j.value("version", Json()).dump() +
                                " is not supported (this build reads version 1)");
  }
  if (!j.contains("left_out") || !j["left_out"].is_array()) {
    throw ErrorInFile(path, "\"left_out\" must be an array");
  }
  Json rows = Json::array();
  for (const Json& r : j["left_out"]) {
    const bool ok = r.is_object() && r.contains("name") && r["name"].is_string() &&
                    r.contains("line") && r["line"].is_number_integer() && r.contains("log") &&
                    r["log"].is_string() && r.contains("state") && r["state"].is_string() &&
                    r.contains("exit_code") && r["exit_code"].is_number_integer() &&
                    r.contains("error") && r["error"].is_string();
    if (!ok) {
      throw ErrorInFile(path, "left_out[" + std::to_string(rows.size()) +
                                  "]: expected name, line, log, state, exit_code and error");
    }
    rows.push_back({{"name", r["name"]},
                    {"line", r["line"]},
                    {"log", r["log"]},
                    {"state", r["state"]},
                    {"exit_code", r["exit_code"]},
                    {"error", r["error"]}});
  }
  return rows;
}

}  // namespace

const cli::OptionTable<Options>& OptionTable() {
  static const cli::OptionTable<Options> table = {
      {"max_scene_points", "--max-scene-points", &Options::max_scene_points,
       "Points kept in map.glb (the PCD keeps all)"},
      {"", "--name", &Options::name, "Name of the map shown in the report", cli::kNotInManifest},
      {"", "--left-out", &Options::left_out,
       "strata-fleet's left-out rows (strata.fleet-left-out JSON): the logs of the building that "
       "were not mapped, listed in the manifest",
       cli::kNotInManifest},
      {"", "--align", &Options::align,
       "Joint graph folder with align.json: the manifest lists the sessions", cli::kNotInManifest}};
  return table;
}

void Run(const Options& options) {
  if (options.stages.empty()) throw UsageError("no stage folders given");
  if (!options.sessions.empty() && options.align.empty()) {
    throw UsageError("--session needs --align (the joint graph folder with align.json)");
  }
  const Json left_out = options.left_out.empty() ? Json() : ReadLeftOut(options.left_out);
  EnsureWritableDirectory(options.out);
  // A bundle being rebuilt is incomplete until its new manifest is written.
  std::error_code ec;
  fs::remove(options.out / "manifest.json", ec);

  std::vector<StageOutput> stages;
  for (const fs::path& dir : options.stages) stages.push_back(ReadStage(dir));
  // The stages upstream of them, read (and so checked) before anything is written.
  const std::vector<ProvenanceStage> provenance_order = ProvenanceOrder(stages);

  // Which stage provides each bundle file: the last one listing it.
  std::map<std::string, fs::path> sources;
  Json stage_metrics = Json::object();
  for (const StageOutput& stage : stages) {
    if (stage.manifest.contains("files")) {
      for (const Json& f : stage.manifest["files"]) {
        const std::string rel = f["path"].get<std::string>();
        const std::string name = fs::path(rel).filename().string();
        if (FindLayer(name) != nullptr || IsSessionTrajectory(name)) {
          sources[name] = stage.dir / rel;
        }
      }
    }
    if (stage.manifest.contains("metrics") && stage.manifest["metrics"].is_object()) {
      for (const auto& [key, value] : stage.manifest["metrics"].items()) {
        stage_metrics[key] = value;
      }
    }
  }
  if (sources.empty()) throw Error("the stage folders hold no bundle layer");

  Manifest manifest;
  manifest.format = kFormat;
  manifest.version = kVersion;
  manifest.tool = "strata-bundle";
  manifest.tool_version = strata::kVersion;
  manifest.options = OptionTable().ToJson(options);
  manifest.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  manifest.frames = {{"map", "right-handed, z up, metres; the optimised trajectory's frame"},
                     {"gltf", "map.glb is y up: glTF (x, y, z) = map (x, z, -y)"}};
  for (const StageOutput& stage : stages) {
    manifest.AddInput(options.out, stage.manifest_path,
                      stage.manifest["format"].get<std::string>());
  }

  // Every layer is read (and so checked) before anything is written. All files are made in a
  // staging folder inside the bundle and moved into place only when every one succeeded, so a
  // failure leaves no new file behind; the manifest comes last.
  const LayersView view = LoadLayersView(sources);
  if (!options.sessions.empty()) {
    manifest.extra["sessions"] = SessionsJson(options.sessions, options.align, options.out);
  }
  const Json metrics = Metrics(view, sources, provenance_order, stage_metrics);
  const fs::path staging = options.out / ".staging";
  fs::remove_all(staging, ec);
  EnsureWritableDirectory(staging);
  try {
    Json layers = Json::array();
    for (const LayerSpec& spec : Layers()) {
      const auto it = sources.find(spec.file);
      if (it == sources.end()) continue;
      WriteFileAtomic(staging / spec.file, ReadFileText(it->second));
      manifest.AddFile(staging, spec.layer, spec.file);
      layers.push_back({{"layer", spec.layer},
                        {"file", spec.file},
                        {"format", spec.format},
                        {"description", spec.description},
                        {"frame", "map"},
                        {"units", "m"},
                        {"sha256", manifest.files.back().sha256}});
    }
    for (const auto& [file, path] : sources) {
      if (!IsSessionTrajectory(file)) continue;
      const LayerSpec& spec = kSessionTrajectory;
      WriteFileAtomic(staging / file, ReadFileText(path));
      manifest.AddFile(staging, spec.layer, file);
      layers.push_back({{"layer", spec.layer},
                        {"file", file},
                        {"format", spec.format},
                        {"description", spec.description},
                        {"frame", "map"},
                        {"units", "m"},
                        {"sha256", manifest.files.back().sha256}});
    }
    // Derived views: the glTF scene, the previews and the report.
    for (const DerivedFile& derived : WriteDerivedFiles(view, options, metrics, staging)) {
      manifest.AddFile(staging, derived.role, derived.file);
      layers.push_back({{"layer", derived.role},
                        {"file", derived.file},
                        {"format", derived.format},
                        {"description", derived.description},
                        {"frame", derived.frame},
                        {"units", "m"},
                        {"sha256", manifest.files.back().sha256}});
    }

    // The viewer page (compiled into this tool): index.html opens the map.glb beside it and
    // fetches nothing else. Its files are part of the byte-identical promise.
    Json viewer_files = Json::array();
    for (const EmbeddedFile& f : ViewerFiles()) {
      WriteFileAtomic(staging / f.name, f.bytes);
      manifest.AddFile(staging, "viewer", f.name);
      viewer_files.push_back(f.name);
    }
    if (ViewerFiles().empty()) {
      std::fprintf(stderr,
                   "strata-bundle: built without the viewer page (node or viewer/node_modules "
                   "missing at configure time): the bundle has no index.html\n");
      manifest.extra["viewer"] = nullptr;
    } else {
      manifest.extra["viewer"] = {
          {"page", "index.html"}, {"opens", "map.glb"}, {"files", viewer_files}};
    }

    Json provenance = Json::array();
    for (const ProvenanceStage& p : provenance_order) {
      Json entry = Provenance(p.gathered ? *p.stage : p.upstream, options.out);
      entry["gathered"] = p.gathered;
      provenance.push_back(std::move(entry));
    }
    manifest.extra["name"] = options.name;
    manifest.extra["layers"] = layers;
    manifest.extra["stages"] = provenance;
    manifest.extra["metrics"] = metrics;
    if (!left_out.is_null()) manifest.extra["left_out"] = left_out;

    // resources.json and report.html are the only files outside the byte-identical promise.
    // Every stage that ran, upstream ones included (the log's, extract, merge), in
    // provenance order.
    Json resources = Json::array();
    for (const ProvenanceStage& p : provenance_order) {
      const fs::path r = (p.gathered ? p.stage->dir : p.upstream.dir) / "resources.json";
      if (fs::exists(r)) resources.push_back(ReadJsonFile(r));
    }
    WriteJsonFile(
        staging / "resources.json",
        Json{{"format", "strata.resources_summary"}, {"version", 1}, {"stages", resources}});
    WriteReport(view, options, metrics, resources, staging);
    for (const auto& entry : fs::directory_iterator(staging)) {
      fs::rename(entry.path(), options.out / entry.path().filename());
    }
    fs::remove(staging);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  WriteManifest(options.out, manifest);
}

}  // namespace strata::bundle
