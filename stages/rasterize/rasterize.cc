#include "stages/rasterize/rasterize.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/geometry/line_cells.h"
#include "core/geometry/odometry.h"
#include "core/planning/costmap.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace strata::rasterize {
namespace fs = std::filesystem;

std::vector<Beam> ScanBeams(const log::LaserScan& scan, const log::LaserCalibration& laser,
                            const Pose2& map_from_base, const Options& o) {
  std::vector<Beam> beams;
  beams.reserve(scan.ranges.size());
  const Pose2 map_from_laser = map_from_base * laser.base_from_laser;
  const Eigen::Vector2d origin = map_from_laser.translation();
  const double max_range = std::min(o.max_range_m, laser.range_max_m);
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    const double r = scan.ranges[i];
    if (r < laser.range_min_m) continue;  // invalid reading: no information
    const double a = map_from_laser.yaw + laser.angle_min_rad + laser.angle_increment_rad * i;
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    Beam b;
    b.origin = origin;
    if (r < max_range) {
      b.end = origin + r * dir;
      b.hit = true;
    } else {
      if (o.no_return_free_m <= 0) continue;
      b.end = origin + std::min(o.no_return_free_m, max_range) * dir;
      b.hit = false;
    }
    beams.push_back(b);
  }
  return beams;
}

void Bounds::Add(const std::vector<Beam>& beams) {
  for (const Beam& b : beams) {
    lo = lo.cwiseMin(b.origin).cwiseMin(b.end);
    hi = hi.cwiseMax(b.origin).cwiseMax(b.end);
  }
}

grid::GridGeometry Bounds::Geometry(const Options& o) const {
  Eigen::Vector2d a = lo, b = hi;
  if (!std::isfinite(a.x())) a = b = Eigen::Vector2d::Zero();
  a -= Eigen::Vector2d::Constant(o.margin_m);
  b += Eigen::Vector2d::Constant(o.margin_m);
  grid::GridGeometry g;
  g.resolution_m = o.resolution_m;
  g.origin_m = {std::floor(a.x() / o.resolution_m) * o.resolution_m,
                std::floor(a.y() / o.resolution_m) * o.resolution_m};
  g.width = static_cast<int>(std::ceil((b.x() - g.origin_m.x()) / o.resolution_m)) + 1;
  g.height = static_cast<int>(std::ceil((b.y() - g.origin_m.y()) / o.resolution_m)) + 1;
  return g;
}

grid::GridGeometry BoundsOf(const std::vector<std::vector<Beam>>& scans, const Options& o) {
  Bounds bounds;
  for (const auto& beams : scans) bounds.Add(beams);
  return bounds.Geometry(o);
}

LogOddsGrid::LogOddsGrid(const grid::GridGeometry& geometry, const Options& options)
    : geometry_(geometry), options_(options) {
  grid::CheckGeometry(geometry, "rasterize");
  const size_t n = static_cast<size_t>(geometry.width) * geometry.height;
  log_odds_.assign(n, 0.0f);
  observed_.assign(n, 0);
  last_scan_.assign(n, 0);
}

int64_t LogOddsGrid::AddScan(const std::vector<Beam>& beams) {
  ++scan_counter_;
  const uint32_t stamp_hit = scan_counter_;
  const int w = geometry_.width, h = geometry_.height;
  const double inv_res = 1.0 / geometry_.resolution_m;
  const float hit = static_cast<float>(options_.log_odds_hit);
  const float miss = static_cast<float>(options_.log_odds_miss);
  const float clamp = static_cast<float>(options_.log_odds_clamp);
  auto cell_of = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2i(
        static_cast<int>(std::floor((p.x() - geometry_.origin_m.x()) * inv_res)),
        static_cast<int>(std::floor((p.y() - geometry_.origin_m.y()) * inv_res)));
  };
  auto update = [&](int x, int y, float delta) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    const size_t i = static_cast<size_t>(y) * w + x;
    if (last_scan_[i] == stamp_hit) return;
    last_scan_[i] = stamp_hit;
    observed_[i] = 1;
    log_odds_[i] = std::clamp(log_odds_[i] + delta, -clamp, clamp);
  };
  // Hits first: a cell with a return in this scan is not cleared by another beam of it.
  for (const Beam& b : beams) {
    if (!b.hit) continue;
    const Eigen::Vector2i e = cell_of(b.end);
    update(e.x(), e.y(), hit);
  }
  int64_t visited = 0;
  for (const Beam& b : beams) {
    const Eigen::Vector2i s = cell_of(b.origin);
    const Eigen::Vector2i e = cell_of(b.end);
    // The end cell is excluded for hits (already updated).
    geometry::ForEachLineCell(s.x(), s.y(), e.x(), e.y(), [&](int x, int y) {
      if (b.hit && x == e.x() && y == e.y()) return;
      update(x, y, miss);
      ++visited;
    });
  }
  return visited;
}

