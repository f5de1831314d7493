#pragma once
// SE-Sync's local solver: a Riemannian trust region (Absil, Baker, Gallivan 2007) on the
// rank-restricted problem  min tr(Xᵀ Q X)  over X ∈ (St(d, r))ⁿ (block i: d×r, orthonormal
// rows; at r = d the rotations), the inner Newton system solved by Steihaug-Toint truncated
// conjugate gradients preconditioned by the exact (Q + λI)⁻¹ (one sparse Cholesky of the
// augmented matrix K(−λI), sesync_problem.h; λ = λ_max bound / 1e6, SE-Sync's regularised
// Cholesky preconditioner).
//
// On the product of Stiefel manifolds with the Euclidean metric, with Λ(X) = SymBlockDiag(X (QX)ᵀ):
//   grad F(X)    = 2 (QX − Λ X)
//   Hess F(X)[Ξ] = 2 Proj_X(QΞ − Λ Ξ),  Proj_X(Z)_i = Z_i − Sym(X_i Z_iᵀ) X_i
//   retraction: the rows of X_i + Ξ_i orthonormalised (Gram-Schmidt: the Q factor of a QR)
// Gauss-Newton on F (Ceres) ignores the −ΛΞ term, which is why it converges only linearly on
// these graphs; the exact Hessian gives the trust region superlinear convergence.
#include <Eigen/Core>

#include "core/posegraph_solver/sesync_problem.h"

namespace strata::posegraph_solver {

// The preconditioner (Q + λI)⁻¹, factorised once per problem and used at every rank.
class Preconditioner {
 public:
  explicit Preconditioner(const SeSyncProblem& problem);
  Eigen::MatrixXd Apply(const Eigen::MatrixXd& z) const;  // (Q + λI)⁻¹ z
  // The factorisation itself, lent to another factorisation of K (the certificate's, which then
  // starts from its symbolic analysis, its factor's memory and CHOLMOD's workspace instead of
  // allocating them again: the first touch of fresh memory costs about as much as the
  // arithmetic; bench/results.certify.txt).
  // The next Apply factorises Q + λI again, which only an escape's solve after a failed
  // certificate asks for.
  SparseCholesky& Lend();

 private:
  void Factorize() const;
  const SeSyncProblem& problem_;
  Eigen::SparseMatrix<double> k_;  // K(−λI)
  mutable SparseCholesky cholesky_;
  mutable bool factorized_ = false;  // cholesky_ holds K(−λI)
};

struct RtrOptions {
  // Stop when ‖grad F‖ (Frobenius) is below this. The driver (sesync.h) sets it from F and
  // tightens it when the certificate cannot tell imprecision from a saddle.
  double gradient_tolerance = 1e-6;
  // Stop when an accepted step lowers F by less than this, relative.
  double relative_decrease_tolerance = 1e-15;
  int max_iterations = 500;  // outer (trust-region) iterations
  int max_inner = 1000;      // conjugate-gradient iterations per outer iteration
};

struct RtrResult {
  Eigen::MatrixXd x;           // the last iterate (dn×r)
  double objective = 0.0;      // F(x)
  double gradient_norm = 0.0;  // ‖grad F(x)‖
  int iterations = 0;          // outer iterations
  int hessian_products = 0;    // Hessian-vector products (inner iterations)
  bool converged = false;      // a tolerance was met (not the iteration cap)
};

RtrResult MinimizeRtr(const SeSyncProblem& problem, const Preconditioner& preconditioner,
                      const Eigen::MatrixXd& start, const RtrOptions& options);

// Rows of each block orthonormalised (the retraction's projection).
Eigen::MatrixXd OrthonormalizeBlocks(const Eigen::MatrixXd& x, int d);

// Riemannian gradient at X given QX.
Eigen::MatrixXd RiemannianGradient(const Eigen::MatrixXd& x, const Eigen::MatrixXd& qx, int d);

}  // namespace strata::posegraph_solver
