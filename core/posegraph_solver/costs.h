#pragma once
// The two objectives a pose graph is scored and optimised with, evaluated in double precision.
//
// g2o χ² (maximum likelihood under the given information):
//   χ² = Σ_edges eᵀ Ω e,  e = error of  Z⁻¹ · (X_from⁻¹ · X_to)  (Z the measurement)
//   SE(2): e = (dx, dy, wrap(dθ));  SE(3): e = (dx, dy, dz, qx, qy, qz) of the unit quaternion
//   with w ≥ 0, exactly g2o's EdgeSE2 / EdgeSE3. No factor ½. For an edge whose full information is
//   indefinite (allowed by the format when its diagonal blocks are positive definite, see
//   formats/posegraph/README.md), Ω is that matrix without its translation-rotation cross terms.
//
// SE-Sync objective F (Rosen et al. 2019, header of reference/sesync_optimal_costs.csv):
//   F = Σ_edges κ‖R_to − R_from R̃‖²_F + τ‖t_to − t_from − R_from t̃‖²   (no factor ½)
//   SE(2): τ = 2 / tr((Ω_tt)⁻¹), κ = Ω_θθ;  SE(3): τ = 3 / tr((Ω_tt)⁻¹), κ = 3 / (2 tr((Ω_rr)⁻¹)).
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "formats/posegraph/posegraph.h"

namespace strata::posegraph_solver {

struct IsotropicWeights {
  double kappa = 0.0;  // rotation weight
  double tau = 0.0;    // translation weight
};
IsotropicWeights SeSyncWeights(const posegraph::Edge& edge, posegraph::Dimension dimension);

// Ω used for χ² (3×3 or 6×6): the edge's information, or its block-diagonal part when the full
// matrix is not positive definite.
Eigen::MatrixXd EffectiveInformation(const posegraph::Edge& edge, posegraph::Dimension dimension);
// Upper-triangular U with Uᵀ U = Ω (so eᵀ Ω e = ‖U e‖²): the square-root information residuals
// are weighted with. (Ceres' own example uses the lower factor, which is only right for diagonal
// Ω.)
Eigen::MatrixXd SqrtInformation(const posegraph::Edge& edge, posegraph::Dimension dimension);
// The same for an SE(2) edge, in fixed size (no allocation).
Eigen::Matrix3d SqrtInformation2(const posegraph::Edge& edge);

// Error vector e of one edge under the given node poses (3 or 6 entries).
Eigen::VectorXd EdgeError(const posegraph::Graph& graph, const posegraph::Edge& edge,
                          const posegraph::Node& from, const posegraph::Node& to);

// Per-edge terms and totals. `edge_mask`, when not empty, selects the edges summed.
double EdgeChi2(const posegraph::Graph& graph, const posegraph::Edge& edge,
                const posegraph::Node& from, const posegraph::Node& to);
double EdgeSeSync(const posegraph::Graph& graph, const posegraph::Edge& edge,
                  const posegraph::Node& from, const posegraph::Node& to);
// Index of every edge's endpoints in graph.nodes (Error if an id is missing).
std::vector<std::pair<size_t, size_t>> EdgeEndpoints(const posegraph::Graph& graph);
double Chi2(const posegraph::Graph& graph, const std::vector<bool>& edge_mask = {});
double SeSyncObjective(const posegraph::Graph& graph, const std::vector<bool>& edge_mask = {});
// The same sums with the endpoints already looked up (`ends` = EdgeEndpoints(graph)): the
// solver sums several times per solve, and the id lookup costs as much as an SE(2) sum.
double Chi2(const posegraph::Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
            const std::vector<bool>& edge_mask);
double SeSyncObjective(const posegraph::Graph& graph,
                       const std::vector<std::pair<size_t, size_t>>& ends,
                       const std::vector<bool>& edge_mask);

}  // namespace strata::posegraph_solver
