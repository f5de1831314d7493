#include "core/posegraph_solver/costs.h"

#include <cmath>
#include <unordered_map>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "common/error.h"

namespace strata::posegraph_solver {

using posegraph::Dimension;
using posegraph::Edge;
using posegraph::Graph;
using posegraph::Node;

IsotropicWeights SeSyncWeights(const Edge& edge, Dimension dimension) {
  IsotropicWeights w;
  if (dimension == Dimension::kSE2) {
    const Eigen::Matrix2d tt = edge.information2.topLeftCorner<2, 2>();
    w.tau = 2.0 / tt.inverse().trace();
    w.kappa = edge.information2(2, 2);
  } else {
    const Eigen::Matrix3d tt = edge.information3.topLeftCorner<3, 3>();
    const Eigen::Matrix3d rr = edge.information3.bottomRightCorner<3, 3>();
    w.tau = 3.0 / tt.inverse().trace();
    w.kappa = 3.0 / (2.0 * rr.inverse().trace());
  }
  return w;
}

Eigen::MatrixXd EffectiveInformation(const Edge& edge, Dimension dimension) {
  Eigen::MatrixXd omega = dimension == Dimension::kSE2 ? Eigen::MatrixXd(edge.information2)
                                                       : Eigen::MatrixXd(edge.information3);
  if (posegraph::InformationIsPositiveDefinite(omega)) return omega;
  const int t = dimension == Dimension::kSE2 ? 2 : 3;
  const int n = static_cast<int>(omega.rows());
  omega.topRightCorner(t, n - t).setZero();
  omega.bottomLeftCorner(n - t, t).setZero();
  return omega;
}

Eigen::MatrixXd SqrtInformation(const Edge& edge, Dimension dimension) {
  const Eigen::MatrixXd omega = EffectiveInformation(edge, dimension);
  Eigen::LLT<Eigen::MatrixXd> llt(omega);
  return llt.matrixU();
}

Eigen::Matrix3d SqrtInformation2(const Edge& edge) {
  Eigen::Matrix3d omega = edge.information2;
  Eigen::LLT<Eigen::Matrix3d> llt(omega);
  if (llt.info() != Eigen::Success) {  // EffectiveInformation's rule: drop the cross terms
    omega.topRightCorner<2, 1>().setZero();
    omega.bottomLeftCorner<1, 2>().setZero();
    llt.compute(omega);
  }
  return llt.matrixU();
}

Eigen::VectorXd EdgeError(const Graph& graph, const Edge& edge, const Node& from, const Node& to) {
  if (graph.is_se2()) {
    const Pose2 delta = Between(edge.measurement2, Between(from.pose2, to.pose2));
    return Eigen::Vector3d(delta.x, delta.y, NormalizeAngle(delta.yaw));
  }
  const Eigen::Isometry3d delta = edge.measurement3.inverse() * (from.pose3.inverse() * to.pose3);
  Eigen::Quaterniond q(delta.linear());
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  Eigen::Matrix<double, 6, 1> e;
  e << delta.translation(), q.vec();
  return e;
}

double EdgeChi2(const Graph& graph, const Edge& edge, const Node& from, const Node& to) {
  if (graph.is_se2()) {  // the same terms in fixed size (no allocation per edge)
    const Pose2 delta = Between(edge.measurement2, Between(from.pose2, to.pose2));
    const Eigen::Vector3d e(delta.x, delta.y, NormalizeAngle(delta.yaw));
    Eigen::Matrix3d omega = edge.information2;
    if (Eigen::LLT<Eigen::Matrix3d>(omega).info() != Eigen::Success) {
      omega.topRightCorner<2, 1>().setZero();
      omega.bottomLeftCorner<1, 2>().setZero();
    }
    return e.dot(omega * e);
  }
  const Eigen::VectorXd e = EdgeError(graph, edge, from, to);
  return e.dot(EffectiveInformation(edge, graph.dimension) * e);
}

double EdgeSeSync(const Graph& graph, const Edge& edge, const Node& from, const Node& to) {
  const IsotropicWeights w = SeSyncWeights(edge, graph.dimension);
  if (graph.is_se2()) {
    const double dtheta = to.pose2.yaw - from.pose2.yaw - edge.measurement2.yaw;
    const Eigen::Vector2d t = to.pose2.translation() - from.pose2.translation() -
                              Eigen::Rotation2Dd(from.pose2.yaw) * edge.measurement2.translation();
    return w.kappa * 4.0 * (1.0 - std::cos(dtheta)) + w.tau * t.squaredNorm();
  }
  const Eigen::Matrix3d& ri = from.pose3.linear();
  const Eigen::Matrix3d dr = to.pose3.linear() - ri * edge.measurement3.linear();
  const Eigen::Vector3d t =
      to.pose3.translation() - from.pose3.translation() - ri * edge.measurement3.translation();
  return w.kappa * dr.squaredNorm() + w.tau * t.squaredNorm();
}

std::vector<std::pair<size_t, size_t>> EdgeEndpoints(const Graph& graph) {
  std::unordered_map<int64_t, size_t> index;
  index.reserve(graph.nodes.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i) index.emplace(graph.nodes[i].id, i);
  std::vector<std::pair<size_t, size_t>> ends;
  ends.reserve(graph.edges.size());
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    const auto a = index.find(graph.edges[k].from), b = index.find(graph.edges[k].to);
    if (a == index.end() || b == index.end()) {
      throw Error("edge " + std::to_string(k) + " refers to a missing node");
    }
    ends.emplace_back(a->second, b->second);
  }
  return ends;
}

namespace {

template <typename F>
double Sum(const Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
           const std::vector<bool>& mask, F term) {
  double total = 0.0;
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!mask.empty() && !mask[k]) continue;
    total += term(graph, graph.edges[k], graph.nodes[ends[k].first], graph.nodes[ends[k].second]);
  }
  return total;
}

}  // namespace

double Chi2(const Graph& graph, const std::vector<bool>& edge_mask) {
  return Sum(graph, EdgeEndpoints(graph), edge_mask, EdgeChi2);
}

double SeSyncObjective(const Graph& graph, const std::vector<bool>& edge_mask) {
  return Sum(graph, EdgeEndpoints(graph), edge_mask, EdgeSeSync);
}

double Chi2(const Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
            const std::vector<bool>& edge_mask) {
  return Sum(graph, ends, edge_mask, EdgeChi2);
}

double SeSyncObjective(const Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                       const std::vector<bool>& edge_mask) {
  return Sum(graph, ends, edge_mask, EdgeSeSync);
}

}  // namespace strata::posegraph_solver
