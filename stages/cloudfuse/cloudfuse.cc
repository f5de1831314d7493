#include "stages/cloudfuse/cloudfuse.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string_view>

#include <Eigen/Geometry>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/text.h"
#include "common/version.h"
#include "core/visual/plane.h"
#include "formats/cloud/cloud.h"
#include "formats/features/features.h"
#include "formats/posegraph/posegraph.h"
#include "stages/cloudfuse/cloud_ops.h"

namespace strata::cloudfuse {
namespace fs = std::filesystem;

namespace {

uint64_t Key(double x, double y, double z, double voxel) {
  auto axis = [&](double v) {
    const int64_t i = static_cast<int64_t>(std::floor(v / voxel)) + (int64_t{1} << 20);
    if (i < 0 || i >= (int64_t{1} << 21))
      throw Error("cloudfuse: point outside the ±20000 voxel range");
    return static_cast<uint64_t>(i);
  };
  return (axis(x) << 42) | (axis(y) << 21) | axis(z);
}

// Gives the pages of freed heap memory back to the system: the OctoMap's nodes and the node
// clouds' buffers are many small blocks that glibc keeps in the process after they are freed,
// so the point steps that follow would otherwise add their peak on top of the fused map's.
void ReleaseFreedMemory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

// One keyframe on its way into the maps: its points in the map frame, their voxels, its rays.
struct Placed {
  bool placed = false;  // false: no pose (trajectory input), left out
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<uint8_t, 3>> colors;
  VoxelMap::Buckets buckets;
  cloud::OctoMapScan scan;
};

int ShardOf(uint64_t key) {
  return static_cast<int>((key * 0x9E3779B97F4A7C15ull) >> 60) % VoxelMap::kShards;
}

void CheckOptions(const Options& o) {
  if (!(o.voxel_m > 0)) throw UsageError("--voxel-m must be positive");
  if (!(o.octomap_resolution_m > 0)) throw UsageError("--octomap-resolution-m must be positive");
  if (o.outlier_k < 1 || o.normal_k < 3) throw UsageError("--outlier-k >= 1, --normal-k >= 3");
  if (!(o.up.norm() > 0.5)) throw UsageError("--up must be a non-zero direction");
  if (!(o.max_pose_gap_s >= 0)) throw UsageError("--max-pose-gap-s must be non-negative");
}

}  // namespace

void VoxelMap::Accumulate(Cell& c, const Eigen::Vector3f& p, const std::array<uint8_t, 3>& rgb,
                          const Eigen::Vector3f& viewpoint) {
  c.x += p.x();
  c.y += p.y();
  c.z += p.z();
  c.r += rgb[0];
  c.g += rgb[1];
  c.b += rgb[2];
  c.vx += viewpoint.x();
  c.vy += viewpoint.y();
  c.vz += viewpoint.z();
  ++c.n;
}

void VoxelMap::Insert(const Eigen::Vector3f& p, const std::array<uint8_t, 3>& rgb,
                      const Eigen::Vector3f& viewpoint) {
  const uint64_t key = Key(p.x(), p.y(), p.z(), voxel_m_);
  Accumulate(shards_[ShardOf(key)][key], p, rgb, viewpoint);
}

VoxelMap::Buckets VoxelMap::Bucket(const std::vector<Eigen::Vector3f>& points) const {
  Buckets b;
  b.keys.resize(points.size());
  std::array<uint32_t, kShards> count{};
  std::vector<uint8_t> shard(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    b.keys[i] = Key(points[i].x(), points[i].y(), points[i].z(), voxel_m_);
    shard[i] = static_cast<uint8_t>(ShardOf(b.keys[i]));
    ++count[shard[i]];
  }
  b.start[0] = 0;
  for (int k = 0; k < kShards; ++k) b.start[k + 1] = b.start[k] + count[k];
  std::array<uint32_t, kShards> next;
  std::copy(b.start.begin(), b.start.end() - 1, next.begin());
  b.order.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) b.order[next[shard[i]]++] = static_cast<uint32_t>(i);
  return b;
}

