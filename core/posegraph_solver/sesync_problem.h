#pragma once
// SE-Sync's problem with the translations eliminated in closed form (Rosen, Carlone, Bandeira,
// Leonard, "SE-Sync", IJRR 2019, sections 3-4), the data every later step (the Riemannian
// solve, the certificate) works on.
//
// F = Σ_edges κ‖R_j − R_i R̃‖²_F + τ‖t_j − t_i − R_i t̃‖² (costs.h) is a quadratic form in
// [T R], T = [t_1 … t_n] (d×n), R = [R_1 … R_n] (d×dn):
//
//   F = tr([T R] M [T R]ᵀ),   M = | L(W^τ)   Ṽ             |
//                                 | Ṽᵀ       L(G̃^ρ) + Σ̃   |
//
//   L(W^τ)   n×n translation Laplacian: (i,i), (j,j) += τ; (i,j), (j,i) −= τ
//   L(G̃^ρ)  dn×dn rotation connection Laplacian: blocks (i,i), (j,j) += κ I; (i,j) −= κ R̃,
//            (j,i) −= κ R̃ᵀ
//   Σ̃        block diagonal: (i,i) += τ t̃ t̃ᵀ
//   Ṽ        n×dn: row i, block i += τ t̃ᵀ; row j, block i −= τ t̃ᵀ
//
// Minimising over T (t_1 = 0: the first node anchors the gauge) leaves F(R) = tr(R Q Rᵀ) with the
// rotation data matrix Q = L(G̃^ρ) + Σ̃ − Ṽᵀ L(W^τ)⁻¹ Ṽ (the anchor's row and column removed from
// L and Ṽ). Q is dense, so it is never formed: Q X = A X − Ṽᵀ (L⁻¹ (Ṽ X)) with one sparse
// Cholesky of L (CHOLMOD). Iterates are stored transposed, X = Yᵀ (dn×r, block i = Y_iᵀ, d×r
// with orthonormal rows; at rank r = d, block i = R_iᵀ), so products are sparse × dense.
//
// Solves with Q − D (D block diagonal: the certificate's Λ + σI, the preconditioner's −λI) use
// the sparse augmented matrix
//
//   K(D) = | L    Ṽ     |      whose Schur complement is Q − D:  K(D) [z; x] = [0; b]
//          | Ṽᵀ   A − D |      gives x = (Q − D)⁻¹ b,
//
// factorised by CHOLMOD only when Q − D is positive definite (the factorisation fails otherwise,
// which is itself the test the certificate needs).
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "formats/posegraph/posegraph.h"

