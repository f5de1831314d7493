#include "stages/label/label.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <set>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/version.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "formats/markers/markers.h"
#include "formats/objectdb/objectdb.h"
#include "formats/trajectory/tum.h"

namespace strata::label {
namespace fs = std::filesystem;
namespace {

Json LevelsJson(const std::vector<objectdb::Level>& levels) {
  Json a = Json::array();
  for (const objectdb::Level& l : levels) a.push_back(Json::array({l.scale, l.tilt, l.angle_deg}));
  return a;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// map_from_base at `stamp`, interpolated between the two nearest poses (linear translation,
// slerp rotation); false when the stamp is outside the trajectory or both neighbours are
// farther than `max_gap_s`.
bool PoseAt(const trajectory::Trajectory& t, double stamp, double max_gap_s,
            Eigen::Isometry3d* pose) {
  if (t.empty()) return false;
  auto it =
      std::lower_bound(t.begin(), t.end(), stamp,
                       [](const trajectory::StampedPose& p, double s) { return p.stamp < s; });
  if (it == t.end()) {
    if (stamp - t.back().stamp > max_gap_s) return false;
    *pose = t.back().pose;
    return true;
  }
  if (it == t.begin() || it->stamp == stamp) {
    if (it->stamp - stamp > max_gap_s) return false;
    *pose = it->pose;
    return true;
  }
  const trajectory::StampedPose& b = *it;
  const trajectory::StampedPose& a = *(it - 1);
  if (b.stamp - a.stamp > 2 * max_gap_s && std::min(stamp - a.stamp, b.stamp - stamp) > max_gap_s) {
    return false;
  }
  const double f = (b.stamp - a.stamp) > 0 ? (stamp - a.stamp) / (b.stamp - a.stamp) : 0.0;
  const Eigen::Quaterniond qa(a.pose.rotation()), qb(b.pose.rotation());
  pose->setIdentity();
  pose->linear() = qa.slerp(f, qb).toRotationMatrix();
  pose->translation() = (1 - f) * a.pose.translation() + f * b.pose.translation();
  return true;
}

// Width and height (metres) of the outline on the plane through the centroid: each corner's
// ray intersected with the plane. nullopt when a ray misses it (grazing view).
std::optional<Eigen::Vector2d> OutlineSizeOnPlane(const std::array<cv::Point2f, 4>& outline,
                                                  const Intrinsics& k, const Centroid& c) {
  std::array<Eigen::Vector3d, 4> p;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d ray((outline[i].x - k.cx) / k.fx, (outline[i].y - k.cy) / k.fy, 1.0);
    const double denom = c.normal_camera.dot(ray);
    if (std::abs(denom) < 1e-6) return std::nullopt;
    const double t = c.normal_camera.dot(c.face_camera) / denom;
    if (!(t > 0)) return std::nullopt;
    p[i] = t * ray;
  }
  return Eigen::Vector2d(0.5 * ((p[1] - p[0]).norm() + (p[2] - p[3]).norm()),
                         0.5 * ((p[3] - p[0]).norm() + (p[2] - p[1]).norm()));
}

struct FrameDetection {
  int object = -1;
  int inliers = 0;
  std::array<cv::Point2f, 4> outline;
  Eigen::Vector3d camera = Eigen::Vector3d::Zero();
  Eigen::Vector3d map = Eigen::Vector3d::Zero();
  Eigen::Vector2d size_m = Eigen::Vector2d::Zero();
  std::string rejected;  // why the detection was not used, empty when used
};

struct FrameResult {
  size_t session = 0;
  int64_t id = 0;  // frame index in its log, + session * 2^32
  double stamp = 0.0;
  bool has_pose = false;
  std::vector<FrameDetection> detections;
};

Json Round(double v, double quantum) { return std::round(v / quantum) * quantum; }

}  // namespace

objectdb::Database RunBuildDb(const BuildDbOptions& options) {
  if (options.out.empty()) throw UsageError("--out is required");
  std::vector<fs::path> inputs;
  objectdb::Database db = BuildDatabase(options.folder, options.features, &inputs);
  EnsureWritableDirectory(options.out);
  objectdb::WriteDatabase(options.out / objectdb::kFileName, db);
  Manifest m;
  m.format = objectdb::kManifestFormat;
  m.version = objectdb::kManifestVersion;
  m.tool = std::string(kTool) + " build-db";
  m.tool_version = ::strata::kVersion;
  m.options = {{"levels", LevelsJson(db.settings.levels)}};
  m.options.update(BuildDbOptionTable().ToJson(options));
  m.units = {{"length", "m"}, {"image", "px"}};
  for (const fs::path& input : inputs) {
    m.AddInput(options.out, input, input.extension() == ".json" ? "metadata" : "image");
  }
  m.AddFile(options.out, "objects", objectdb::kFileName);
  Json objects = Json::array();
  for (const objectdb::Object& o : db.objects) {
    Json views = Json::array();
    for (const objectdb::View& v : o.views) {
      views.push_back({{"source", v.source},
                       {"width", v.width},
                       {"height", v.height},
                       {"keypoints", v.keypoints.size()}});
    }
    objects.push_back({{"name", o.name}, {"aliases", o.aliases}, {"views", views}});
  }
  m.extra = {{"objects", objects}};
  WriteManifest(options.out, m);
  return db;
}

objectdb::Database LoadDatabase(const fs::path& dir_or_file) {
  if (fs::is_regular_file(dir_or_file)) return objectdb::ReadDatabase(dir_or_file);
  if (!fs::is_regular_file(dir_or_file / "manifest.json")) {
    throw ErrorInFile(dir_or_file,
                      "not a built object database (no manifest.json); run strata-label "
                      "build-db on the object folder first");
  }
  const Manifest m =
      ReadManifest(dir_or_file, objectdb::kManifestFormat, {objectdb::kManifestVersion});
  const ManifestFile& f = m.File("objects", dir_or_file / "manifest.json");
  const fs::path path = ResolveInside(dir_or_file, f.path, dir_or_file / "manifest.json");
  if (Sha256OfFile(path) != f.sha256) {
    throw ErrorInFile(path, "SHA-256 differs from the one in manifest.json (file changed)");
  }
  return objectdb::ReadDatabase(path);
}

namespace {

// One session's RGB-D frames and the trajectory that places them in the map frame.
struct SessionInput {
  std::unique_ptr<log::LogReader> log;
  log::CameraCalibration camera;
  Intrinsics k;
  fs::path trajectory_path;
  trajectory::Trajectory trajectory;
  std::vector<log::RgbdFrame> frames;
};

SessionInput ReadSession(const fs::path& log_dir, const fs::path& trajectory_path) {
  SessionInput s;
  s.log = std::make_unique<log::LogReader>(log_dir);
  if (!s.log->info().camera) {
    throw ErrorInFile(s.log->manifest_path(), "the log has no RGB-D camera: nothing to label");
  }
  s.camera = *s.log->info().camera;
  s.k = Intrinsics{s.camera.fx, s.camera.fy,          s.camera.cx,
                   s.camera.cy, s.camera.depth_scale, s.camera.depth_max_m};
  s.trajectory_path = trajectory_path;
  s.trajectory = trajectory::ReadTum(trajectory_path);
  s.frames = s.log->ReadRgbdIndex();
  return s;
}

}  // namespace

Summary Run(const Options& options) {
  if (options.out.empty()) throw UsageError("--out is required");
  if (options.every_n < 1) throw UsageError("--every-n must be at least 1");
  if (options.search_every_n < 1) throw UsageError("--search-every-n must be at least 1");
  std::vector<SessionInput> sessions;
  sessions.push_back(ReadSession(options.log, options.trajectory));
  for (const auto& [log_dir, trajectory_path] : options.sessions) {
    sessions.push_back(ReadSession(log_dir, trajectory_path));
  }
  const objectdb::Database db = LoadDatabase(options.db);
  std::optional<grid::OccupancyGrid> grid;
  if (!options.grid.empty()) grid = grid::ReadMap(options.grid);
  // The frames searched, session by session; a frame's id is its index in its log, plus
  // session * 2^32 after session 0 (the joint graph's ids), so ids stay unique across sessions.
  struct Job {
    size_t session;
    int64_t frame;
  };
  std::vector<Job> ids;
  for (size_t k = 0; k < sessions.size(); ++k) {
    for (size_t i = 0; i < sessions[k].frames.size(); i += static_cast<size_t>(options.every_n)) {
      ids.push_back({k, static_cast<int64_t>(i)});
    }
  }
  EnsureWritableDirectory(options.out);

  // The frames searched: every `coarse` position of each session's list first, then, wave by
  // wave, the unsearched positions within `reach` (search_every_n frames) of a frame with a
  // detection (an object is in view for a run of frames: a run that holds a first-pass frame
  // is searched whole, across up to search_every_n - 1 frames where it was missed). Which
  // frames are searched depends on the detections alone, so not on the thread count.
  const size_t coarse =
      static_cast<size_t>((options.search_every_n + options.every_n - 1) / options.every_n);
  const size_t reach =
      options.search_every_n == 1
          ? 0
          : std::max<size_t>(1, static_cast<size_t>(options.search_every_n / options.every_n));
  std::vector<FrameResult> results(ids.size());
  std::vector<uint8_t> searched(ids.size(), 0);
  std::vector<size_t> wave;
  for (size_t j = 0; j < ids.size(); ++j) {
    if (static_cast<size_t>(ids[j].frame / options.every_n) % coarse == 0) wave.push_back(j);
  }
  Progress progress = options.progress ? Progress(kTool, "keyframes (first pass)", wave.size())
                                       : Progress::Silent();
  const int threads = std::max(1, options.threads > 0 ? options.threads : cli::DefaultThreads());
  if (threads > 1) cv::setNumThreads(1);  // parallel over keyframes instead
  auto search = [&](size_t j) {
    const SessionInput& session = sessions[ids[j].session];
    const log::RgbdFrame& frame = session.frames[ids[j].frame];
    const Intrinsics& k = session.k;
    FrameResult& r = results[j];
    r.session = ids[j].session;
    r.id = (static_cast<int64_t>(ids[j].session) << 32) + ids[j].frame;
    r.stamp = frame.stamp;
    Eigen::Isometry3d map_from_base;
    r.has_pose = PoseAt(session.trajectory, frame.stamp, options.max_pose_gap_s, &map_from_base);
    if (!r.has_pose) return;
    const std::vector<Detection> found =
        DetectObjects(db, session.log->LoadColor(frame), options.detector);
    if (found.empty()) return;
    const cv::Mat depth = session.log->LoadDepth(frame);  // only where something was found
    const Eigen::Isometry3d map_from_camera = map_from_base * session.camera.base_from_camera;
    for (const Detection& d : found) {
      const objectdb::Object& object = db.objects[d.object];
      FrameDetection fd;
      fd.object = d.object;
      fd.inliers = d.inliers;
      fd.outline = d.outline;
      std::string why;
      const std::optional<Centroid> c =
          ObjectCentroid(depth, k, d.outline, object.depth_m, options.centroid, &why);
      if (!c) {
        fd.rejected = "centroid: " + why;
      } else {
        fd.camera = c->object_camera;
        fd.map = map_from_camera * c->object_camera;
        if (const auto size = OutlineSizeOnPlane(d.outline, k, *c)) fd.size_m = *size;
        const double r_max = options.max_size_ratio;
        auto off = [&](double measured, double known) {
          return known > 0 && r_max > 0 && (measured > r_max * known || measured * r_max < known);
        };
        if (off(fd.size_m.x(), object.width_m) || off(fd.size_m.y(), object.height_m)) {
          fd.rejected = "size: outline measures " + std::to_string(fd.size_m.x()) + " x " +
                        std::to_string(fd.size_m.y()) + " m";
        }
      }
      r.detections.push_back(std::move(fd));
    }
  };
  bool first_pass = true;
  while (!wave.empty()) {
    ParallelFor(
        wave.size(), threads, [&](size_t w) { search(wave[w]); },
        [&](size_t done) {
          if (first_pass) progress.Update(done);
        });
    for (size_t j : wave) searched[j] = 1;
    if (first_pass) progress.Finish();
    first_pass = false;
    std::vector<size_t> next;
    for (size_t j : wave) {
      if (results[j].detections.empty()) continue;
      const size_t lo = j >= reach ? j - reach : 0;
      const size_t hi = std::min(ids.size() - 1, j + reach);
      for (size_t q = lo; q <= hi; ++q) {
        if (ids[q].session == ids[j].session && !searched[q]) {
          searched[q] = 2;  // queued
          next.push_back(q);
        }
      }
    }
    std::sort(next.begin(), next.end());
    wave = std::move(next);
  }

  Summary summary;
  summary.frames = static_cast<int>(std::count(searched.begin(), searched.end(), 1));
  std::vector<Observation> observations;
  Json frames_json = Json::array();
  for (size_t j = 0; j < results.size(); ++j) {
    if (!searched[j]) continue;
    const FrameResult& r = results[j];
    if (!r.has_pose) ++summary.skipped;
    Json dets = Json::array();
    for (const FrameDetection& d : r.detections) {
      Json j = {{"object", db.objects[d.object].name}, {"inliers", d.inliers}};
      Json outline = Json::array();
      for (const cv::Point2f& p : d.outline) {
        outline.push_back(Json::array({Round(p.x, 0.01), Round(p.y, 0.01)}));
      }
      j["outline_px"] = outline;
      if (d.rejected.empty() || d.rejected.rfind("size", 0) == 0) {
        j["camera_m"] = Json::array(
            {Round(d.camera.x(), 1e-4), Round(d.camera.y(), 1e-4), Round(d.camera.z(), 1e-4)});
        j["map_m"] =
            Json::array({Round(d.map.x(), 1e-4), Round(d.map.y(), 1e-4), Round(d.map.z(), 1e-4)});
        j["face_size_m"] = Json::array({Round(d.size_m.x(), 1e-3), Round(d.size_m.y(), 1e-3)});
      }
      if (!d.rejected.empty()) {
        j["rejected"] = d.rejected;
      } else {
        observations.push_back({d.object, r.id, d.map, d.inliers});
        ++summary.detections;
      }
      dets.push_back(std::move(j));
    }
    if (!dets.empty()) {
      Json frame = {{"frame", r.id & 0xffffffffLL}, {"stamp", r.stamp}, {"detections", dets}};
      if (sessions.size() > 1) frame["session"] = r.session;
      frames_json.push_back(std::move(frame));
    }
  }
  const std::vector<FusedObject> fused = FuseObservations(observations, options.fusion);

  markers::MarkerSet set;
  std::set<std::string> claimed;
  for (const FusedObject& f : fused) claimed.insert(Lower(db.objects[f.object].name));
  for (const FusedObject& f : fused) {
    const objectdb::Object& object = db.objects[f.object];
    markers::Marker m;
    m.name = object.name;
    m.position = f.position;
    m.spread_m = f.spread_m;
    m.observations = f.observations;
    m.keyframes = f.keyframes;
    for (const std::string& alias : object.aliases) {
      if (claimed.insert(Lower(alias)).second) m.aliases.push_back(alias);
    }
    if (grid) {
      const double cx = (f.position.x() - grid->origin_m.x()) / grid->resolution_m;
      const double cy = (f.position.y() - grid->origin_m.y()) / grid->resolution_m;
      const int col = static_cast<int>(std::floor(cx));
      const int row = grid->height - 1 - static_cast<int>(std::floor(cy));
      if (col >= 0 && col < grid->width && row >= 0 && row < grid->height) {
        m.grid_pixel = Eigen::Vector2i(col, row);
      }
    }
    set.markers.push_back(std::move(m));
  }
  summary.markers = static_cast<int>(set.markers.size());
  markers::WriteMarkers(options.out / "markers.json", set);
  WriteJsonFile(
      options.out / "detections.json",
      Json{{"format", kDetectionsFormat}, {"version", kLabelsVersion}, {"frames", frames_json}});

  Manifest m;
  m.format = kFormat;
  m.version = kLabelsVersion;
  m.tool = kTool;
  m.tool_version = ::strata::kVersion;
  for (size_t k = 0; k < sessions.size(); ++k) {
    const std::string session = k == 0 ? "" : "session_" + std::to_string(k) + "_";
    m.AddInput(options.out, sessions[k].log->manifest_path(), session + "log");
    m.AddInput(options.out, sessions[k].trajectory_path, session + "trajectory");
  }
  m.AddInput(options.out,
             fs::is_regular_file(options.db) ? options.db : options.db / "manifest.json",
             "objects");
  if (grid) m.AddInput(options.out, options.grid, "grid");
  m.options = OptionTable().ToJson(options);
  m.units = {{"length", "m"}, {"image", "px"}, {"time", "s"}};
  m.frames = {{"markers", "map"}, {"camera", "optical: z forward, x right, y down"}};
  m.AddFile(options.out, "markers", "markers.json");
  m.AddFile(options.out, "detections", "detections.json");
  m.extra = {{"frames_searched", summary.frames},
             {"frames_without_pose", summary.skipped},
             {"detections", summary.detections},
             {"markers", summary.markers}};
  WriteManifest(options.out, m);
  return summary;
}

}  // namespace strata::label
