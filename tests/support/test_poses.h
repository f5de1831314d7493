#pragma once
// Test helper for the visual tests: a rigid pose from Z-Y-X Euler angles (rad) and a translation.
#include <Eigen/Geometry>

namespace strata::visual::test {

inline Eigen::Isometry3d MakePose(double rx, double ry, double rz, double tx, double ty,
                                  double tz) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() << tx, ty, tz;
  return t;
}

}  // namespace strata::visual::test
