#pragma once
// strata-cloudfuse POSES EXTRACT_DIR --out DIR: the 3D map. Each node's coloured cloud
// (formats/features, camera frame) is moved by its optimised pose (map_from_base ·
// base_from_camera) and fused into a voxel map (centroid and mean colour per voxel) and into an
// OctoMap by ray casting from the camera. Node clouds are read one at a time, so memory grows
// with the map, not with the number of frames. Then: statistical outlier removal (PCL), normals
// (PCL, oriented towards the sensors), and a label per point — ground when its normal is within
// ground_normal_deg of `up` and its height is within ground_band_m of the floor, else obstacle.
//
// POSES is either an SE(3) pose graph folder whose node ids are the extract's keyframes (the
// RGB-D pipeline), or a TUM trajectory of the base (map_from_base, e.g. the laser pipeline's
// dense trajectory, z up): each keyframe is then placed at the trajectory's pose interpolated at
// its stamp (linear in position, slerp in rotation); keyframes farther than max_pose_gap_s from
// the trajectory's poses are left out and counted (never silently).
//
// Several sessions (strata-cloudfuse TRAJ_0 EXTRACT_0 TRAJ_1 EXTRACT_1 ...): each session's
// keyframes are placed on its own trajectory (all in one map frame, e.g. strata-rasterize's over
// a joint graph) and fused into one cloud and one OctoMap, session after session.
//
// Output: cloud.pcd (formats/cloud: binary_compressed x y z rgba label, map frame),
// octomap.bt (occupancy), octomap.ot (colour), manifest.json ("strata.cloudmap" v1).
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/options.h"
#include "formats/trajectory/tum.h"

namespace strata::cloudfuse {

inline constexpr const char* kFormat = "strata.cloudmap";
inline constexpr int kVersion = 1;

struct Options {
  // Optimised pose graph folder (SE(3), map_from_base), or a TUM trajectory file (*.tum,
  // map_from_base) along which the keyframes are placed by their stamps.
  std::filesystem::path graph;
  std::filesystem::path features;                 // extract folder with the node clouds
  std::filesystem::path out;                      // folder to write; its manifest is written last
  double voxel_m = 0.02;                          // voxel edge of the fused cloud, metres
  double octomap_resolution_m = 0.05;             // OctoMap leaf size, metres
  double octomap_max_range_m = 4.0;               // rays longer than this are cut (free space only)
  bool octomap = true;                            // build and write octomap.bt / octomap.ot
  int outlier_k = 20;                             // statistical outlier removal: neighbours
  double outlier_std = 2.0;                       // ... and the standard-deviation multiplier
  int normal_k = 15;                              // neighbours for the normals
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  // map "up" (base frames: z up)
  double ground_normal_deg = 20.0;                // ground: normal within this of `up`
  double ground_band_m = 0.05;                    // ... and height within this of the floor
  // Floor height along `up`; NaN: estimated as the 2nd percentile of the heights of points
  // whose normal is near `up`.
  double floor_height_m = std::numeric_limits<double>::quiet_NaN();
  // Floor as a plane instead of a height (when floor_height_m is NaN): RANSAC (core/visual) over
  // the points whose normal is near `up`, planes within ground_normal_deg of it; of those with
  // at least a fifth of the first one's inliers, the lowest. Ground is then near that plane and
  // its normal near the plane's. For RGB-D-only maps, whose z comes from one keyframe's floor
  // and whose fused floor tilts with the trajectory's pitch and roll drift (the cabinet: 1.1°,
  // 11 cm over 6 m, more than ground_band_m).
  bool floor_plane = false;
  // Trajectory input: a keyframe is placed only when the trajectory has poses at most this far
  // (seconds) before and after its stamp (or, at an end, one pose this close).
  double max_pose_gap_s = 0.25;
  int threads = 0;       // worker threads (0 = all cores); the outputs never depend on it
  bool progress = true;  // progress lines on stderr
  // Sessions 1, 2, ...: (TUM trajectory, map_from_base in session 0's map frame; extract
  // folder). Needs `graph` to be a trajectory too.
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> sessions;
};

// The flags and the manifest's "options" (stages/cloudfuse/options.cc): OptionTable()'s always,
// TrajectoryOptionTable()'s when the poses are a trajectory.
const cli::OptionTable<Options>& OptionTable();
const cli::OptionTable<Options>& TrajectoryOptionTable();

struct Summary {
  size_t nodes = 0;
  size_t unplaced = 0;      // trajectory input: keyframes without a pose (left out)
  size_t input_points = 0;  // node cloud points read
  size_t voxels = 0;        // fused voxels before outlier removal
  size_t points = 0;        // written to cloud.pcd
  size_t ground = 0;
  size_t obstacle = 0;
  size_t unknown = 0;         // no normal
  double floor_height_m = 0;  // the floor's height along `up` at the map origin
  double floor_tilt_deg = 0;  // floor_plane: its normal's angle to `up`
  size_t octomap_leaves = 0;
};

// Incremental voxel map: centroid, mean colour and mean viewpoint per voxel. The cells are
// kept in kShards hash maps by key, so that a batch of points can be inserted shard by shard
// in parallel; each cell still sums its points in the order they are inserted.
class VoxelMap {
 public:
  static constexpr int kShards = 16;
  explicit VoxelMap(double voxel_m) : voxel_m_(voxel_m) {}
  void Insert(const Eigen::Vector3f& p, const std::array<uint8_t, 3>& rgb,
              const Eigen::Vector3f& viewpoint);
  // The voxel key of each point, and the points grouped by shard (point order within each).
  // Throws for a point outside the key range. Touches no cell: safe on any thread.
  struct Buckets {
    std::vector<uint64_t> keys;
    std::vector<uint32_t> order;                // point indices, shard by shard
    std::array<uint32_t, kShards + 1> start{};  // shard k: order[start[k] .. start[k+1])
  };
  Buckets Bucket(const std::vector<Eigen::Vector3f>& points) const;
  // Inserts those of `points` (bucketed by Bucket) that fall in `shard`, in their order.
  // Calls for different shards may run at the same time.
  void InsertShard(int shard, const std::vector<Eigen::Vector3f>& points, const Buckets& buckets,
                   const std::vector<std::array<uint8_t, 3>>& colors,
                   const Eigen::Vector3f& viewpoint);
  size_t size() const;
  struct Cell {
    double x = 0, y = 0, z = 0;
    uint32_t r = 0, g = 0, b = 0, n = 0;
    float vx = 0, vy = 0, vz = 0;
  };
  // Cells in increasing key order (deterministic output).
  std::vector<std::pair<uint64_t, Cell>> Sorted() const;
  // The voxels' centroids, mean viewpoints and mean colours (rounded) in increasing key order;
  // the map is emptied and its memory given back (no copy of the cells is made).
  void TakeCentroids(std::vector<Eigen::Vector3f>* points, std::vector<Eigen::Vector3f>* viewpoints,
                     std::vector<std::array<uint8_t, 3>>* colors);