grid::OccupancyGrid LogOddsGrid::Occupancy() const {
  grid::OccupancyGrid g;
  g.resolution_m = geometry_.resolution_m;
  g.origin_m = geometry_.origin_m;
  g.width = geometry_.width;
  g.height = geometry_.height;
  g.cells.resize(log_odds_.size());
  for (size_t i = 0; i < log_odds_.size(); ++i) {
    if (!observed_[i]) {
      g.cells[i] = grid::kUnknown;
      continue;
    }
    const double p = 1.0 / (1.0 + std::exp(-static_cast<double>(log_odds_[i])));
    g.cells[i] = static_cast<int8_t>(std::lround(100.0 * p));
  }
  return g;
}

grid::FloatLayer LogOddsGrid::Probability() const {
  grid::FloatLayer layer;
  layer.geometry = geometry_;
  layer.channel = "probability";
  layer.values.resize(log_odds_.size());
  for (size_t i = 0; i < log_odds_.size(); ++i) {
    layer.values[i] =
        observed_[i]
            ? static_cast<float>(1.0 / (1.0 + std::exp(-static_cast<double>(log_odds_[i]))))
            : -1.0f;
  }
  return layer;
}

std::vector<Pose2> ScanPoses(const std::vector<int64_t>& ids, const std::vector<double>& stamps,
                             const std::vector<Pose2>& poses,
                             const std::vector<log::LaserScan>& scans,
                             const std::vector<log::OdometrySample>& odometry,
                             const fs::path& graph_name) {
  if (ids.empty()) throw ErrorInFile(graph_name, "the graph has no nodes");
  // Keyframes sorted by scan index.
  std::vector<size_t> order(ids.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ids[a] < ids[b]; });
  for (size_t k : order) {
    if (ids[k] < 0 || ids[k] >= static_cast<int64_t>(scans.size())) {
      throw ErrorInFile(graph_name, "node " + std::to_string(ids[k]) +
                                        " is not a scan index of the log (" +
                                        std::to_string(scans.size()) + " scans)");
    }
    if (std::abs(stamps[k] - scans[ids[k]].stamp) > 1e-6) {
      throw ErrorInFile(graph_name, "node " + std::to_string(ids[k]) + " has stamp " +
                                        std::to_string(stamps[k]) + " but scan " +
                                        std::to_string(ids[k]) + " of the log has " +
                                        std::to_string(scans[ids[k]].stamp) +
                                        ": the graph was not built from this log");
    }
  }
  std::vector<Pose2> out(scans.size());
  size_t next = 0;  // index into order of the first keyframe after the scan
  for (size_t i = 0; i < scans.size(); ++i) {
    while (next < order.size() && ids[order[next]] <= static_cast<int64_t>(i)) ++next;
    // The keyframe at or before i (or the first one, for scans before it).
    const size_t kf = order[next == 0 ? 0 : next - 1];
    const int64_t kf_scan = ids[kf];
    if (kf_scan == static_cast<int64_t>(i)) {
      out[i] = poses[kf];
    } else if (!odometry.empty()) {
      out[i] = poses[kf] * Between(geometry::OdometryAt(odometry, scans[kf_scan].stamp),
                                   geometry::OdometryAt(odometry, scans[i].stamp));
    } else if (next < order.size() && next > 0) {
      // No odometry: interpolate between the neighbouring keyframes.
      const size_t nk = order[next];
      const double f = static_cast<double>(static_cast<int64_t>(i) - kf_scan) /
                       static_cast<double>(ids[nk] - kf_scan);
      const Pose2 d = Between(poses[kf], poses[nk]);
      out[i] = poses[kf] * Pose2{f * d.x, f * d.y, f * d.yaw};
    } else {
      out[i] = poses[kf];
    }
  }
  return out;
}

