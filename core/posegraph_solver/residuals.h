#pragma once
// The residuals of the pose-graph solver as Ceres cost functors, the maths above each (as Ceres'
// examples/slam do). Two objectives (costs.h), two dimensions:
//   SE(2): parameters per node (x, y, θ);
//   SE(3): parameters per node (tx, ty, tz, qx, qy, qz, qw) on ℝ³ × S³ (EigenQuaternionManifold).
// χ² residuals are U e with Uᵀ U = Ω (the upper Cholesky factor, costs.h: SqrtInformation), so
// ‖U e‖² = eᵀ Ω e; SE-Sync residuals are the weighted chordal differences whose squared norm is F.
#include <cmath>

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/posegraph_solver/costs.h"
#include "types/pose2.h"

namespace strata::posegraph_solver {

// a wrapped to [−π, π), for scalars and Jets.
template <typename T>
T WrapAngle(const T& a) {
  const T two_pi = T(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

// ---- SE(2) ----------------------------------------------------------------------------------

// g2o EdgeSE2 χ², one edge A → B with measurement Z = (t_z, θ_z):
//
//   e = ( R_zᵀ (R_aᵀ (t_b − t_a) − t_z),  wrap(θ_b − θ_a − θ_z) )   (the error of Z⁻¹ · A⁻¹ · B)
//   r = U e,  Uᵀ U = Ω                                            (‖r‖² = eᵀ Ω e)
//
// Analytic
// Jacobians (SE(2) graphs are solved in a few milliseconds, where autodiff's evaluation counts):
// with l = R_aᵀ(t_b − t_a) and e_xy = R_zᵀ(l − t_z), ∂e_xy/∂t_a = −R_zᵀR_aᵀ, ∂e_xy/∂t_b = R_zᵀR_aᵀ,
// ∂e_xy/∂θ_a = R_zᵀ(l_y, −l_x), ∂e_θ/∂θ_a = −1, ∂e_θ/∂θ_b = 1; r = U e, J = U ∂e. Checked against
// central differences (posegraph_solver_test).
class Se2Chi2Analytic : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  Se2Chi2Analytic() = default;
  Se2Chi2Analytic(const Pose2& z, const Eigen::Matrix3d& u) { Set(z, u); }
  void Set(const Pose2& z, const Eigen::Matrix3d& u) {
    z_ = z;
    u_ = u;
    cz_ = std::cos(z.yaw);
    sz_ = std::sin(z.yaw);
  }
  bool Evaluate(double const* const* p, double* r, double** jacobians) const override {
    const double* a = p[0];
    const double* b = p[1];
    const double ca = std::cos(a[2]), sa = std::sin(a[2]);
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double lx = ca * dx + sa * dy, ly = -sa * dx + ca * dy;
    const double ex = lx - z_.x, ey = ly - z_.y;
    const Eigen::Vector3d e(cz_ * ex + sz_ * ey, -sz_ * ex + cz_ * ey,
                            WrapAngle(b[2] - a[2] - z_.yaw));
    Eigen::Map<Eigen::Vector3d> residual(r);
    residual = u_ * e;
    if (jacobians == nullptr) return true;
    // R_zᵀR_aᵀ: rotation by −(θ_z + θ_a).
    const double c = cz_ * ca - sz_ * sa, s = sz_ * ca + cz_ * sa;
    Eigen::Matrix3d de_db;
    de_db << c, s, 0, -s, c, 0, 0, 0, 1;
    using RowMajor = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    if (jacobians[0] != nullptr) {
      Eigen::Matrix3d de_da = -de_db;
      de_da(0, 2) = cz_ * ly - sz_ * lx;
      de_da(1, 2) = -sz_ * ly - cz_ * lx;
      Eigen::Map<RowMajor> j_a(jacobians[0]);
      j_a = u_ * de_da;
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<RowMajor> j_b(jacobians[1]);
      j_b = u_ * de_db;
    }
    return true;
  }

 private:
  Pose2 z_;
  Eigen::Matrix3d u_ = Eigen::Matrix3d::Identity();
  double cz_ = 1.0, sz_ = 0.0;
};

// SE-Sync's F, one edge A → B with measurement (t̃, R̃ = R(θ̃)) and weights κ, τ (costs.h):
//
//   r = ( √(2κ) (R_b − R_a R̃) e₁,  √τ (t_b − t_a − R_a t̃) )   (4 residuals)
//   ‖r‖² = κ ‖R_b − R_a R̃‖²_F + τ ‖t_b − t_a − R_a t̃‖²
//
// (both columns of a difference of 2D rotations have the same norm, so the first, doubled, is
// the Frobenius norm.)
struct Se2SeSync {
  Se2SeSync(const Pose2& z, const IsotropicWeights& w)
      : z_(z), sk_(std::sqrt(2.0 * w.kappa)), st_(std::sqrt(w.tau)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T az = a[2] + T(z_.yaw);
    r[0] = T(sk_) * (ceres::cos(b[2]) - ceres::cos(az));
    r[1] = T(sk_) * (ceres::sin(b[2]) - ceres::sin(az));
    const T ca = ceres::cos(a[2]), sa = ceres::sin(a[2]);
    r[2] = T(st_) * (b[0] - a[0] - (ca * T(z_.x) - sa * T(z_.y)));
    r[3] = T(st_) * (b[1] - a[1] - (sa * T(z_.x) + ca * T(z_.y)));
    return true;
  }
  Pose2 z_;
  double sk_, st_;
};

// ---- SE(3) ----------------------------------------------------------------------------------

// g2o EdgeSE3 χ², one edge A → B with measurement Z = (t_z, q_z), quaternions q_a, q_b:
//
//   q_d = q_z⁻¹ q_a⁻¹ q_b,  t_d = q_z⁻¹ (q_a⁻¹ (t_b − t_a) − t_z)   (Z⁻¹ · A⁻¹ · B)
//   e = ( t_d, ±vec(q_d) ),  the sign making the scalar part w ≥ 0
//   r = U e,  Uᵀ U = Ω
struct Se3Chi2 {
  Se3Chi2(const Eigen::Isometry3d& z, const Eigen::Matrix<double, 6, 6>& u)
      : qz_inv_(Eigen::Quaterniond(z.linear()).conjugate()), tz_(z.translation()), u_(u) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    using Q = Eigen::Quaternion<T>;
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V> ta(a), tb(b);
    const Eigen::Map<const Q> qa(a + 3), qb(b + 3);
    const Q qa_inv = qa.conjugate();
    const Q qzi = qz_inv_.cast<T>();
    Q qd = qzi * (qa_inv * qb);
    const V td = qzi * (qa_inv * (tb - ta) - tz_.cast<T>());
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = td;
    if (qd.w() < T(0)) {
      e.template tail<3>() = -qd.vec();
    } else {
      e.template tail<3>() = qd.vec();
    }
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(r);
    out = u_.cast<T>() * e;
    return true;
  }
  Eigen::Quaterniond qz_inv_;
  Eigen::Vector3d tz_;
  Eigen::Matrix<double, 6, 6> u_;
};

// SE-Sync's F, one edge A → B with measurement (t̃, R̃) and weights κ, τ (costs.h):
//
//   r = ( √κ vec(R_b − R_a R̃),  √τ (t_b − t_a − R_a t̃) )   (9 + 3 residuals, column-major)
//   ‖r‖² = κ ‖R_b − R_a R̃‖²_F + τ ‖t_b − t_a − R_a t̃‖²
struct Se3SeSync {
  Se3SeSync(const Eigen::Isometry3d& z, const IsotropicWeights& w)
      : rz_(z.linear()), tz_(z.translation()), sk_(std::sqrt(w.kappa)), st_(std::sqrt(w.tau)) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    using Q = Eigen::Quaternion<T>;
    using V = Eigen::Matrix<T, 3, 1>;
    using M = Eigen::Matrix<T, 3, 3>;
    const Eigen::Map<const V> ta(a), tb(b);
    const Eigen::Map<const Q> qa(a + 3), qb(b + 3);
    const M ra = qa.toRotationMatrix();
    const M rb = qb.toRotationMatrix();
    const M dr = rb - ra * rz_.cast<T>();
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) r[3 * c + k] = T(sk_) * dr(k, c);
    }
    const V dt = tb - ta - ra * tz_.cast<T>();
    for (int k = 0; k < 3; ++k) r[9 + k] = T(st_) * dt(k);
    return true;
  }
  Eigen::Matrix3d rz_;
  Eigen::Vector3d tz_;
  double sk_, st_;
};

}  // namespace strata::posegraph_solver
