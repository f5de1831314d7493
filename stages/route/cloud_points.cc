#include "stages/route/cloud_points.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <string>

#include "common/error.h"

namespace strata::route {

namespace {

const pcl::PCLPointField* Field(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

}  // namespace

std::vector<Eigen::Vector3f> ReadObstaclePoints(const std::filesystem::path& pcd,
                                                uint32_t obstacle_label) {
  pcl::PCLPointCloud2 cloud;
  pcl::PCDReader reader;
  if (reader.read(pcd.string(), cloud) < 0) {
    throw ErrorInFile(pcd, "cannot read the point cloud (expected PCD with x y z label)");
  }
  const pcl::PCLPointField* fx = Field(cloud, "x");
  const pcl::PCLPointField* fy = Field(cloud, "y");
  const pcl::PCLPointField* fz = Field(cloud, "z");
  const pcl::PCLPointField* fl = Field(cloud, "label");
  for (const auto* f : {fx, fy, fz}) {
    if (f == nullptr || f->datatype != pcl::PCLPointField::FLOAT32) {
      throw ErrorInFile(pcd, "expected FLOAT32 fields x, y and z");
    }
  }
  if (fl == nullptr) throw ErrorInFile(pcd, "no 'label' field (formats/cloud labels)");
  const uint8_t t = fl->datatype;
  if (t != pcl::PCLPointField::UINT8 && t != pcl::PCLPointField::UINT16 &&
      t != pcl::PCLPointField::UINT32 && t != pcl::PCLPointField::INT32) {
    throw ErrorInFile(pcd, "the 'label' field must be an unsigned integer (or int32)");
  }
  std::vector<Eigen::Vector3f> points;
  const size_t n = static_cast<size_t>(cloud.width) * cloud.height;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = cloud.data.data() + i * cloud.point_step;
    uint32_t label = 0;
    if (t == pcl::PCLPointField::UINT8) {
      label = p[fl->offset];
    } else if (t == pcl::PCLPointField::UINT16) {
      uint16_t v;
      std::memcpy(&v, p + fl->offset, 2);
      label = v;
    } else {
      std::memcpy(&label, p + fl->offset, 4);
    }
    if (label != obstacle_label) continue;
    float x, y, z;
    std::memcpy(&x, p + fx->offset, 4);
    std::memcpy(&y, p + fy->offset, 4);
    std::memcpy(&z, p + fz->offset, 4);
    if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) points.emplace_back(x, y, z);
  }
  return points;
}

}  // namespace strata::route
