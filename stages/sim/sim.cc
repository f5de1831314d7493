#include "stages/sim/sim.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/version.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/sim/motion.h"
#include "stages/sim/png.h"
#include "stages/sim/scene.h"
#include "stages/sim/sensors.h"
#include "stages/sim/truth.h"

namespace strata::sim {
namespace fs = std::filesystem;

namespace {

constexpr const char* kTool = "strata-sim";
// Sensor clocks are not synchronised: each stream starts at its own phase.
constexpr double kLaserPhaseS = 0.005;
constexpr double kCameraPhaseS = 0.013;
// The wheelchair's height band for the obstacle grid (floor clearance to a seated user's head).
constexpr double kObstacleBandLoM = 0.02;
constexpr double kObstacleBandHiM = 1.5;

std::vector<double> Stamps(double phase_s, double rate_hz, double duration_s) {
  std::vector<double> stamps;
  for (int64_t k = 0;; ++k) {
    const double t = phase_s + k / rate_hz;
    if (t > duration_s + 1e-9) break;
    stamps.push_back(t);
  }
  return stamps;
}

void WriteBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json ObjectsJson(const World& world) {
  Json objects = Json::array();
  for (const Object& o : world.objects) {
    // The two faces that carry the printed texture squarely (local +x and -x): what a detector
    // sees, and where a centroid of depth pixels lands (half the box depth from the centroid).
    Json faces = Json::array();
    for (double side : {1.0, -1.0}) {
      const Eigen::Vector3d n(side * std::cos(o.yaw_rad), side * std::sin(o.yaw_rad), 0.0);
      faces.push_back({{"center_m", Vec(o.Centroid() + 0.5 * o.size_m.x() * n)},
                       {"normal", Vec(n)},
                       {"width_m", o.size_m.y()},
                       {"height_m", o.size_m.z()}});
    }
    objects.push_back({{"name", o.name},
                       {"aliases", o.aliases},
                       {"centroid_m", Vec(o.Centroid())},
                       {"faces", faces},
                       {"size_m", Vec(o.size_m)},
                       {"yaw_rad", o.yaw_rad},
                       {"room", RoomAt(world, o.center)},
                       {"folder", Slug(o.name)}});
  }
  return objects;
}

// Writes DIR (the truth folder) and returns the true trajectory it holds, at the odometry stamps.
trajectory::Trajectory WriteTruth(const World& world, const std::vector<Move>& moves,
                                  const Scene& scene, const Trajectory& trajectory,
                                  const std::vector<double>& odometry_stamps,
                                  const Options& options, const fs::path& dir) {
  EnsureWritableDirectory(dir);
  Manifest m;
  m.format = "strata.sim_truth";
  m.version = 1;
  m.tool = kTool;
  m.tool_version = kVersion;
  m.AddInput(dir, options.world, "world");
  if (!options.route.empty()) m.AddInput(dir, options.route, "route");
  if (!options.moves.empty()) m.AddInput(dir, options.moves, "moves");
  m.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  m.frames = {{"map", "world frame of the world file: x east, y north, z up"}};

  trajectory::Trajectory poses;
  for (double t : odometry_stamps) {
    const Pose2 p = trajectory.PoseAt(t);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
    poses.push_back({t, pose});
  }
  trajectory::WriteTum(dir / "trajectory.tum", poses);
  m.AddFile(dir, "trajectory", "trajectory.tum");

  const Eigen::Vector2d start = world.start.translation();
  const grid::OccupancyGrid laser_grid = RasterizeGrid(
      scene, options.grid_resolution_m, world.laser.height_m, world.laser.height_m, start);
  grid::WriteMap(laser_grid, dir, "grid");
  m.AddFile(dir, "grid_image", "grid.pgm");
  m.AddFile(dir, "grid", "grid.yaml");
  const grid::OccupancyGrid obstacles =
      RasterizeGrid(scene, options.grid_resolution_m, kObstacleBandLoM, kObstacleBandHiM, start);
  grid::WriteMap(obstacles, dir, "obstacles");
  m.AddFile(dir, "obstacles_image", "obstacles.pgm");
  m.AddFile(dir, "obstacles", "obstacles.yaml");
  markers::WriteMarkers(dir / "markers.json", TrueMarkers(world, laser_grid));
  m.AddFile(dir, "markers", "markers.json");

  Json rooms = Json::array();
  for (const Room& r : world.rooms) {
    Json poly = Json::array();
    for (const auto& p : r.polygon) poly.push_back(Json::array({p.x(), p.y()}));
    rooms.push_back({{"name", r.name}, {"polygon", poly}});
  }
  WriteJsonFile(dir / "objects.json", Json{{"format", "strata.sim_objects"},
                                           {"version", 1},
                                           {"frame", "map"},
                                           {"objects", ObjectsJson(world)},
                                           {"rooms", rooms}});
  m.AddFile(dir, "objects", "objects.json");
  // The world file as used: with another route, the world's own replaced by it; moved
  // furniture and objects where they stood.
  if (options.route.empty() && moves.empty()) {
    WriteFileAtomic(dir / "world.json", ReadFileText(options.world));
  } else {
    Json used = ReadJsonFile(options.world);
    if (!options.route.empty()) {
      World reread = world;
      used["route"] = LoadRoute(options.route, &reread);
    }
    ApplyMoves(moves, &used);
    WriteJsonFile(dir / "world.json", used);
  }
  m.AddFile(dir, "world", "world.json");
  m.extra = {{"grid",
              {{"resolution_m", options.grid_resolution_m},
               {"laser_plane_m", world.laser.height_m},
               {"obstacle_band_m", {kObstacleBandLoM, kObstacleBandHiM}}}},
             {"duration_s", trajectory.duration()}};
  WriteManifest(dir, m);
  return poses;
}

}  // namespace

std::string Slug(const std::string& name) {
  std::string s;
  for (unsigned char c : name) {
    if (std::isalnum(c)) {
      s += static_cast<char>(std::tolower(c));
    } else if (!s.empty() && s.back() != '_') {
      s += '_';
    }
  }
  while (!s.empty() && s.back() == '_') s.pop_back();
  return s;
}

void ExportObjects(const World& world, const fs::path& world_file, const fs::path& dir) {
  if (world.objects.empty()) throw ErrorInFile(world_file, "/objects: the world has no objects");
  EnsureWritableDirectory(dir);
  std::error_code ec;
  fs::remove(dir / "manifest.json", ec);
  Manifest m;
  m.format = "strata.object_db";
  m.version = 1;
  m.tool = kTool;
  m.tool_version = kVersion;
  m.AddInput(dir, world_file, "world");
  m.units = {{"length", "m"}};
  Json list = Json::array();
  for (const Object& o : world.objects) {
    const std::string slug = Slug(o.name);
    EnsureWritableDirectory(dir / slug);
    const cv::Size size = ObjectTextureSize(o);
    const cv::Mat face =
        DrawObjectTexture(o, NameSeed("object:" + o.name), size.width, size.height);
    WriteBytes(dir / slug / "reference.png", EncodePng(face, dir / slug / "reference.png"));
    WriteJsonFile(dir / slug / "object.json",
                  Json{{"format", "strata.object"},
                       {"version", 1},
                       {"name", o.name},
                       {"aliases", o.aliases},
                       {"size_m", Vec(o.size_m)},
                       {"images", Json::array({{{"path", "reference.png"},
                                                {"face", "each vertical face"},
                                                {"width_m", o.size_m.y()},
                                                {"height_m", o.size_m.z()}}})}});
    m.AddFile(dir, "image", slug + "/reference.png");
    m.AddFile(dir, "metadata", slug + "/object.json");
    list.push_back({{"name", o.name}, {"folder", slug}});
  }
  m.extra = {{"objects", list}};
  WriteManifest(dir, m);
}

void Run(const Options& options, const std::string& progress_tool) {
  World world = LoadWorld(options.world);
  if (!options.route.empty()) LoadRoute(options.route, &world);
  // Moved before the scene is built, so every sensor and the truth see them where they are now.
  const std::vector<Move> moves =
      options.moves.empty() ? std::vector<Move>{} : LoadMoves(options.moves, &world);
  if (options.camera_rate_hz < 0 || options.camera_rate_hz > 30) {
    throw UsageError("--camera-rate must be in (0, 30] Hz (0 = the world's rate)");
  }
  if (options.max_duration_s < 0) throw UsageError("--max-duration must not be negative");
  if (options.export_objects) {
    ExportObjects(world, options.world, options.out);
    return;
  }
  if (options.camera_rate_hz > 0) world.camera.rate_hz = options.camera_rate_hz;
  const int threads = options.threads > 0 ? options.threads : cli::DefaultThreads();

  EnsureWritableDirectory(options.out);
  std::error_code ec;
  fs::remove(options.out / "manifest.json", ec);  // never a stale "complete" log
  const Scene scene(world, Scene::kCellM, threads);
  const Trajectory trajectory(world, options.max_duration_s > 0 ? options.max_duration_s : 1e9);
  const double duration = trajectory.duration();

  const std::vector<double> odo_stamps = Stamps(0.0, world.odometry.rate_hz, duration);
  const std::vector<double> scan_stamps = Stamps(kLaserPhaseS, world.laser.rate_hz, duration);
  const std::vector<double> frame_stamps =
      options.no_rgbd ? std::vector<double>{}
                      : Stamps(kCameraPhaseS, world.camera.rate_hz, duration);

  log::LogInfo info;
  info.name = world.name;
  info.source = "strata-sim";
  info.time_base = "simulated seconds from the start of the route";
  info.odometry_source = "simulated wheel encoders (slip, scale and yaw bias)";
  log::LaserCalibration laser;
  laser.base_from_laser = world.laser.base_from_laser;
  laser.mount_height_m = world.laser.height_m;
  laser.beam_count = world.laser.beam_count;
  laser.angle_min_rad = world.laser.angle_min_rad;
  laser.angle_increment_rad = world.laser.angle_increment_rad;
  laser.range_min_m = world.laser.range_min_m;
  laser.range_max_m = world.laser.range_max_m;
  info.laser = laser;
  if (!options.no_rgbd) {
    log::CameraCalibration cam;
    cam.width = world.camera.width, cam.height = world.camera.height;
    cam.fx = world.camera.fx, cam.fy = world.camera.fy;
    cam.cx = world.camera.cx, cam.cy = world.camera.cy;
    cam.depth_scale = world.camera.depth_scale;
    cam.depth_max_m = world.camera.depth_max_m;
    cam.base_from_camera = world.camera.base_from_camera;
    info.camera = cam;
  }
  info.has_odometry = true;
  info.has_ground_truth = true;
  if (!world.objects.empty()) info.object_database = "objects";

  // Truth and the object database first: the log's manifest comes last.
  const trajectory::Trajectory truth =
      WriteTruth(world, moves, scene, trajectory, odo_stamps, options, options.out / "truth");
  if (!world.objects.empty()) ExportObjects(world, options.world, options.out / "objects");

  log::LogWriter writer(options.out, info);
  std::vector<Pose2> true_odo;
  for (double t : odo_stamps) true_odo.push_back(trajectory.PoseAt(t));
  const std::vector<Pose2> odo = SimulateOdometry(true_odo, world.odometry, options.seed);
  for (size_t k = 0; k < odo.size(); ++k) writer.AddOdometry({odo_stamps[k], odo[k]});

  const size_t total = scan_stamps.size() + frame_stamps.size();
  Progress p = progress_tool.empty() ? Progress::Silent()
                                     : Progress(progress_tool, "scans and frames", total);
  std::vector<log::LaserScan> scans(scan_stamps.size());
  ParallelFor(
      scan_stamps.size(), threads,
      [&](size_t i) {
        Rng rng(MixSeed(options.seed, kStreamLaser, i));
        scans[i].stamp = scan_stamps[i];
        scans[i].ranges = SimulateScan(scene, world.laser, trajectory.PoseAt(scan_stamps[i]), rng);
      },
      [&](size_t done) { p.Update(done); });
  for (auto& s : scans) writer.AddScan(std::move(s));

  // Frames of an earlier, longer run into the same folder would linger unlisted: remove ours.
  if (fs::is_directory(options.out / "rgbd", ec)) {
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(options.out / "rgbd")) {
      const std::string n = e.path().filename().string();
      const bool ours = n.size() == 16 && n.find_first_not_of("0123456789") == 6 &&
                        (n.substr(6) == "-color.png" || n.substr(6) == "-depth.png");
      if (ours) stale.push_back(e.path());
    }
    for (const auto& f : stale) fs::remove(f, ec);
  }
  if (!frame_stamps.empty()) EnsureWritableDirectory(options.out / "rgbd");
  std::vector<log::RgbdFrame> frames(frame_stamps.size());
  ParallelFor(
      frame_stamps.size(), threads,
      [&](size_t i) {
        Rng rng(MixSeed(options.seed, kStreamCamera, i));
        const RgbdImages images =
            SimulateRgbd(scene, world.camera, trajectory.PoseAt(frame_stamps[i]), rng);
        char name[32];
        std::snprintf(name, sizeof name, "%06zu", i);
        frames[i] = {frame_stamps[i], std::string("rgbd/") + name + "-color.png",
                     std::string("rgbd/") + name + "-depth.png"};
        WriteBytes(options.out / frames[i].color_path,
                   EncodeStoredColorPng(images.color, options.out / frames[i].color_path));
        WriteBytes(options.out / frames[i].depth_path,
                   EncodeDepthPng(images.depth, options.out / frames[i].depth_path));
      },
      [&](size_t done) { p.Update(scan_stamps.size() + done); });
  for (const auto& f : frames) writer.AddRgbdFrameFiles(f);
  p.Update(total);

  writer.SetGroundTruth(truth);
  writer.AddInput(options.world, "world");
  if (!options.route.empty()) writer.AddInput(options.route, "route");
  if (!options.moves.empty()) writer.AddInput(options.moves, "moves");
  Options used = options;
  used.camera_rate_hz = world.camera.rate_hz;  // the rate the frames have
  writer.SetProvenance(kTool, OptionTable().ToJson(used));
  writer.Finish();
  p.Finish();
}

}  // namespace strata::sim
