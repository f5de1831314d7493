// OctoMap trees: the only translation unit of this library that includes OctoMap.
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/cloud/cloud.h"

namespace strata::cloud {
namespace fs = std::filesystem;

struct OctoMapBuilder::Trees {
  explicit Trees(double resolution) : occupancy(resolution), color(resolution) {}
  octomap::OcTree occupancy;
  octomap::ColorOcTree color;
};

OctoMapBuilder::OctoMapBuilder(double resolution_m, double max_range_m)
    : trees_(std::make_unique<Trees>(resolution_m)), max_range_m_(max_range_m) {
  if (!(resolution_m > 0)) throw UsageError("octomap resolution must be positive");
}

OctoMapBuilder::~OctoMapBuilder() = default;

struct OctoMapScan::Cells {
  octomap::KeySet free, occupied;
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
  const OctoMapScan scan = Cast(points, colors, origin);
  ApplyOccupancy(scan);
  ApplyColor(scan);
}

// OccupancyOcTreeBase::computeDiscreteUpdate and computeUpdate (octomap 1.9, no bounding box),
// step for step and into KeySets filled in the same order, so the sets iterate in the order
// insertPointCloud's do; only with a KeyRay of our own instead of the tree's single member one,
// which is what lets scans be cast in parallel.
OctoMapScan OctoMapBuilder::Cast(const std::vector<Eigen::Vector3f>& points,
                                 const std::vector<std::array<uint8_t, 3>>& colors,
                                 const Eigen::Vector3f& origin_f) const {
  const octomap::OcTree& tree = trees_->occupancy;
  OctoMapScan scan;
  OctoMapScan::Cells& c = *scan.cells_;
  octomap::Pointcloud discrete;
  discrete.reserve(points.size());
  {
    octomap::KeySet endpoints;
    for (const auto& p : points) {
      const octomap::OcTreeKey k = tree.coordToKey(octomap::point3d(p.x(), p.y(), p.z()));
      if (endpoints.insert(k).second) discrete.push_back(tree.keyToCoord(k));
    }
  }
  const octomap::point3d origin(origin_f.x(), origin_f.y(), origin_f.z());
  const double maxrange = max_range_m_;
  thread_local octomap::KeyRay ray;  // 100 000 keys: allocated once per thread, not per scan
  for (size_t i = 0; i < discrete.size(); ++i) {
    const octomap::point3d& p = discrete[i];
    if (maxrange < 0.0 || (p - origin).norm() <= maxrange) {
      if (tree.computeRayKeys(origin, p, ray)) c.free.insert(ray.begin(), ray.end());
      octomap::OcTreeKey key;
      if (tree.coordToKeyChecked(p, key)) c.occupied.insert(key);
    } else {
      const octomap::point3d direction = (p - origin).normalized();
      const octomap::point3d end = origin + direction * static_cast<float>(maxrange);
      if (tree.computeRayKeys(origin, end, ray)) c.free.insert(ray.begin(), ray.end());
    }
  }
  for (auto it = c.free.begin(), end = c.free.end(); it != end;) {
    if (c.occupied.find(*it) != c.occupied.end()) {
      it = c.free.erase(it);
    } else {
      ++it;
    }
  }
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

void OctoMapBuilder::ApplyOccupancy(const OctoMapScan& scan) {
  octomap::OcTree& tree = trees_->occupancy;
  for (const auto& key : scan.cells_->free) tree.updateNode(key, false, false);
  for (const auto& key : scan.cells_->occupied) tree.updateNode(key, true, false);
}

void OctoMapBuilder::ApplyColor(const OctoMapScan& scan) {
  octomap::ColorOcTree& tree = trees_->color;
  const OctoMapScan::Cells& c = *scan.cells_;
  for (const auto& key : c.free) tree.updateNode(key, false, false);
  for (const auto& key : c.occupied) tree.updateNode(key, true, false);
  for (size_t i = 0; i < c.point_keys.size(); ++i) {
    tree.averageNodeColor(c.point_keys[i], c.colors[i][0], c.colors[i][1], c.colors[i][2]);
  }
}

void OctoMapBuilder::WriteBt(const fs::path& path) {
  trees_->occupancy.updateInnerOccupancy();
  trees_->occupancy.toMaxLikelihood();
  trees_->occupancy.prune();
  WriteFileAtomic(path, [&](std::ostream& out) {
    if (!trees_->occupancy.writeBinaryConst(out)) throw ErrorInFile(path, "OctoMap write failed");
  });
}

void OctoMapBuilder::WriteOt(const fs::path& path) {
  trees_->color.updateInnerOccupancy();
  WriteFileAtomic(path, [&](std::ostream& out) {
    if (!trees_->color.write(out)) throw ErrorInFile(path, "OctoMap write failed");
  });
}

size_t OctoMapBuilder::leaf_count() const { return trees_->occupancy.getNumLeafNodes(); }

size_t OctoMapBuilder::occupied_leaf_count() const {
  size_t n = 0;
  for (auto it = trees_->occupancy.begin_leafs(), end = trees_->occupancy.end_leafs(); it != end;
       ++it) {
    if (trees_->occupancy.isNodeOccupied(*it)) ++n;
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
