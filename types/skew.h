#pragma once
// The cross-product matrix: Skew(v) * w == v.cross(w). Used by the SE(3) Jacobians and adjoints
// of the visual front end, its loop closure and the visual-to-laser merge.
#include <Eigen/Core>

namespace strata {

// Of the vector's scalar type (the visual ICP's per-point terms are in float).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> Skew(const Eigen::MatrixBase<Derived>& v) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  Eigen::Matrix<typename Derived::Scalar, 3, 3> m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace strata