void VoxelMap::InsertShard(int shard, const std::vector<Eigen::Vector3f>& points,
                           const Buckets& buckets,
                           const std::vector<std::array<uint8_t, 3>>& colors,
                           const Eigen::Vector3f& viewpoint) {
  auto& cells = shards_[shard];
  for (uint32_t j = buckets.start[shard]; j < buckets.start[shard + 1]; ++j) {
    const uint32_t i = buckets.order[j];
    Accumulate(cells[buckets.keys[i]], points[i], colors[i], viewpoint);
  }
}

VoxelMap::Cell& VoxelMap::Shard::operator[](uint64_t key) {
  if (4 * (size_ + 1) > 3 * slot_keys_.size()) Grow();
  const size_t mask = slot_keys_.size() - 1;
  for (size_t i = Slot(key, mask);; i = (i + 1) & mask) {
    if (slot_keys_[i] == key) return const_cast<Cell&>(cell(slot_cells_[i]));
    if (slot_keys_[i] == kEmpty) {
      if ((size_ >> kBlockBits) == blocks_.size()) {
        blocks_.push_back(std::make_unique<Cell[]>(size_t{1} << kBlockBits));
      }
      slot_keys_[i] = key;
      slot_cells_[i] = static_cast<uint32_t>(size_++);
      return const_cast<Cell&>(cell(slot_cells_[i]));
    }
  }
}

void VoxelMap::Shard::Grow() {
  if (size_ >= (size_t{1} << 31)) throw Error("cloudfuse: too many voxels in one shard");
  std::vector<uint64_t> old_keys = std::move(slot_keys_);
  std::vector<uint32_t> old_cells = std::move(slot_cells_);
  const size_t slots = std::max<size_t>(1 << 10, 2 * old_keys.size());
  slot_keys_.assign(slots, kEmpty);
  slot_cells_.assign(slots, 0);
  const size_t mask = slots - 1;
  for (size_t k = 0; k < old_keys.size(); ++k) {
    if (old_keys[k] == kEmpty) continue;
    size_t i = Slot(old_keys[k], mask);
    while (slot_keys_[i] != kEmpty) i = (i + 1) & mask;
    slot_keys_[i] = old_keys[k];
    slot_cells_[i] = old_cells[k];
  }
}

void VoxelMap::Shard::Release() {
  slot_keys_ = {};
  slot_cells_ = {};
  blocks_ = std::vector<std::unique_ptr<Cell[]>>();
  size_ = 0;
}

size_t VoxelMap::size() const {
  size_t n = 0;
  for (const auto& cells : shards_) n += cells.size();
  return n;
}

void VoxelMap::TakeCentroids(std::vector<Eigen::Vector3f>* points,
                             std::vector<Eigen::Vector3f>* viewpoints,
                             std::vector<std::array<uint8_t, 3>>* colors) {
  std::vector<std::pair<uint64_t, const Cell*>> order;
  order.reserve(size());
  for (const Shard& shard : shards_) {
    shard.ForEach([&](uint64_t key, const Cell& cell) { order.emplace_back(key, &cell); });
  }
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  points->clear();
  viewpoints->clear();
  colors->clear();
  points->reserve(order.size());
  viewpoints->reserve(order.size());
  colors->reserve(order.size());
  for (const auto& [key, c] : order) {
    const double n = c->n;
    points->emplace_back(static_cast<float>(c->x / n), static_cast<float>(c->y / n),
                         static_cast<float>(c->z / n));
    viewpoints->emplace_back(c->vx / c->n, c->vy / c->n, c->vz / c->n);
    colors->push_back({static_cast<uint8_t>((c->r + c->n / 2) / c->n),
                       static_cast<uint8_t>((c->g + c->n / 2) / c->n),
                       static_cast<uint8_t>((c->b + c->n / 2) / c->n)});
  }
  order = {};
  for (Shard& shard : shards_) shard.Release();
}

