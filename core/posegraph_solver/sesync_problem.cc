#include "core/posegraph_solver/sesync_problem.h"

#include <cholmod.h>
#include <Eigen/CholmodSupport>
#include <Eigen/Geometry>

#include <cmath>

#include "common/error.h"
#include "core/posegraph_solver/costs.h"

namespace strata::posegraph_solver {

using posegraph::Graph;

// CHOLMOD directly rather than through Eigen's CholmodDecomposition, which keeps its factor
// private: a copy of a symbolic factor (cholmod_copy_factor) is how one analysis serves several
// factorisations.
struct SparseCholesky::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  // cholmod_solve2's solution and workspace, reused from one solve to the next.
  mutable cholmod_dense* x = nullptr;
  mutable cholmod_dense* y = nullptr;
  mutable cholmod_dense* e = nullptr;

  Impl() {
    cholmod_start(&common);
    // LLᵀ either way: a simplicial factor is computed as LLᵀ (final_ll; CHOLMOD's simplicial
    // default is LDLᵀ), a supernodal one always is.
    common.final_asis = 0;
    common.final_ll = 1;
    common.supernodal = CHOLMOD_AUTO;
    common.supernodal_switch = kSupernodalSwitch;
    // A failed factorisation is an answer here (not positive definite), not a warning to print;
    // and the supernodal one stops at the first non-positive pivot instead of finishing.
    common.print = 0;
    common.error_handler = nullptr;
    common.quick_return_if_not_posdef = 1;
  }
  ~Impl() {
    cholmod_free_dense(&x, &common);
    cholmod_free_dense(&y, &common);
    cholmod_free_dense(&e, &common);
    cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
};

namespace {

cholmod_sparse LowerView(const Eigen::SparseMatrix<double>& m) {
  cholmod_sparse a = Eigen::viewAsCholmod(
      Eigen::Ref<Eigen::SparseMatrix<double>>(const_cast<Eigen::SparseMatrix<double>&>(m)));
  a.stype = -1;  // symmetric, lower triangle stored
  return a;
}

}  // namespace

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&& other) noexcept = default;

SparseCholesky SparseCholesky::CopyAnalysis(const SparseCholesky& analysed) {
  SparseCholesky copy;
  if (analysed.impl_->factor == nullptr) throw Error("sparse Cholesky: no analysis to copy");
  cholmod_factor* f = cholmod_copy_factor(analysed.impl_->factor, &copy.impl_->common);
  if (f == nullptr) throw Error("sparse Cholesky: out of memory copying the analysis");
  copy.impl_->factor = f;
  return copy;
}

void SparseCholesky::Analyze(const Eigen::SparseMatrix<double>& m) {
  cholmod_free_factor(&impl_->factor, &impl_->common);
  cholmod_sparse a = LowerView(m);
  impl_->factor = cholmod_analyze(&a, &impl_->common);
  if (impl_->factor == nullptr) throw Error("sparse Cholesky: symbolic analysis failed");
}

bool SparseCholesky::Factorize(const Eigen::SparseMatrix<double>& m) {
  cholmod_sparse a = LowerView(m);
  cholmod_factorize(&a, impl_->factor, &impl_->common);
  // On success CHOLMOD's `minor` is n; otherwise the column where a pivot was not positive.
  return impl_->common.status >= CHOLMOD_OK && impl_->factor->minor == impl_->factor->n;
}

Eigen::MatrixXd SparseCholesky::Solve(const Eigen::MatrixXd& b) const {
  Eigen::MatrixXd in = b;
  cholmod_dense bd = Eigen::viewAsCholmod(in);
  if (!cholmod_solve2(CHOLMOD_A, impl_->factor, &bd, nullptr, &impl_->x, nullptr, &impl_->y,
                      &impl_->e, &impl_->common)) {
    throw Error("sparse Cholesky: solve failed");
  }
  return Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(impl_->x->x), b.rows(),
                                           b.cols());
}