namespace strata::posegraph_solver {

// A sparse LLᵀ Cholesky factorisation (CHOLMOD) of one symmetric matrix pattern, factorised
// numerically as often as its values change. Always LLᵀ (never CHOLMOD's LDLᵀ, which factorises
// indefinite matrices too): a failed factorisation proves the matrix is not positive definite.
// Simplicial or supernodal as the analysis finds the factor (below). The symbolic analysis
// (fill-reducing ordering, elimination tree, supernodes) depends on the pattern alone, so
// factorisations of matrices with one pattern (the augmented K(D) below, for every D) start from a
// copy of one analysis instead of repeating it.
class SparseCholesky {
 public:
  // Supernodal when the factor's flops per entry (fill-reducing ordering, CHOLMOD's own
  // criterion) reach this, simplicial below: on the augmented K the simplicial factorisation is
  // the faster one up to about this (CHOLMOD's default switch, 40, would take the slower
  // supernodal one on most of the benchmark graphs; measurements: bench/results.certify.txt).
  static constexpr double kSupernodalSwitch = 180.0;
  SparseCholesky();
  // A factorisation that starts from `analysed`'s symbolic analysis (its numeric values, if
  // any, are not used).
  static SparseCholesky CopyAnalysis(const SparseCholesky& analysed);
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&& other) noexcept;
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;
  SparseCholesky& operator=(SparseCholesky&&) = delete;
  // Symbolic analysis of `m`'s pattern (lower triangle used; `m` compressed).
  void Analyze(const Eigen::SparseMatrix<double>& m);
  // Numeric factorisation of `m` (the analysed pattern); false when `m` is not (numerically)
  // positive definite.
  bool Factorize(const Eigen::SparseMatrix<double>& m);
  Eigen::MatrixXd Solve(const Eigen::MatrixXd& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class SeSyncProblem {
 public:
  // The edges with `edge_mask[k]` (all when empty); Error if they do not connect every node.
  SeSyncProblem(const posegraph::Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                const std::vector<bool>& edge_mask);

  int d() const { return d_; }
  size_t n() const { return n_; }
  size_t edges() const { return edges_; }
  // Q Ξ for Ξ dn×r (r right-hand sides): A Ξ − Ṽᵀ (L⁻¹ (Ṽ Ξ)), the linear map (Hessian
  // products, tests).
  Eigen::MatrixXd QProduct(const Eigen::MatrixXd& x) const;
  // F(X) and Q X at an iterate X, from the edges' residuals at the optimal translations T(X):
  //   F = Σ κ‖X_j − R̃ᵀ X_i‖² + τ‖t_j − t_i − X_iᵀ t̃‖² (+ the self-loops' constant),
  //   Q X = ½ ∂F/∂X at T(X) (the translations are optimal, so their variation drops out).
  // Equal to tr(Xᵀ Q X) and QProduct(X) in exact arithmetic, but without their cancellation:
  // A X and Ṽᵀ L⁻¹ Ṽ X are each as large as the translation weights times the squared
  // measured translations while their difference is the small residual (parking-garage: F
  // 1.26 carries an error of 7e-10 through the quadratic form, below 1e-14 from the residuals,
  // so a trust-region step's decrease of 1e-13 could not be measured).
  struct Evaluation {
    Eigen::MatrixXd qx;  // Q X (dn×r)
    double f = 0.0;      // F(X)
  };
  Evaluation Evaluate(const Eigen::MatrixXd& x) const;
  double Objective(const Eigen::MatrixXd& x) const { return Evaluate(x).f; }
  double constant() const { return constant_; }
  // The translations minimising F for X: n×r, row i = t_i, row 0 = 0.
  Eigen::MatrixXd Translations(const Eigen::MatrixXd& x) const;
  // K(D) for D = blocks[i] on the diagonal blocks (dn×d stacked, block i in rows [d i, d i + d))
  // plus `shift` I. Same pattern for every D (the diagonal blocks are stored full).
  Eigen::SparseMatrix<double> Augmented(const Eigen::MatrixXd& blocks, double shift) const;
  // The symbolic analysis of K's pattern, done on the first call and shared by every
  // factorisation of K (the preconditioner's, each certificate's): SparseCholesky::CopyAnalysis.
  const SparseCholesky& AugmentedAnalysis() const;
  // Gershgorin bound on the largest eigenvalue of A = L(G̃^ρ) + Σ̃ (≥ λ_max(Q)).
  double SpectralBound() const { return spectral_bound_; }

  // The start X (rank d) from the graph's node rotations.
  Eigen::MatrixXd RotationsOf(const posegraph::Graph& graph) const;
  // Writes rank-d X and its optimal translations into the graph's poses, moved so that the first
  // node keeps the pose it has.
  void WritePoses(const Eigen::MatrixXd& x, posegraph::Graph& graph) const;

 private:
  // One edge's data (self-loops left out), for Evaluate.
  struct EdgeTerm {
    Eigen::Index i = 0, j = 0;
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();  // R̃, top-left d×d used
    Eigen::Vector3d t = Eigen::Vector3d::Zero();      // t̃, head d used
    double kappa = 0.0, tau = 0.0;
  };
  int d_ = 2;
  size_t n_ = 0, edges_ = 0;
  std::vector<EdgeTerm> terms_;
  double constant_ = 0.0;
  double spectral_bound_ = 0.0;
  Eigen::SparseMatrix<double> a_;       // dn×dn, L(G̃^ρ) + Σ̃
  Eigen::SparseMatrix<double> v_;       // (n−1)×dn, Ṽ without the anchor's row
  Eigen::SparseMatrix<double> vt_;      // its transpose
  Eigen::SparseMatrix<double> k_base_;  // K(0), diagonal blocks stored full
  std::unique_ptr<SparseCholesky> l_;   // (n−1)×(n−1) L(W^τ) without the anchor
  // K's analysis, made on first use (AugmentedAnalysis): a problem built only to write poses
  // (RandomInitialize) never needs it.
  mutable std::unique_ptr<SparseCholesky> k_analysis_;
};

// Block helpers on the dn×r layout.
// Λ(X): the block-diagonal Lagrange multiplier, block i = Sym(X_i (QX)_iᵀ), stacked dn×d.
Eigen::MatrixXd LagrangeBlocks(const Eigen::MatrixXd& x, const Eigen::MatrixXd& qx, int d);
// The projection onto the tangent space of the product of Stiefel manifolds at X:
// Z_i − Sym(X_i Z_iᵀ) X_i.
Eigen::MatrixXd ProjectTangent(const Eigen::MatrixXd& x, const Eigen::MatrixXd& z, int d);
// Block i of the stacked dn×d `blocks` times block i of `z` (dn×r).
Eigen::MatrixXd BlockDiagonalProduct(const Eigen::MatrixXd& blocks, const Eigen::MatrixXd& z,
                                     int d);

}  // namespace strata::posegraph_solver
