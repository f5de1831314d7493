// OctoMap trees: the only translation unit of this library that includes OctoMap.
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/cloud/cloud.h"

namespace strata::cloud {
namespace fs = std::filesystem;

namespace {

// An OcTree holding a copy of a ColorOcTree's nodes and log-odds (not its colours).
class OccupancyCopy : public octomap::OcTree {
 public:
  explicit OccupancyCopy(const octomap::ColorOcTree& source) : OcTree(source.getResolution()) {
    if (source.getRoot() == nullptr) return;
    root = new octomap::OcTreeNode();
    ++tree_size;
    Copy(source, source.getRoot(), root);
  }

 private:
  void Copy(const octomap::ColorOcTree& source, const octomap::ColorOcTreeNode* from,
            octomap::OcTreeNode* to) {
    to->setLogOdds(from->getLogOdds());
    if (!source.nodeHasChildren(from)) return;
    for (unsigned i = 0; i < 8; ++i) {
      if (source.nodeChildExists(from, i)) {
        Copy(source, source.getNodeChild(from, i), createNodeChild(to, i));
      }
    }
  }
};

}  // namespace

// One tree: the ColorOcTree takes every occupancy update, and octomap.bt is written from an
// occupancy copy of it. The two trees' updates are the same (OccupancyOcTreeBase's), so every
// finest voxel has the same log-odds in both; only their pruning differs (a ColorOcTree node
// is collapsed only when its children's colours agree too), and the .bt is the maximum
// likelihood tree pruned, whose shape depends on the finest voxels alone: the same bytes as an
// OcTree fed the same updates, for half the tree work.
struct OctoMapBuilder::Trees {
  explicit Trees(double resolution) : color(resolution) {}
  octomap::ColorOcTree color;
  std::unique_ptr<OccupancyCopy> occupancy;  // made on first use, after the last update

  // The copy, pruned as an OcTree prunes itself on every update.
  octomap::OcTree& Occupancy() {
    if (!occupancy) {
      occupancy = std::make_unique<OccupancyCopy>(color);
      occupancy->updateInnerOccupancy();
      occupancy->prune();
    }
    return *occupancy;
  }
};

OctoMapBuilder::OctoMapBuilder(double resolution_m, double max_range_m)
    : trees_(std::make_unique<Trees>(resolution_m)), max_range_m_(max_range_m) {
  if (!(resolution_m > 0)) throw UsageError("octomap resolution must be positive");
}

OctoMapBuilder::~OctoMapBuilder() = default;

namespace {

uint64_t Pack(const octomap::OcTreeKey& k) {
  return uint64_t{k[0]} | uint64_t{k[1]} << 16 | uint64_t{k[2]} << 32;
}

octomap::OcTreeKey Unpack(uint64_t p) {
  return octomap::OcTreeKey(static_cast<uint16_t>(p), static_cast<uint16_t>(p >> 16),
                            static_cast<uint16_t>(p >> 32));
}

// A set of packed keys by open addressing, kept by each thread from scan to scan: a scan's ray
// cells without a heap node per key (octomap::KeySet's inserts and frees were a sixth of the
// stage's time).
class FlatKeySet {
 public:
  void Clear() {
    if (used_ > 0) std::fill(slots_.begin(), slots_.end(), kEmpty);
    used_ = 0;
  }
  bool Insert(uint64_t key) {
    if (2 * (used_ + 1) > slots_.size()) Grow();
    const size_t mask = slots_.size() - 1;
    for (size_t i = Hash(key) & mask;; i = (i + 1) & mask) {
      if (slots_[i] == key) return false;
      if (slots_[i] == kEmpty) {
        slots_[i] = key;
        ++used_;
        return true;
      }
    }
  }
  bool Contains(uint64_t key) const {
    if (slots_.empty()) return false;
    const size_t mask = slots_.size() - 1;
    for (size_t i = Hash(key) & mask;; i = (i + 1) & mask) {
      if (slots_[i] == key) return true;
      if (slots_[i] == kEmpty) return false;
    }
  }
  // The keys in increasing order.
  std::vector<uint64_t> Sorted() const {
    std::vector<uint64_t> out;
    out.reserve(used_);
    for (uint64_t k : slots_) {
      if (k != kEmpty) out.push_back(k);
    }
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};  // packed keys use 48 bits
  static size_t Hash(uint64_t k) { return static_cast<size_t>((k * 0x9E3779B97F4A7C15ull) >> 17); }
  void Grow() {
    std::vector<uint64_t> old = std::move(slots_);
    slots_.assign(std::max<size_t>(1 << 12, 2 * old.size()), kEmpty);
    used_ = 0;
    for (uint64_t k : old) {
      if (k != kEmpty) Insert(k);
    }
  }
  std::vector<uint64_t> slots_;
  size_t used_ = 0;
};

}  // namespace

// A scan's cells, each once (packed keys, increasing: neighbouring cells one after another).
// Within a scan every cell is updated once, so the order of its updates changes no leaf's
// log-odds, and the tree's shape (OctoMap prunes every node it can on each update's path)
// depends only on the leaves: the occupancy (octomap.bt) is insertPointCloud's, byte for byte.
// The colours are not quite: a ColorOcTree prunes on occupancy alone and keeps the children's
// mean colour, so a node pruned and expanded again within a scan depends on the order of the
// updates, which for insertPointCloud is its hash set's and here the keys' (a few colour bytes
// of octomap.ot differ).
struct OctoMapScan::Cells {
  std::vector<uint64_t> free, occupied;
  std::vector<octomap::OcTreeKey> point_keys;  // the points in the tree, for their colours
  std::vector<std::array<uint8_t, 3>> colors;  // of point_keys
};

OctoMapScan::OctoMapScan() : cells_(std::make_unique<Cells>()) {}
OctoMapScan::~OctoMapScan() = default;
OctoMapScan::OctoMapScan(OctoMapScan&&) noexcept = default;
OctoMapScan& OctoMapScan::operator=(OctoMapScan&&) noexcept = default;
size_t OctoMapScan::free_cells() const { return cells_->free.size(); }
size_t OctoMapScan::occupied_cells() const { return cells_->occupied.size(); }

void OctoMapBuilder::InsertScan(const std::vector<Eigen::Vector3f>& points,
                                const std::vector<std::array<uint8_t, 3>>& colors,
                                const Eigen::Vector3f& origin) {
  ApplyColor(Cast(points, colors, origin));
}

// OccupancyOcTreeBase::computeDiscreteUpdate and computeUpdate (octomap 1.9, no bounding box):
// the same cells, free and occupied, into sets of our own, with a KeyRay of our own instead of
// the tree's single member one, which is what lets scans be cast in parallel.
OctoMapScan OctoMapBuilder::Cast(const std::vector<Eigen::Vector3f>& points,
                                 const std::vector<std::array<uint8_t, 3>>& colors,
                                 const Eigen::Vector3f& origin_f) const {
  const octomap::ColorOcTree& tree = trees_->color;
  OctoMapScan scan;
  OctoMapScan::Cells& c = *scan.cells_;
  thread_local FlatKeySet endpoints, free, occupied;
  endpoints.Clear();
  free.Clear();
  occupied.Clear();
  octomap::Pointcloud discrete;
  discrete.reserve(points.size());
  for (const auto& p : points) {
    const octomap::OcTreeKey k = tree.coordToKey(octomap::point3d(p.x(), p.y(), p.z()));
    if (endpoints.Insert(Pack(k))) discrete.push_back(tree.keyToCoord(k));
  }
  const octomap::point3d origin(origin_f.x(), origin_f.y(), origin_f.z());
  const double maxrange = max_range_m_;
  thread_local octomap::KeyRay ray;  // 100 000 keys: allocated once per thread, not per scan
  auto add_ray = [&] {
    for (const octomap::OcTreeKey& k : ray) free.Insert(Pack(k));
  };
  for (size_t i = 0; i < discrete.size(); ++i) {
    const octomap::point3d& p = discrete[i];
    if (maxrange < 0.0 || (p - origin).norm() <= maxrange) {
      if (tree.computeRayKeys(origin, p, ray)) add_ray();
      octomap::OcTreeKey key;
      if (tree.coordToKeyChecked(p, key)) occupied.Insert(Pack(key));
    } else {
      const octomap::point3d direction = (p - origin).normalized();
      const octomap::point3d end = origin + direction * static_cast<float>(maxrange);
      if (tree.computeRayKeys(origin, end, ray)) add_ray();
    }
  }
  c.occupied = occupied.Sorted();
  c.free = free.Sorted();
  c.free.erase(std::remove_if(c.free.begin(), c.free.end(),
                              [&](uint64_t k) { return occupied.Contains(k); }),
               c.free.end());
  if (colors.size() == points.size()) {
    c.point_keys.reserve(points.size());
    c.colors.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      octomap::OcTreeKey key;
      if (!tree.coordToKeyChecked(octomap::point3d(points[i].x(), points[i].y(), points[i].z()),
                                  key)) {
        continue;
      }
      c.point_keys.push_back(key);
      c.colors.push_back(colors[i]);
    }
  }
  return scan;
}