SeSyncProblem::SeSyncProblem(const Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                             const std::vector<bool>& edge_mask)
    : d_(graph.is_se2() ? 2 : 3), n_(graph.nodes.size()), l_(std::make_unique<SparseCholesky>()) {
  if (n_ < 2) throw Error("SE-Sync problem: the graph needs at least two nodes");
  const int d = d_;
  const Eigen::Index dn = static_cast<Eigen::Index>(d * n_);
  const Eigen::Index m = static_cast<Eigen::Index>(n_ - 1);
  std::vector<EdgeTerm>& data = terms_;
  data.reserve(graph.edges.size());
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!edge_mask.empty() && !edge_mask[k]) continue;
    const posegraph::Edge& e = graph.edges[k];
    EdgeTerm& ed = data.emplace_back();
    ed.i = static_cast<Eigen::Index>(ends[k].first);
    ed.j = static_cast<Eigen::Index>(ends[k].second);
    const IsotropicWeights w = SeSyncWeights(e, graph.dimension);
    ed.kappa = w.kappa;
    ed.tau = w.tau;
    if (d == 2) {
      ed.r.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(e.measurement2.yaw).toRotationMatrix();
      ed.t.head<2>() = e.measurement2.translation();
    } else {
      ed.r = e.measurement3.linear();
      ed.t = e.measurement3.translation();
    }
    if (ed.i == ed.j) {
      // A self-loop's terms do not depend on the poses: κ‖I − R̃‖²_F + τ‖t̃‖².
      const Eigen::MatrixXd dr = Eigen::MatrixXd::Identity(d, d) - ed.r.topLeftCorner(d, d);
      constant_ += ed.kappa * dr.squaredNorm() + ed.tau * ed.t.head(d).squaredNorm();
      data.pop_back();
    }
  }
  edges_ = data.size();

  std::vector<Eigen::Triplet<double>> ta, tv, tl;
  ta.reserve(data.size() * 4 * d * d + n_ * d * d);
  tv.reserve(data.size() * 2 * d);
  tl.reserve(data.size() * 4);
  for (const EdgeTerm& e : data) {
    const Eigen::Index bi = d * e.i;
    const Eigen::Index bj = d * e.j;
    for (int r = 0; r < d; ++r) {
      for (int c = 0; c < d; ++c) {
        const double sigma = e.tau * e.t(r) * e.t(c);
        ta.emplace_back(bi + r, bi + c, (r == c ? e.kappa : 0.0) + sigma);
        if (r == c) ta.emplace_back(bj + r, bj + c, e.kappa);
        ta.emplace_back(bi + r, bj + c, -e.kappa * e.r(r, c));
        ta.emplace_back(bj + c, bi + r, -e.kappa * e.r(r, c));
      }
    }
    for (int c = 0; c < d; ++c) {
      if (e.i != 0) tv.emplace_back(e.i - 1, bi + c, e.tau * e.t(c));
      if (e.j != 0) tv.emplace_back(e.j - 1, bi + c, -e.tau * e.t(c));
    }
    const Eigen::Index li = e.i - 1;
    const Eigen::Index lj = e.j - 1;
    if (e.i != 0) tl.emplace_back(li, li, e.tau);
    if (e.j != 0) tl.emplace_back(lj, lj, e.tau);
    if (e.i != 0 && e.j != 0) {
      tl.emplace_back(li, lj, -e.tau);
      tl.emplace_back(lj, li, -e.tau);
    }
  }
  a_.resize(dn, dn);
  a_.setFromTriplets(ta.begin(), ta.end());
  v_.resize(m, dn);
  v_.setFromTriplets(tv.begin(), tv.end());
  vt_ = v_.transpose();
  Eigen::SparseMatrix<double> l(m, m);
  l.setFromTriplets(tl.begin(), tl.end());
  l_->Analyze(l);
  if (!l_->Factorize(l)) {
    throw Error("pose graph is not connected: the translation Laplacian is singular (" +
                std::to_string(n_) + " nodes, " + std::to_string(edges_) + " edges)");
  }
  for (Eigen::Index c = 0; c < a_.outerSize(); ++c) {
    double row_sum = 0.0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(a_, c); it; ++it) {
      row_sum += std::abs(it.value());
    }
    spectral_bound_ = std::max(spectral_bound_, row_sum);
  }

  // K(0), lower triangle: L, Ṽᵀ below it, A with full diagonal blocks.
  std::vector<Eigen::Triplet<double>> tk;
  tk.reserve(tl.size() + tv.size() + ta.size() + n_ * d * d);
  for (const auto& t : tl) {
    if (t.row() >= t.col()) tk.push_back(t);
  }
  for (const auto& t : tv) tk.emplace_back(m + t.col(), t.row(), t.value());
  for (const auto& t : ta) {
    if (t.row() >= t.col()) tk.emplace_back(m + t.row(), m + t.col(), t.value());
  }
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(n_); ++i) {
    for (int r = 0; r < d; ++r) {
      for (int c = 0; c <= r; ++c) tk.emplace_back(m + d * i + r, m + d * i + c, 0.0);
    }
  }
  k_base_.resize(m + dn, m + dn);
  k_base_.setFromTriplets(tk.begin(), tk.end());
  k_base_.makeCompressed();
}

