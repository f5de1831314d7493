#pragma once
// The cross-product matrix: Skew(v) * w == v.cross(w). Used by the SE(3) Jacobians and adjoints
// of the visual front end, its loop closure and the visual-to-laser merge.
#include <Eigen/Core>

namespace strata {

inline Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace strata