std::vector<std::pair<uint64_t, VoxelMap::Cell>> VoxelMap::Sorted() const {
  std::vector<std::pair<uint64_t, Cell>> out;
  for (const Shard& shard : shards_) {
    shard.ForEach([&](uint64_t key, const Cell& cell) { out.emplace_back(key, cell); });
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

bool PoseAt(const trajectory::Trajectory& t, double stamp, double max_gap_s,
            Eigen::Isometry3d* pose) {
  if (t.empty()) return false;
  const auto after = std::lower_bound(t.begin(), t.end(), stamp,
                                      [](const auto& p, double s) { return p.stamp < s; });
  if (after != t.end() && after->stamp == stamp) {
    *pose = after->pose;
    return true;
  }
  if (after == t.begin() || after == t.end()) {
    const auto& end = after == t.begin() ? t.front() : t.back();
    if (std::abs(end.stamp - stamp) > max_gap_s) return false;
    *pose = end.pose;
    return true;
  }
  const auto& a = *(after - 1);
  const auto& b = *after;
  if (stamp - a.stamp > max_gap_s || b.stamp - stamp > max_gap_s) return false;
  const double f = b.stamp > a.stamp ? (stamp - a.stamp) / (b.stamp - a.stamp) : 0.0;
  const Eigen::Quaterniond qa(a.pose.linear()), qb(b.pose.linear());
  pose->setIdentity();
  pose->translation() = (1 - f) * a.pose.translation() + f * b.pose.translation();
  pose->linear() = qa.slerp(f, qb).normalized().toRotationMatrix();
  return true;
}

namespace {

// One session's keyframe clouds: its extract folder and the trajectory they are placed on.
struct Source {
  fs::path dir;
  fs::path manifest_path;
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  std::map<std::string, std::string> cloud_digests;  // cloud file -> SHA-256
  std::vector<std::string> clouds;                   // cloud files in the manifest's order
  fs::path trajectory_path;
  trajectory::Trajectory trajectory;
};

Source ReadSource(const fs::path& features_dir) {
  Source source;
  source.dir = features_dir;
  source.manifest_path = features_dir / "manifest.json";
  const Manifest fm =
      ReadManifest(source.manifest_path, features::kManifestFormat, {features::kManifestVersion});
  source.base_from_camera = features::BaseFromCamera(fm, source.manifest_path);
  for (const auto& f : fm.files) {
    if (f.role != "cloud") continue;
    source.cloud_digests[f.path] = f.sha256;
    source.clouds.push_back(f.path);
  }
  return source;
}

struct NodeRef {
  size_t source = 0;  // session index
  int64_t id = 0;     // keyframe id in that session's extract folder
};

}  // namespace

Summary Run(const Options& input) {
  Options o = input;
  CheckOptions(o);
  o.up.normalize();
  // Poses: an SE(3) graph (node id -> pose), or a trajectory the keyframes are placed on.
  const bool from_trajectory = o.graph.extension() == ".tum";
  posegraph::Graph graph;
  trajectory::Trajectory base_trajectory;
  if (from_trajectory) {
    base_trajectory = trajectory::ReadTum(o.graph);
    if (base_trajectory.empty()) throw ErrorInFile(o.graph, "the trajectory has no poses");
  } else {
    graph = posegraph::ReadGraphFolder(o.graph);
    if (graph.is_se2()) throw ErrorInFile(o.graph, "cloudfuse needs an SE(3) pose graph");
  }
  // The sessions: session 0 (o.graph, o.features), then o.sessions, each a trajectory and its
  // extract folder; the nodes to fuse, session by session: the graph's, or every keyframe cloud
  // of the session's extract folder (by id).
  std::vector<Source> sources;
  sources.push_back(ReadSource(o.features));
  if (from_trajectory) sources[0].trajectory = std::move(base_trajectory);
  for (const auto& [trajectory_path, features_dir] : o.sessions) {
    if (!from_trajectory || trajectory_path.extension() != ".tum") {
      throw UsageError("several sessions need a TUM trajectory (*.tum) for each");
    }
    Source source = ReadSource(features_dir);
    source.trajectory_path = trajectory_path;
    source.trajectory = trajectory::ReadTum(trajectory_path);
    if (source.trajectory.empty())
      throw ErrorInFile(trajectory_path, "the trajectory has no poses");
    sources.push_back(std::move(source));
  }
  sources[0].trajectory_path = o.graph;
  std::vector<NodeRef> node_ids;
  std::map<int64_t, Eigen::Isometry3d> graph_poses;
  if (from_trajectory) {
    for (size_t k = 0; k < sources.size(); ++k) {
      for (const std::string& rel : sources[k].clouds) {
        const std::string stem = fs::path(rel).stem().string();
        int64_t id = 0;
        if (!text::ParseInt64(stem, &id) || rel != features::NodeCloudPath(id)) {
          throw ErrorInFile(sources[k].manifest_path,
                            "cloud file '" + rel + "' is not named clouds/<node id>.ncl");
        }
        node_ids.push_back({k, id});
      }
    }
  } else {
    for (const posegraph::Node& node : graph.nodes) {
      node_ids.push_back({0, node.id});
      graph_poses[node.id] = node.pose3;
    }
  }
  Summary s;
  VoxelMap map(o.voxel_m);
  std::unique_ptr<cloud::OctoMapBuilder> octo;
  if (o.octomap) {
    octo = std::make_unique<cloud::OctoMapBuilder>(o.octomap_resolution_m, o.octomap_max_range_m);
  }
  Progress progress =
      o.progress ? Progress("strata-cloudfuse", "nodes", node_ids.size()) : Progress::Silent();
  const int threads = o.threads > 0 ? o.threads : cli::DefaultThreads();
  // Keyframes go through in blocks, two stages at a time on one ParallelFor: the keyframes of
  // block b are read, placed and ray cast (each alone), while block b-1, complete, is fused into
  // the tree (one job) and into the voxel map (one job per shard), every one of them in
  // keyframe order. So every tree node and voxel sees its updates in the order of the
  // single-threaded loop, and the outputs are the same bytes for any thread count.
  const size_t block = 4 * static_cast<size_t>(threads);
  std::vector<Placed> current, previous;
  auto place = [&](size_t index, Placed* out) {
    const Source& source = sources[node_ids[index].source];
    const int64_t id = node_ids[index].id;
    const std::string rel = features::NodeCloudPath(id);
    const auto digest = source.cloud_digests.find(rel);
    if (digest == source.cloud_digests.end()) {
      throw ErrorInFile(source.manifest_path, "no cloud for graph node " + std::to_string(id) +
                                                  " (graph and extract folder disagree)");
    }
    const fs::path path = ResolveInside(source.dir, rel, source.manifest_path);
    std::vector<uint8_t> bytes = ReadFileBytes(path);
    if (Sha256Hex(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size())) !=
        digest->second) {
      throw ErrorInFile(path, "SHA-256 differs from the extract manifest");
    }
    features::NodeCloud c = features::DecodeNodeCloud(std::move(bytes), path);
    if (c.node_id != id) {
      throw ErrorInFile(
          path, "holds node " + std::to_string(c.node_id) + ", expected " + std::to_string(id));
    }
    Eigen::Isometry3d map_from_base;
    if (from_trajectory) {
      if (!PoseAt(source.trajectory, c.stamp, o.max_pose_gap_s, &map_from_base)) return;
    } else {
      map_from_base = graph_poses.at(id);
    }
    const Eigen::Isometry3f map_from_camera =
        (map_from_base * source.base_from_camera).cast<float>();
    out->placed = true;
    out->origin = map_from_camera.translation();
    out->points.reserve(c.points.size());
    for (const auto& p : c.points) out->points.push_back(map_from_camera * p);
    out->buckets = map.Bucket(out->points);
    out->colors = std::move(c.colors);
    if (octo) out->scan = octo->Cast(out->points, out->colors, out->origin);
  };
  const size_t tree_jobs = octo ? 1 : 0;
  for (size_t first = 0; first < node_ids.size() + block; first += block) {
    const size_t count = first < node_ids.size() ? std::min(block, node_ids.size() - first) : 0;
    current.clear();
    current.resize(count);
    const size_t fuse_jobs = previous.empty() ? 0 : tree_jobs + VoxelMap::kShards;
    ParallelFor(fuse_jobs + count, threads, [&](size_t job) {
      if (job >= fuse_jobs) {
        place(first + job - fuse_jobs, &current[job - fuse_jobs]);
      } else if (job < tree_jobs) {
        for (const Placed& p : previous) {
          if (p.placed) octo->ApplyColor(p.scan);
        }
      } else {
        const int shard = static_cast<int>(job - tree_jobs);
        for (const Placed& p : previous) {
          if (p.placed) map.InsertShard(shard, p.points, p.buckets, p.colors, p.origin);
        }
      }
    });
    for (const Placed& p : previous) {
      if (p.placed) {
        s.input_points += p.points.size();
        ++s.nodes;
      } else {
        ++s.unplaced;
      }
    }
    progress.Update(std::min(first, node_ids.size()));
    previous = std::move(current);
    current = std::vector<Placed>();
  }
  if (s.nodes == 0) {
    throw ErrorInFile(o.graph, "no keyframe of " + sources[0].manifest_path.string() +
                                   (sources.size() > 1 ? " (or of the other sessions)" : "") +
                                   " has a pose (" + std::to_string(s.unplaced) +
                                   " outside the trajectory by more than --max-pose-gap-s)");
  }
  progress.Finish();
  s.voxels = map.size();
  // The OctoMap is complete: written (its files are listed in the manifest after the cloud's)
  // while the other thread takes the voxels' centroids (the voxel map is freed) and builds the
  // k-d tree over them, both single-threaded work; then freed before the point steps, so the
  // memory past this point grows with the map only.
  EnsureWritableDirectory(o.out);
  std::vector<Eigen::Vector3f> kept, kept_views, normals;
  std::vector<std::array<uint8_t, 3>> kept_colors;
  {
    std::vector<Eigen::Vector3f> points, views;
    std::vector<std::array<uint8_t, 3>> colors;
    std::unique_ptr<PointNeighbours> tree;
    ParallelFor(2, threads, [&](size_t job) {
      if (job == 0) {
        if (!octo) return;
        octo->WriteBt(o.out / "octomap.bt");
        octo->WriteOt(o.out / "octomap.ot");
        s.octomap_leaves = octo->leaf_count();
      } else {
        map.TakeCentroids(&points, &views, &colors);
        tree = std::make_unique<PointNeighbours>(points);
      }
    });
    octo.reset();
    ReleaseFreedMemory();
    // Outlier removal and normals over the one k-d tree, then the labels.
    PointNeighbours& neighbours = *tree;
    const auto keep = neighbours.StatisticalInliers(o.outlier_k, o.outlier_std, threads);
    const size_t n_kept = static_cast<size_t>(std::count(keep.begin(), keep.end(), 1));
    kept.reserve(n_kept);
    kept_views.reserve(n_kept);
    kept_colors.reserve(n_kept);
    for (size_t i = 0; i < points.size(); ++i) {
      if (!keep[i]) continue;
      kept.push_back(points[i]);
      kept_views.push_back(views[i]);
      kept_colors.push_back(colors[i]);
    }
    points = {};
    views = {};
    colors = {};
    normals = neighbours.KeptNormals(keep, o.normal_k, kept_views, threads);
  }
  kept_views = {};
  const Eigen::Vector3f up = o.up.cast<float>();
  const float cos_limit = static_cast<float>(std::cos(o.ground_normal_deg * M_PI / 180.0));
  std::vector<float> heights;
  for (size_t i = 0; i < kept.size(); ++i) {
    if (std::isfinite(normals[i].x()) && normals[i].dot(up) >= cos_limit) {
      heights.push_back(kept[i].dot(up));
    }
  }
  double floor = o.floor_height_m;
  // The floor plane n·p + d = 0 (n on the side of `up`); a height floor is n = up, d = -floor.
  Eigen::Vector3f floor_n = up;
  if (!std::isfinite(floor) && o.floor_plane) {
    std::vector<Eigen::Vector3f> upward;
    for (size_t i = 0; i < kept.size(); ++i) {
      if (std::isfinite(normals[i].x()) && normals[i].dot(up) >= cos_limit) {
        upward.push_back(kept[i]);
      }
    }
    visual::PlaneOptions po;
    po.axis = o.up;
    po.max_angle_rad = o.ground_normal_deg * M_PI / 180.0;
    po.inlier_threshold_m = 0.5 * o.ground_band_m;
    po.iterations = 500;
    std::vector<uint8_t> used(upward.size(), 0);
    size_t first = 0;
    for (int round = 0; round < 3; ++round) {
      po.seed = 1 + round;
      const visual::Plane plane = visual::FitPlaneRansac(upward, po, used);
      if (!plane.found || plane.inliers.size() < std::max<size_t>(50, first / 5)) break;
      if (round == 0) first = plane.inliers.size();
      for (int i : plane.inliers) used[i] = 1;
      // Height along up of the plane above the map origin.
      const double h = -plane.offset / plane.normal.dot(o.up);
      if (!std::isfinite(floor) || h < floor) {
        floor = h;
        floor_n = plane.normal.cast<float>();
      }
    }
    if (std::isfinite(floor)) {
      s.floor_tilt_deg =
          std::acos(std::clamp(static_cast<double>(floor_n.cast<double>().dot(o.up)), -1.0, 1.0)) *
          180.0 / M_PI;
    }
  }
  if (!std::isfinite(floor)) {
    if (heights.empty()) {
      floor = -std::numeric_limits<double>::infinity();
    } else {
      const size_t k = heights.size() * 2 / 100;
      std::nth_element(heights.begin(), heights.begin() + k, heights.end());
      floor = heights[k];
    }
  }
  s.floor_height_m = std::isfinite(floor) ? floor : 0.0;
  // Signed height of a point above the floor (along the floor's normal).
  const float floor_d = static_cast<float>(-floor * floor_n.dot(up));
  auto above_floor = [&](const Eigen::Vector3f& p) { return floor_n.dot(p) + floor_d; };
  cloud::Cloud out;
  out.points.resize(kept.size());
  for (size_t i = 0; i < kept.size(); ++i) {
    cloud::Point& p = out.points[i];
    p.x = kept[i].x();
    p.y = kept[i].y();
    p.z = kept[i].z();
    p.r = kept_colors[i][0];
    p.g = kept_colors[i][1];
    p.b = kept_colors[i][2];
    if (!std::isfinite(normals[i].x())) {
      p.label = cloud::kLabelUnknown;
      ++s.unknown;
    } else if (normals[i].dot(floor_n) >= cos_limit && std::isfinite(floor) &&
               std::abs(above_floor(kept[i])) <= o.ground_band_m) {
      p.label = cloud::kLabelGround;
      ++s.ground;
    } else {
      p.label = cloud::kLabelObstacle;
      ++s.obstacle;
    }
  }
  out.width = static_cast<uint32_t>(out.points.size());
  s.points = out.points.size();
  kept = {};
  kept_colors = {};
  normals = {};
  heights = {};
  ReleaseFreedMemory();
  cloud::WritePcd(o.out / "cloud.pcd", out,
                  "strata-cloudfuse " + std::string(strata::kVersion) +
                      ": map frame, metres; label 0 unknown, 1 ground, 2 obstacle");
  Manifest m;
  m.format = kFormat;
  m.version = kVersion;
  m.tool = "strata-cloudfuse";
  m.tool_version = strata::kVersion;
  if (from_trajectory) {
    m.AddInput(o.out, o.graph, "trajectory");
  } else {
    m.AddInput(o.out, ManifestDir(o.graph) / "manifest.json", "graph");
  }
  m.AddInput(o.out, sources[0].manifest_path, "features");
  for (size_t k = 1; k < sources.size(); ++k) {
    const std::string session = "session_" + std::to_string(k) + "_";
    m.AddInput(o.out, sources[k].trajectory_path, session + "trajectory");
    m.AddInput(o.out, sources[k].manifest_path, session + "features");
  }
  m.AddFile(o.out, "cloud", "cloud.pcd");
  if (o.octomap) {
    m.AddFile(o.out, "octomap", "octomap.bt");
    m.AddFile(o.out, "octomap_color", "octomap.ot");
  }
  m.options = OptionTable().ToJson(o);
  m.options["poses"] = from_trajectory ? "trajectory" : "graph";
  if (from_trajectory) m.options.update(TrajectoryOptionTable().ToJson(o));
  m.units = {{"length", "m"}};
  m.frames = Json::object({{"cloud", "map"}});
  m.extra = {{"nodes", s.nodes},
             {"unplaced", s.unplaced},
             {"input_points", s.input_points},
             {"voxels", s.voxels},
             {"points", s.points},
             {"ground", s.ground},
             {"obstacle", s.obstacle},
             {"unknown", s.unknown},
             {"floor_height_m", s.floor_height_m},
             {"floor_tilt_deg", s.floor_tilt_deg},
             {"labels", {{"0", "unknown"}, {"1", "ground"}, {"2", "obstacle"}}}};
  WriteManifest(o.out, m);
  return s;
}

}  // namespace strata::cloudfuse