Eigen::MatrixXd SeSyncProblem::QProduct(const Eigen::MatrixXd& x) const {
  Eigen::MatrixXd qx = a_ * x;
  const Eigen::MatrixXd vx = v_ * x;
  qx.noalias() -= vt_ * l_->Solve(vx);
  return qx;
}

SeSyncProblem::Evaluation SeSyncProblem::Evaluate(const Eigen::MatrixXd& x) const {
  const int d = d_;
  const Eigen::Index r = x.cols();
  const Eigen::MatrixXd t = Translations(x);
  Evaluation out;
  out.qx = Eigen::MatrixXd::Zero(x.rows(), r);
  double f = 0.0;
  double er[3];
  for (const EdgeTerm& e : terms_) {
    const Eigen::Index bi = d * e.i, bj = d * e.j;
    for (Eigen::Index c = 0; c < r; ++c) {
      const double* xi = &x(bi, c);
      const double* xj = &x(bj, c);
      // Rotation residual E = X_j − R̃ᵀ X_i (column c), translation residual
      // t_j − t_i − X_iᵀ t̃ (entry c).
      double et = t(e.j, c) - t(e.i, c);
      for (int a = 0; a < d; ++a) {
        double v = xj[a];
        for (int b = 0; b < d; ++b) v -= e.r(b, a) * xi[b];
        er[a] = v;
        et -= e.t(a) * xi[a];
      }
      double* qi = &out.qx(bi, c);
      double* qj = &out.qx(bj, c);
      for (int a = 0; a < d; ++a) {
        f += e.kappa * er[a] * er[a];
        qj[a] += e.kappa * er[a];
        double rer = 0.0;
        for (int b = 0; b < d; ++b) rer += e.r(a, b) * er[b];
        qi[a] -= e.kappa * rer + e.tau * e.t(a) * et;
      }
      f += e.tau * et * et;
    }
  }
  out.f = f + constant_;
  return out;
}

Eigen::MatrixXd SeSyncProblem::Translations(const Eigen::MatrixXd& x) const {
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_), x.cols());
  t.bottomRows(static_cast<Eigen::Index>(n_ - 1)) = -l_->Solve(v_ * x);
  return t;
}

Eigen::SparseMatrix<double> SeSyncProblem::Augmented(const Eigen::MatrixXd& blocks,
                                                     double shift) const {
  Eigen::SparseMatrix<double> k = k_base_;
  const Eigen::Index m = static_cast<Eigen::Index>(n_ - 1);
  const int d = d_;
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(n_); ++i) {
    for (int c = 0; c < d; ++c) {
      for (int r = c; r < d; ++r) {
        const double value =
            (blocks.size() > 0 ? blocks(d * i + r, c) : 0.0) + (r == c ? shift : 0.0);
        k.coeffRef(m + d * i + r, m + d * i + c) -= value;
      }
    }
  }
  return k;
}

