#include "core/posegraph_solver/chordal.h"

#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <complex>

#include "common/error.h"
#include "core/posegraph_solver/costs.h"

namespace strata::posegraph_solver {

using posegraph::Graph;

namespace {

// Rotation of node i as a d×d matrix.
Eigen::MatrixXd Rotation(const Graph& g, const posegraph::Edge& e, int d) {
  if (d == 2) return Eigen::Rotation2Dd(e.measurement2.yaw).toRotationMatrix();
  return e.measurement3.linear();
}

Eigen::VectorXd Translation(const posegraph::Edge& e, int d) {
  if (d == 2) return e.measurement2.translation();
  return e.measurement3.translation();
}

Eigen::MatrixXd ProjectToSO(const Eigen::MatrixXd& m) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::MatrixXd u = svd.matrixU();
  const Eigen::MatrixXd v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0) u.col(u.cols() - 1) *= -1.0;
  return u * v.transpose();
}

Eigen::MatrixXd Solve(const Eigen::SparseMatrix<double>& h, const Eigen::MatrixXd& b) {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  ldlt.compute(h);
  if (ldlt.info() != Eigen::Success) throw Error("chordal initialisation: the system is singular");
  Eigen::MatrixXd x = ldlt.solve(b);
  if (ldlt.info() != Eigen::Success || !x.allFinite())
    throw Error("chordal initialisation: solve failed");
  return x;
}

void CheckConnected(const Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                    const std::vector<bool>& mask) {
  const size_t n = graph.nodes.size();
  std::vector<size_t> parent(n);
  for (size_t i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (size_t k = 0; k < ends.size(); ++k) {
    if (!mask.empty() && !mask[k]) continue;
    parent[find(ends[k].first)] = find(ends[k].second);
  }
  size_t unreachable = 0;
  int64_t example = 0;
  for (size_t i = 0; i < n; ++i) {
    if (find(i) != find(0)) {
      if (unreachable++ == 0) example = graph.nodes[i].id;
    }
  }
  if (unreachable > 0) {
    throw Error("pose graph is not connected: " + std::to_string(unreachable) + " nodes (e.g. id " +
                std::to_string(example) + ") cannot be reached from node " +
                std::to_string(graph.nodes[0].id));
  }
}

// SE(2): the rotation rows decouple into one complex system. With w_i = e^{iθ_i} (w_0 = 1), the
// relaxed rotation cost Σ κ|w_j − z w_i|², z = e^{iθ̃}, has the Hermitian normal equations
// H_jj += κ, H_ii += κ, H_ij += −κ z̄, H_ji += −κ z (right-hand side κ z at j when i is the
// anchor, κ z̄ at i when j is); θ_i = arg w_i is the SVD projection of the real 2×2 solution
// [[a, −b], [b, a]], so the estimate equals the general d×d path's, from an (n−1)-unknown complex
// solve instead of a 2(n−1)-unknown real one with two right-hand sides, in fixed-size arithmetic.
void ChordalInitializeSe2(Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                          const std::vector<bool>& edge_mask) {
  using Complex = std::complex<double>;
  const size_t n = graph.nodes.size();
  const Eigen::Index m = static_cast<Eigen::Index>(n - 1);
  std::vector<IsotropicWeights> weights(graph.edges.size());
  std::vector<Eigen::Triplet<Complex>> triplets;
  triplets.reserve(graph.edges.size() * 4);
  Eigen::VectorXcd b = Eigen::VectorXcd::Zero(m);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!edge_mask.empty() && !edge_mask[k]) continue;
    const auto& e = graph.edges[k];
    weights[k] = SeSyncWeights(e, graph.dimension);
    const double w = weights[k].kappa;
    const Complex z = std::polar(1.0, e.measurement2.yaw);
    const size_t i = ends[k].first, j = ends[k].second;
    if (i != 0) triplets.emplace_back(i - 1, i - 1, w);
    if (j != 0) triplets.emplace_back(j - 1, j - 1, w);
    if (i != 0 && j != 0) {
      triplets.emplace_back(i - 1, j - 1, -w * std::conj(z));
      triplets.emplace_back(j - 1, i - 1, -w * z);
    } else if (i == 0) {
      b(j - 1) += w * z;
    } else {
      b(i - 1) += w * std::conj(z);
    }
  }
  Eigen::SparseMatrix<Complex> h(m, m);
  h.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<Complex>> ldlt;
  ldlt.compute(h);
  if (ldlt.info() != Eigen::Success) throw Error("chordal initialisation: the system is singular");
  const Eigen::VectorXcd y = ldlt.solve(b);
  if (ldlt.info() != Eigen::Success || !y.allFinite()) {
    throw Error("chordal initialisation: solve failed");
  }
  std::vector<double> yaw(n, 0.0);
  for (size_t i = 1; i < n; ++i) yaw[i] = std::arg(y(i - 1));

  // Translations: Laplacian in the n−1 free nodes, 2 right-hand sides.
  std::vector<Eigen::Triplet<double>> lt;
  lt.reserve(graph.edges.size() * 4);
  Eigen::MatrixX2d bt = Eigen::MatrixX2d::Zero(m, 2);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!edge_mask.empty() && !edge_mask[k]) continue;
    const double w = weights[k].tau;
    const size_t i = ends[k].first, j = ends[k].second;
    const Eigen::Vector2d c =
        Eigen::Rotation2Dd(yaw[i]) * graph.edges[k].measurement2.translation();
    if (i != 0) lt.emplace_back(i - 1, i - 1, w);
    if (j != 0) lt.emplace_back(j - 1, j - 1, w);
    if (i != 0 && j != 0) {
      lt.emplace_back(i - 1, j - 1, -w);
      lt.emplace_back(j - 1, i - 1, -w);
    }
    if (j != 0) bt.row(j - 1) += w * c.transpose();
    if (i != 0) bt.row(i - 1) -= w * c.transpose();
  }
  Eigen::SparseMatrix<double> l(m, m);
  l.setFromTriplets(lt.begin(), lt.end());
  const Eigen::MatrixXd t = Solve(l, bt);
  const Pose2 anchor = graph.nodes[0].pose2;
  for (size_t i = 1; i < n; ++i) {
    graph.nodes[i].pose2 = anchor * Pose2{t(i - 1, 0), t(i - 1, 1), yaw[i]};
  }
}

}  // namespace