void OctoMapBuilder::ApplyColor(const OctoMapScan& scan) {
  trees_->occupancy.reset();  // a copy made before this update is out of date
  octomap::ColorOcTree& tree = trees_->color;
  const OctoMapScan::Cells& c = *scan.cells_;
  for (uint64_t key : c.free) tree.updateNode(Unpack(key), false, false);
  for (uint64_t key : c.occupied) tree.updateNode(Unpack(key), true, false);
  for (size_t i = 0; i < c.point_keys.size(); ++i) {
    tree.averageNodeColor(c.point_keys[i], c.colors[i][0], c.colors[i][1], c.colors[i][2]);
  }
}

void OctoMapBuilder::WriteBt(const fs::path& path) {
  octomap::OcTree& tree = trees_->Occupancy();
  tree.toMaxLikelihood();
  tree.prune();
  WriteFileAtomic(path, [&](std::ostream& out) {
    if (!tree.writeBinaryConst(out)) throw ErrorInFile(path, "OctoMap write failed");
  });
}

void OctoMapBuilder::WriteOt(const fs::path& path) {
  trees_->color.updateInnerOccupancy();
  WriteFileAtomic(path, [&](std::ostream& out) {
    if (!trees_->color.write(out)) throw ErrorInFile(path, "OctoMap write failed");
  });
}

size_t OctoMapBuilder::leaf_count() const { return trees_->Occupancy().getNumLeafNodes(); }

size_t OctoMapBuilder::occupied_leaf_count() const {
  const octomap::OcTree& tree = trees_->Occupancy();
  size_t n = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (tree.isNodeOccupied(*it)) ++n;
  }
  return n;
}

std::vector<Eigen::Vector3d> ReadBtOccupied(const fs::path& path, double* resolution) {
  const std::string bytes = ReadFileText(path);
  std::istringstream in(bytes);
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(in)) throw ErrorInFile(path, "not a readable OctoMap .bt file");
  if (resolution) *resolution = tree.getResolution();
  std::vector<Eigen::Vector3d> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (tree.isNodeOccupied(*it)) out.emplace_back(it.getX(), it.getY(), it.getZ());
  }
  return out;
}

}  // namespace strata::cloud