 private:
  static void Accumulate(Cell& c, const Eigen::Vector3f& p, const std::array<uint8_t, 3>& rgb,
                         const Eigen::Vector3f& viewpoint);
  // One shard's cells: open addressing (linear probing) over the keys, the cells in blocks in
  // the order they were made (no cell moves). A node-based std::unordered_map cost an
  // allocation per voxel and a cache miss per lookup (4-5 % of the stage's CPU on the ward).
  class Shard {
   public:
    Cell& operator[](uint64_t key);
    size_t size() const { return size_; }
    // f(key, cell) for every cell, in no particular order.
    template <typename F>
    void ForEach(F&& f) const {
      for (size_t i = 0; i < slot_keys_.size(); ++i) {
        if (slot_keys_[i] != kEmpty) f(slot_keys_[i], cell(slot_cells_[i]));
      }
    }
    void Release();  // empties the shard and gives its memory back

   private:
    static constexpr uint64_t kEmpty = ~uint64_t{0};  // keys use 63 bits
    static constexpr int kBlockBits = 12;
    static size_t Slot(uint64_t key, size_t mask) {
      return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
    }
    const Cell& cell(uint32_t i) const {
      return blocks_[i >> kBlockBits][i & ((1u << kBlockBits) - 1)];
    }
    void Grow();
    std::vector<uint64_t> slot_keys_;  // a power of two of slots, at most 3/4 full
    std::vector<uint32_t> slot_cells_;
    std::vector<std::unique_ptr<Cell[]>> blocks_;
    size_t size_ = 0;
  };
  double voxel_m_;
  std::array<Shard, kShards> shards_;
};

// map_from_base at `stamp` from a trajectory sorted by stamp: linear in position, slerp in
// rotation between the poses around it. False when the neighbours are more than `max_gap_s`
// from the stamp (off either end: the end pose if within max_gap_s).
bool PoseAt(const trajectory::Trajectory& trajectory, double stamp, double max_gap_s,
            Eigen::Isometry3d* pose);

Summary Run(const Options& options);

}  // namespace strata::cloudfuse