const SparseCholesky& SeSyncProblem::AugmentedAnalysis() const {
  if (!k_analysis_) {
    k_analysis_ = std::make_unique<SparseCholesky>();
    k_analysis_->Analyze(k_base_);
  }
  return *k_analysis_;
}

Eigen::MatrixXd SeSyncProblem::RotationsOf(const Graph& graph) const {
  const int d = d_;
  Eigen::MatrixXd x(d * static_cast<Eigen::Index>(n_), d);
  for (size_t i = 0; i < n_; ++i) {
    const Eigen::Index b = d * static_cast<Eigen::Index>(i);
    if (d == 2) {
      x.block(b, 0, 2, 2) =
          Eigen::Rotation2Dd(graph.nodes[i].pose2.yaw).toRotationMatrix().transpose();
    } else {
      x.block(b, 0, 3, 3) = graph.nodes[i].pose3.linear().transpose();
    }
  }
  return x;
}

void SeSyncProblem::WritePoses(const Eigen::MatrixXd& x, Graph& graph) const {
  const int d = d_;
  const Eigen::MatrixXd t = Translations(x);
  if (d == 2) {
    const Eigen::Matrix2d r0 = x.block(0, 0, 2, 2).transpose();
    const Pose2 estimate0{t(0, 0), t(0, 1), std::atan2(r0(1, 0), r0(0, 0))};
    const Pose2 g = graph.nodes[0].pose2 * estimate0.Inverse();
    for (size_t i = 0; i < n_; ++i) {
      const Eigen::Matrix2d r = x.block(d * static_cast<Eigen::Index>(i), 0, 2, 2).transpose();
      const Pose2 estimate{t(i, 0), t(i, 1), std::atan2(r(1, 0), r(0, 0))};
      graph.nodes[i].pose2 = i == 0 ? graph.nodes[0].pose2 : g * estimate;
    }
  } else {
    Eigen::Isometry3d e0 = Eigen::Isometry3d::Identity();
    e0.linear() = x.block(0, 0, 3, 3).transpose();
    e0.translation() = t.row(0).transpose();
    const Eigen::Isometry3d g = graph.nodes[0].pose3 * e0.inverse();
    for (size_t i = 1; i < n_; ++i) {
      Eigen::Isometry3d e = Eigen::Isometry3d::Identity();
      e.linear() = x.block(3 * static_cast<Eigen::Index>(i), 0, 3, 3).transpose();
      e.translation() = t.row(i).transpose();
      graph.nodes[i].pose3 = g * e;
    }
  }
}

Eigen::MatrixXd LagrangeBlocks(const Eigen::MatrixXd& x, const Eigen::MatrixXd& qx, int d) {
  const Eigen::Index n = x.rows() / d;
  Eigen::MatrixXd blocks(x.rows(), d);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::MatrixXd p = x.middleRows(d * i, d) * qx.middleRows(d * i, d).transpose();
    blocks.middleRows(d * i, d) = 0.5 * (p + p.transpose());
  }
  return blocks;
}

Eigen::MatrixXd ProjectTangent(const Eigen::MatrixXd& x, const Eigen::MatrixXd& z, int d) {
  const Eigen::Index n = x.rows() / d;
  Eigen::MatrixXd out(z.rows(), z.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto xi = x.middleRows(d * i, d);
    const auto zi = z.middleRows(d * i, d);
    const Eigen::MatrixXd p = xi * zi.transpose();
    out.middleRows(d * i, d) = zi - 0.5 * (p + p.transpose()) * xi;
  }
  return out;
}

Eigen::MatrixXd BlockDiagonalProduct(const Eigen::MatrixXd& blocks, const Eigen::MatrixXd& z,
                                     int d) {
  const Eigen::Index n = z.rows() / d;
  Eigen::MatrixXd out(z.rows(), z.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    out.middleRows(d * i, d) = blocks.middleRows(d * i, d) * z.middleRows(d * i, d);
  }
  return out;
}

}  // namespace strata::posegraph_solver