void ChordalInitialize(Graph& graph, const std::vector<bool>& edge_mask) {
  if (graph.nodes.size() < 2) return;
  ChordalInitialize(graph, EdgeEndpoints(graph), edge_mask);
}

void ChordalInitialize(Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                       const std::vector<bool>& edge_mask) {
  const size_t n = graph.nodes.size();
  if (n < 2) return;
  const int d = graph.is_se2() ? 2 : 3;
  CheckConnected(graph, ends, edge_mask);
  if (d == 2) {
    ChordalInitializeSe2(graph, ends, edge_mask);
    return;
  }

  // Unknown blocks: node i > 0 owns rows [d(i−1), d i).
  const Eigen::Index size = static_cast<Eigen::Index>(d * (n - 1));
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(graph.edges.size() * 4 * d * d);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(size, d);
  auto add_block = [&](size_t i, size_t j, const Eigen::MatrixXd& m) {
    for (int r = 0; r < m.rows(); ++r) {
      for (int c = 0; c < m.cols(); ++c) {
        if (m(r, c) != 0.0) triplets.emplace_back(d * (i - 1) + r, d * (j - 1) + c, m(r, c));
      }
    }
  };
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(d, d);
  std::vector<IsotropicWeights> weights(graph.edges.size());
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!edge_mask.empty() && !edge_mask[k]) continue;
    const auto& e = graph.edges[k];
    weights[k] = SeSyncWeights(e, graph.dimension);
    const double w = weights[k].kappa;
    const Eigen::MatrixXd m = Rotation(graph, e, d).transpose();  // y_j = m y_i
    const size_t i = ends[k].first, j = ends[k].second;
    // Residual y_j − m y_i: H_jj += w I, H_ii += w mᵀm = w I, H_ij += −w mᵀ, H_ji += −w m.
    if (i != 0) add_block(i, i, w * identity);
    if (j != 0) add_block(j, j, w * identity);
    if (i != 0 && j != 0) {
      add_block(i, j, -w * m.transpose());
      add_block(j, i, -w * m);
    } else if (i == 0) {
      b.block(d * (j - 1), 0, d, d) += w * m;  // y_i = I (all d right-hand sides at once)
    } else {
      b.block(d * (i - 1), 0, d, d) += w * m.transpose();
    }
  }
  Eigen::SparseMatrix<double> h(size, size);
  h.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::MatrixXd y = Solve(h, b);
  std::vector<Eigen::MatrixXd> rotations(n);
  rotations[0] = identity;
  for (size_t i = 1; i < n; ++i)
    rotations[i] = ProjectToSO(y.block(d * (i - 1), 0, d, d).transpose());

  // Translations: Laplacian in the n−1 free nodes, d right-hand sides.
  triplets.clear();
  Eigen::MatrixXd bt = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n - 1), d);
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!edge_mask.empty() && !edge_mask[k]) continue;
    const double w = weights[k].tau;
    const size_t i = ends[k].first, j = ends[k].second;
    const Eigen::VectorXd c = rotations[i] * Translation(graph.edges[k], d);  // t_j − t_i ≈ c
    if (i != 0) triplets.emplace_back(i - 1, i - 1, w);
    if (j != 0) triplets.emplace_back(j - 1, j - 1, w);
    if (i != 0 && j != 0) {
      triplets.emplace_back(i - 1, j - 1, -w);
      triplets.emplace_back(j - 1, i - 1, -w);
    }
    if (j != 0) bt.row(j - 1) += w * c.transpose();
    if (i != 0) bt.row(i - 1) -= w * c.transpose();
  }
  Eigen::SparseMatrix<double> l(static_cast<Eigen::Index>(n - 1), static_cast<Eigen::Index>(n - 1));
  l.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::MatrixXd t = Solve(l, bt);

  // Keep the anchor's input pose: new pose = anchor_input · estimate.
  if (d == 2) {
    const Pose2 anchor = graph.nodes[0].pose2;
    for (size_t i = 1; i < n; ++i) {
      const Pose2 estimate{t(i - 1, 0), t(i - 1, 1),
                           std::atan2(rotations[i](1, 0), rotations[i](0, 0))};
      graph.nodes[i].pose2 = anchor * estimate;
    }
  } else {
    const Eigen::Isometry3d anchor = graph.nodes[0].pose3;
    for (size_t i = 1; i < n; ++i) {
      Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();
      estimate.linear() = rotations[i];
      estimate.translation() = t.row(i - 1).transpose();
      graph.nodes[i].pose3 = anchor * estimate;
    }
  }
}

}  // namespace strata::posegraph_solver