namespace {

Eigen::Isometry3d ToIsometry(const Pose2& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
  return t;
}

Pose2 FromIsometry(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.linear();
  return {t.translation().x(), t.translation().y(), std::atan2(r(1, 0), r(0, 0))};
}

void CheckOptions(const Options& o) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw UsageError(std::string(name) + " must be positive");
  };
  positive(o.resolution_m, "--resolution");
  positive(o.max_range_m, "--max-range");
  positive(o.log_odds_hit, "--log-odds-hit");
  positive(o.log_odds_clamp, "--log-odds-clamp");
  positive(o.robot_radius_m, "--robot-radius");
  if (!(o.log_odds_miss < 0)) throw UsageError("--log-odds-miss must be negative");
  if (o.no_return_free_m < 0) throw UsageError("--no-return-free must be >= 0");
  if (o.inflation_radius_m < o.robot_radius_m) {
    throw UsageError("--inflation-radius must be at least --robot-radius");
  }
}

}  // namespace

const cli::OptionTable<Options>& OptionTable() {
  static const cli::OptionTable<Options> table = {
      {"resolution_m", "--resolution", &Options::resolution_m, "Cell size, m"},
      {"max_range_m", "--max-range", &Options::max_range_m, "Returns beyond are no return, m"},
      {"no_return_free_m", "--no-return-free", &Options::no_return_free_m,
       "Free space marked along beams without return, m (0: none)"},
      {"log_odds_hit", "--log-odds-hit", &Options::log_odds_hit, "Log-odds added at a return"},
      {"log_odds_miss", "--log-odds-miss", &Options::log_odds_miss,
       "Log-odds added along a beam (negative)"},
      {"log_odds_clamp", "--log-odds-clamp", &Options::log_odds_clamp, "Log-odds limit"},
      {"margin_m", "--margin", &Options::margin_m, "Unknown border around the map, m"},
      {"robot_radius_m", "--robot-radius", &Options::robot_radius_m,
       "Wheelchair footprint radius, m"},
      {"inflation_radius_m", "--inflation-radius", &Options::inflation_radius_m,
       "Costmap inflation radius, m"},
      {"cost_scaling_factor", "--cost-scaling", &Options::cost_scaling_factor,
       "Inflation cost decay, 1/m"}};
  return table;
}

std::string SessionTrajectoryFile(size_t session) {
  return session == 0 ? "trajectory.tum" : "trajectory.session" + std::to_string(session) + ".tum";
}

namespace {

// One session's scans and their poses in the map frame.
struct Session {
  fs::path manifest_path;
  log::LaserCalibration laser;
  std::vector<log::LaserScan> scans;
  std::vector<log::OdometrySample> odometry;
  std::vector<Pose2> poses;  // one per scan; empty when the graph has no node of the session
  int64_t nodes = 0;         // graph nodes of the session
};

Session ReadSession(const fs::path& log_dir) {
  const log::LogReader reader(log_dir);
  const log::LogInfo& info = reader.info();
  if (!info.laser) throw ErrorInFile(reader.manifest_path(), "the log has no laser scans");
  Session s;
  s.manifest_path = reader.manifest_path();
  s.laser = *info.laser;
  s.scans = reader.ReadScans();
  if (info.has_odometry) s.odometry = reader.ReadOdometry();
  return s;
}

// Poses of every scan from a TUM trajectory holding a pose at each scan's stamp.
std::vector<Pose2> PosesFromTum(const fs::path& path, const std::vector<log::LaserScan>& scans) {
  const trajectory::Trajectory t = trajectory::ReadTum(path);
  std::vector<Pose2> poses(scans.size());
  size_t j = 0;
  for (size_t i = 0; i < scans.size(); ++i) {
    while (j < t.size() && t[j].stamp < scans[i].stamp - 1e-6) ++j;
    if (j == t.size() || std::abs(t[j].stamp - scans[i].stamp) > 1e-6) {
      throw ErrorInFile(path, "no pose with the stamp of scan " + std::to_string(i) + " (" +
                                  std::to_string(scans[i].stamp) + ")");
    }
    poses[i] = FromIsometry(t[j].pose);
  }
  return poses;
}

// Poses of every scan of every session from the graph's nodes. With one session the node ids
// are scan indices; with several, id = session * 2^32 + scan index (strata-align's joint ids).
void PosesFromGraph(const posegraph::Graph& g, const fs::path& graph_input,
                    std::vector<Session>& sessions) {
  if (!g.is_se2()) throw ErrorInFile(graph_input, "expected an SE(2) graph");
  const bool joint = sessions.size() > 1;
  std::vector<std::vector<int64_t>> ids(sessions.size());
  std::vector<std::vector<double>> stamps(sessions.size());
  std::vector<std::vector<Pose2>> node_poses(sessions.size());
  for (const auto& n : g.nodes) {
    if (!n.stamp) throw ErrorInFile(graph_input, "node " + std::to_string(n.id) + " has no stamp");
    const int64_t session = joint ? n.id >> 32 : 0;
    if (session < 0 || session >= static_cast<int64_t>(sessions.size())) {
      throw ErrorInFile(graph_input, "node " + std::to_string(n.id) + " belongs to session " +
                                         std::to_string(session) + " (id >> 32) but " +
                                         std::to_string(sessions.size()) + " logs were given");
    }
    ids[session].push_back(joint ? (n.id & 0xffffffffLL) : n.id);
    stamps[session].push_back(*n.stamp);
    node_poses[session].push_back(n.pose2);
  }
  if (ids[0].empty()) throw ErrorInFile(graph_input, "the graph has no node of session 0");
  for (size_t k = 0; k < sessions.size(); ++k) {
    Session& s = sessions[k];
    s.nodes = static_cast<int64_t>(ids[k].size());
    if (ids[k].empty()) continue;
    s.poses = ScanPoses(ids[k], stamps[k], node_poses[k], s.scans, s.odometry, graph_input);
  }
}

}  // namespace

