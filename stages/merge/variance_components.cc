#include "stages/merge/variance_components.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "common/error.h"
#include "common/progress.h"
#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/residuals.h"
#include "core/posegraph_solver/solver.h"

namespace strata::merge {

namespace {

// Whitened residual U e and Jacobians U ∂e/∂a, U ∂e/∂b of one SE(2) edge at the graph's poses.
void Whitened(const posegraph::Edge& e, const Eigen::Matrix3d& u, const posegraph::Node& a,
              const posegraph::Node& b, Eigen::Vector3d* r, Eigen::Matrix3d* ja,
              Eigen::Matrix3d* jb) {
  const posegraph_solver::Se2Chi2Analytic cost(e.measurement2, u);
  const double pa[3] = {a.pose2.x, a.pose2.y, a.pose2.yaw};
  const double pb[3] = {b.pose2.x, b.pose2.y, b.pose2.yaw};
  const double* parameters[2] = {pa, pb};
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> da, db;
  double* jacobians[2] = {da.data(), db.data()};
  cost.Evaluate(parameters, r->data(), jacobians);
  *ja = da;
  *jb = db;
}

}  // namespace

VarianceResult EstimateVarianceComponents(posegraph::Graph& graph, const std::vector<int>& group_of,
                                          const std::vector<bool>& use,
                                          const std::vector<std::string>& names,
                                          const VarianceOptions& options) {
  if (!graph.is_se2()) throw Error("variance components: the fused graph must be SE(2)");
  VarianceResult result;
  const size_t groups = names.size();
  result.groups.resize(groups);
  for (size_t k = 0; k < groups; ++k) result.groups[k].name = names[k];
  // The graph of the edges used and the square roots U of their informations as given; a
  // group's scales multiply the rows of the whitened residual U e: (s_t, s_t, s_r), rows 0-1
  // (translation, given the rotation) and row 2 (the rotation alone, U being upper triangular),
  // so the information becomes Uᵀ diag(s_t, s_t, s_r) U.
  posegraph::Graph used;
  used.dimension = graph.dimension;
  used.nodes = graph.nodes;
  std::vector<int> group;
  std::vector<Eigen::Matrix3d> root;
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!use[k]) continue;
    if (group_of[k] < 0) throw Error("variance components: an edge used has no group");
    used.edges.push_back(graph.edges[k]);
    group.push_back(group_of[k]);
    root.push_back(posegraph_solver::SqrtInformation2(graph.edges[k]));
    ++result.groups[group_of[k]].edges;
  }
  const size_t n = used.nodes.size();
  if (n < 2) return result;
  const auto ends = posegraph_solver::EdgeEndpoints(used);
  // Per group: translation and rotation scales.
  std::vector<Eigen::Vector2d> scale(groups, Eigen::Vector2d::Ones());
  auto scaled_root = [&](size_t e) {
    const Eigen::Vector3d s(std::sqrt(scale[group[e]][0]), std::sqrt(scale[group[e]][0]),
                            std::sqrt(scale[group[e]][1]));
    return Eigen::Matrix3d(s.asDiagonal() * root[e]);
  };
  posegraph_solver::SolveOptions solve;
  solve.initialization = posegraph_solver::Initialization::kNone;  // from the poses given
  solve.certify = false;
  Progress silent = Progress::Silent();
  const int dim = static_cast<int>(3 * (n - 1));
  for (int round = 0; round < options.max_iterations; ++round) {
    std::vector<Eigen::Matrix3d> roots(used.edges.size());
    for (size_t e = 0; e < used.edges.size(); ++e) {
      roots[e] = scaled_root(e);
      used.edges[e].information2 = roots[e].transpose() * roots[e];
    }
    posegraph_solver::Solve(used, solve, silent);
    result.iterations = round + 1;
    // N over the nodes after the first (held fixed), each edge's whitened residual and Jacobians.
    std::vector<Eigen::Triplet<double>> triplets;
    std::vector<Eigen::Matrix3d> jas(used.edges.size()), jbs(used.edges.size());
    std::vector<Eigen::Vector2d> chi2(groups, Eigen::Vector2d::Zero()),
        trace(groups, Eigen::Vector2d::Zero());
    for (size_t e = 0; e < used.edges.size(); ++e) {
      const auto [ia, ib] = ends[e];
      Eigen::Vector3d r;
      Whitened(used.edges[e], roots[e], used.nodes[ia], used.nodes[ib], &r, &jas[e], &jbs[e]);
      chi2[group[e]] += Eigen::Vector2d(r.head<2>().squaredNorm(), r[2] * r[2]);
      const size_t index[2] = {ia, ib};
      const Eigen::Matrix3d* j[2] = {&jas[e], &jbs[e]};
      for (int p = 0; p < 2; ++p) {
        if (index[p] == 0) continue;
        for (int q = 0; q < 2; ++q) {
          if (index[q] == 0) continue;
          const Eigen::Matrix3d block = j[p]->transpose() * *j[q];
          for (int u = 0; u < 3; ++u)
            for (int v = 0; v < 3; ++v)
              triplets.emplace_back(3 * (index[p] - 1) + u, 3 * (index[q] - 1) + v, block(u, v));
        }
      }
    }
    Eigen::SparseMatrix<double> normal(dim, dim);
    normal.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(normal);
    if (llt.info() != Eigen::Success) {
      throw Error("variance components: the normal matrix is singular (graph not connected)");
    }
    // tr(N⁻¹ N_k) = Σ_e ‖L⁻¹ P Jᵀ_e‖²_F, one column per residual row, solved in blocks.
    constexpr size_t kEdgesPerBlock = 32;
    for (size_t first = 0; first < used.edges.size(); first += kEdgesPerBlock) {
      const size_t last = std::min(used.edges.size(), first + kEdgesPerBlock);
      Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(dim, 3 * (last - first));
      for (size_t e = first; e < last; ++e) {
        const auto [ia, ib] = ends[e];
        const int col = static_cast<int>(3 * (e - first));
        if (ia != 0) rhs.block<3, 3>(3 * (ia - 1), col) = jas[e].transpose();
        if (ib != 0) rhs.block<3, 3>(3 * (ib - 1), col) = jbs[e].transpose();
      }
      const Eigen::MatrixXd permuted = llt.permutationP() * rhs;
      const Eigen::MatrixXd solved = llt.matrixL().solve(permuted);
      for (size_t e = first; e < last; ++e) {
        const int col = static_cast<int>(3 * (e - first));
        trace[group[e]] += Eigen::Vector2d(solved.middleCols<2>(col).squaredNorm(),
                                           solved.col(col + 2).squaredNorm());
      }
    }
    bool converged = true;
    for (size_t k = 0; k < groups; ++k) {
      VarianceGroup& g = result.groups[k];
      for (int c = 0; c < 2; ++c) {
        const double rows = (c == 0 ? 2.0 : 1.0) * g.edges;
        g.chi2[c] = chi2[k][c];
        g.redundancy[c] = rows - trace[k][c];
        g.estimated[c] = g.edges >= options.min_edges &&
                         g.redundancy[c] >= options.min_redundancy * rows && g.chi2[c] > 0;
        if (!g.estimated[c]) continue;
        const double variance = g.chi2[c] / g.redundancy[c];
        if (std::abs(variance - 1.0) > options.tolerance) converged = false;
        scale[k][c] /= variance;
      }
    }
    if (converged) {
      result.converged = true;
      break;
    }
  }
  for (size_t k = 0; k < groups; ++k) {
    result.groups[k].scale_translation = scale[k][0];
    result.groups[k].scale_rotation = scale[k][1];
  }
  // The scales of the last estimate on every edge of its group (those left out of the solve too).
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (group_of[k] < 0) continue;
    const Eigen::Vector2d& c = scale[group_of[k]];
    const Eigen::Vector3d s(std::sqrt(c[0]), std::sqrt(c[0]), std::sqrt(c[1]));
    const Eigen::Matrix3d u = s.asDiagonal() * posegraph_solver::SqrtInformation2(graph.edges[k]);
    graph.edges[k].information2 = u.transpose() * u;
  }
  graph.nodes = used.nodes;
  return result;
}

}  // namespace strata::merge
