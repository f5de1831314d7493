#pragma once
// SE-Sync's dual certificate (Rosen et al., IJRR 2019, Theorem 7 and section 4.2). For a
// first-order critical point X of the rank-restricted problem (sesync_problem.h), with the
// block-diagonal Lagrange multiplier Λ(X) (block i = Sym(X_i (QX)_iᵀ)):
//
//   S = Q − Λ(X);   X is a global optimum of the SDP relaxation when S ⪰ 0,
//
// and at rank d the relaxation's optimum is then the pose graph's: the rotations (and their
// translations) are globally optimal. Numerically: certified when λ_min(S) ≥ −η.
//
// Bounds that hold for any X with the computed λ_min: every feasible Z (Z ⪰ 0, Z_ii = I) has
// tr(QZ) = tr(SZ) + tr(Λ) ≥ dn·min(λ_min, 0) + tr(Λ), and tr(Λ) = tr(Xᵀ Q X) = F(X). So
//   lower bound   f_low = F(X) + dn·min(λ_min, 0)      (the dual value of Λ + min(λ_min, 0) I)
//   duality gap   F(X) − f_low = dn·max(−λ_min, 0)
//   relative suboptimality bound  (F(X) − f_low) / f_low
// (SE-Sync's own columns use F(X̂) − tr(Λ) without the λ_min slack; this bound is the rigorous
// one and at least as large.)
//
// λ_min is computed without forming S (Q is dense): S − σI is the Schur complement of the sparse
// augmented matrix K(Λ + σI), so a sparse Cholesky of it (CHOLMOD) succeeds exactly when
// λ_min > σ. σ = −η first: success certifies; then Lanczos on (S − σI)⁻¹ (Spectra's
// shift-invert mode, each product one pair of triangular solves) gives λ_min and its
// eigenvector. On failure σ moves down tenfold until the factorisation succeeds, and the same
// shift-invert Lanczos finds the negative λ_min and the eigenvector the escape descends along.
#include <Eigen/Core>

#include "core/posegraph_solver/sesync_problem.h"

namespace strata::posegraph_solver {

struct Certificate {
  bool certified = false;
  double lambda_min = 0.0;                    // smallest eigenvalue of S = Q − Λ(X)
  bool lambda_converged = true;               // the Lanczos iteration met its tolerance
  double eta = 0.0;                           // the tolerance: certified when λ_min ≥ −η
  double objective = 0.0;                     // F(X)
  double lower_bound = 0.0;                   // f_low above
  double duality_gap = 0.0;                   // F(X) − f_low
  double relative_suboptimality_bound = 0.0;  // (F(X) − f_low) / f_low
  int rank = 0;                               // r of X
  int factorizations = 0;                     // sparse Cholesky factorisations of K
  int products = 0;                           // Lanczos operator applications
  double seconds = 0.0;                       // wall time of the certificate
  double cpu_seconds = 0.0;                   // process CPU time of the certificate
  Eigen::VectorXd eigenvector;                // of λ_min (dn), unit norm
};

// The certificate of X (dn×r, a first-order critical point) with tolerance `eta` (> 0).
// `lanczos_start`, when of size dn, starts the Lanczos iteration (a previous certificate's
// eigenvector at a nearby point); otherwise Spectra's fixed pseudo-random vector. `factor`, when
// given, is a factorisation of K (Preconditioner::Lend) whose analysis and memory the certificate
// factorises into; otherwise it copies the problem's analysis.
Certificate Certify(const SeSyncProblem& problem, const Eigen::MatrixXd& x, double eta,
                    const Eigen::VectorXd& lanczos_start = Eigen::VectorXd(),
                    SparseCholesky* factor = nullptr);

}  // namespace strata::posegraph_solver
