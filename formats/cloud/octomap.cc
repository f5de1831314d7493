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

void OctoMapBuilder::InsertScan(const std::vector<Eigen::Vector3f>& points,
                                const std::vector<std::array<uint8_t, 3>>& colors,
                                const Eigen::Vector3f& origin) {
  octomap::Pointcloud scan;
  scan.reserve(points.size());
  for (const auto& p : points) scan.push_back(p.x(), p.y(), p.z());
  const octomap::point3d o(origin.x(), origin.y(), origin.z());
  trees_->occupancy.insertPointCloud(scan, o, max_range_m_, false, true);
  trees_->color.insertPointCloud(scan, o, max_range_m_, false, true);
  if (colors.size() == points.size()) {
    for (size_t i = 0; i < points.size(); ++i) {
      trees_->color.averageNodeColor(points[i].x(), points[i].y(), points[i].z(), colors[i][0],
                                     colors[i][1], colors[i][2]);
    }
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