Stats Run(const Options& options, const std::string& tool) {
  CheckOptions(options);
  std::vector<Session> sessions;
  sessions.push_back(ReadSession(options.log));
  for (const fs::path& log_dir : options.session_logs) sessions.push_back(ReadSession(log_dir));
  const bool joint = sessions.size() > 1;

  fs::path graph_input;
  const bool from_tum = options.graph.extension() == ".tum";
  if (from_tum) {
    if (joint) throw UsageError("several logs need a joint pose graph folder, not a .tum file");
    graph_input = options.graph;
    sessions[0].poses = PosesFromTum(options.graph, sessions[0].scans);
  } else {
    const posegraph::Graph g = posegraph::ReadGraphFolder(options.graph);
    graph_input = ManifestDir(options.graph) / "manifest.json";
    PosesFromGraph(g, graph_input, sessions);
  }

  // Two passes over the scans, the beams of one scan at a time: the bounds, then the grid (the
  // beams of a whole log would be ~27 MB a minute, 1 GB for an hour). Sessions in order.
  Stats stats;
  Bounds bounds;
  size_t total_scans = 0;
  for (const Session& s : sessions) {
    if (s.poses.empty()) continue;
    total_scans += s.scans.size();
    for (size_t i = 0; i < s.scans.size(); ++i) {
      const std::vector<Beam> beams = ScanBeams(s.scans[i], s.laser, s.poses[i], options);
      stats.rays += static_cast<int64_t>(beams.size());
      bounds.Add(beams);
    }
  }
  LogOddsGrid grid(bounds.Geometry(options), options);
  Progress progress(tool, "scans", total_scans);
  size_t done = 0;
  for (const Session& s : sessions) {
    if (s.poses.empty()) continue;
    for (size_t i = 0; i < s.scans.size(); ++i, ++done) {
      stats.cells_visited += grid.AddScan(ScanBeams(s.scans[i], s.laser, s.poses[i], options));
      if (done % 100 == 0) progress.Update(done);
    }
  }
  progress.Finish();
  stats.scans = static_cast<int64_t>(total_scans);
  const grid::OccupancyGrid occupancy = grid.Occupancy();

  planning::GridFrame frame;
  frame.resolution_m = occupancy.resolution_m;
  frame.origin_m = occupancy.origin_m;
  frame.width = occupancy.width;
  frame.height = occupancy.height;
  planning::CostmapOptions costmap_options;
  costmap_options.footprint_radius_m = options.robot_radius_m;
  costmap_options.inflation_radius_m = options.inflation_radius_m;
  costmap_options.cost_scaling_factor = options.cost_scaling_factor;
  // The costmap of the grid as grid.pgm saves it and map_server loads it (cells 26..64 are
  // unknown there), so costmap.pgm is the costmap of grid.yaml: the one strata-route and a nav2
  // user plan on, not one of cells nobody else sees.
  std::vector<int8_t> saved(occupancy.cells.size());
  const grid::MapYaml trinary;
  for (size_t i = 0; i < saved.size(); ++i) {
    saved[i] = grid::LoadPixel(grid::TrinaryPixel(occupancy.cells[i]), trinary);
  }
  const planning::Costmap costmap = planning::BuildCostmap(frame, saved, {}, costmap_options);

  EnsureWritableDirectory(options.out);
  grid::WriteMap(occupancy, options.out, "grid");
  grid::WriteLayerExr(grid.Probability(), options.out / "grid.exr");
  grid::WriteCostmap({occupancy.geometry(), costmap.costs}, options.out, "costmap");
  {
    // preview.png: the grid (top row first) with the trajectory in red, for people.
    cv::Mat image(occupancy.height, occupancy.width, CV_8UC3);
    for (int y = 0; y < occupancy.height; ++y) {
      for (int x = 0; x < occupancy.width; ++x) {
        const uint8_t v = grid::TrinaryPixel(occupancy.at(x, y));
        image.at<cv::Vec3b>(occupancy.height - 1 - y, x) = cv::Vec3b(v, v, v);
      }
    }
    for (const Session& s : sessions) {
      for (const Pose2& p : s.poses) {
        const int x =
            static_cast<int>(std::floor((p.x - occupancy.origin_m.x()) / occupancy.resolution_m));
        const int y =
            static_cast<int>(std::floor((p.y - occupancy.origin_m.y()) / occupancy.resolution_m));
        if (x >= 0 && y >= 0 && x < occupancy.width && y < occupancy.height) {
          image.at<cv::Vec3b>(occupancy.height - 1 - y, x) = cv::Vec3b(0, 0, 255);
        }
      }
    }
    WriteFileAtomicVia(options.out / "preview.png", [&](const fs::path& temp) {
      if (!cv::imwrite(temp.string(), image)) throw Error("cannot write " + temp.string());
    });
  }
  for (size_t k = 0; k < sessions.size(); ++k) {
    const Session& s = sessions[k];
    if (s.poses.empty()) continue;
    trajectory::Trajectory trajectory;
    for (size_t i = 0; i < s.scans.size(); ++i) {
      trajectory.push_back({s.scans[i].stamp, ToIsometry(s.poses[i])});
    }
    trajectory::WriteTum(options.out / SessionTrajectoryFile(k), trajectory);
  }

  Manifest manifest;
  manifest.format = kFormat;
  manifest.version = kVersion;
  manifest.tool = tool;
  manifest.tool_version = ::strata::kVersion;
  manifest.AddInput(options.out, graph_input, from_tum ? "trajectory" : "graph");
  for (size_t k = 0; k < sessions.size(); ++k) {
    manifest.AddInput(options.out, sessions[k].manifest_path,
                      k == 0 ? "log" : "session_" + std::to_string(k) + "_log");
  }
  manifest.options = OptionTable().ToJson(options);
  manifest.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  manifest.frames = {{"grid", "map"}, {"trajectory", "map_from_base"}};
  manifest.AddFile(options.out, "grid_yaml", "grid.yaml");
  manifest.AddFile(options.out, "grid_image", "grid.pgm");
  manifest.AddFile(options.out, "probability", "grid.exr");
  manifest.AddFile(options.out, "costmap_yaml", "costmap.yaml");
  manifest.AddFile(options.out, "costmap_image", "costmap.pgm");
  manifest.AddFile(options.out, "trajectory", "trajectory.tum");
  for (size_t k = 1; k < sessions.size(); ++k) {
    if (!sessions[k].poses.empty()) {
      manifest.AddFile(options.out, "session_" + std::to_string(k) + "_trajectory",
                       SessionTrajectoryFile(k));
    }
  }
  manifest.AddFile(options.out, "preview", "preview.png");
  int64_t occupied = 0, free_cells = 0;
  for (int8_t c : occupancy.cells) {
    if (c >= grid::kSaveOccupiedCell) ++occupied;
    if (c >= 0 && c <= grid::kSaveFreeCell) ++free_cells;
  }
  manifest.extra["grid"] = {{"width", occupancy.width},
                            {"height", occupancy.height},
                            {"resolution_m", occupancy.resolution_m},
                            {"origin_m", {occupancy.origin_m.x(), occupancy.origin_m.y()}},
                            {"occupied_cells", occupied},
                            {"free_cells", free_cells}};
  manifest.extra["scans"] = stats.scans;
  manifest.extra["rays"] = stats.rays;
  if (joint) {
    Json list = Json::array();
    for (size_t k = 0; k < sessions.size(); ++k) {
      const Session& s = sessions[k];
      list.push_back({{"session", k},
                      {"in_graph", !s.poses.empty()},
                      {"nodes", s.nodes},
                      {"scans", s.poses.empty() ? 0 : s.scans.size()}});
    }
    manifest.extra["sessions"] = list;
  }
  WriteManifest(options.out, manifest);
  return stats;
}

}  // namespace strata::rasterize
