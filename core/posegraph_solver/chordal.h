#pragma once
// Chordal relaxation (Carlone et al., "Initialization techniques for 3D SLAM", ICRA 2015; the
// initialiser SE-Sync and GTSAM use): a global initial guess that does not depend on odometry.
//
// 1. Rotations: with R_anchor = I, minimise Σ κ‖R_j − R_i R̃_ij‖²_F over unconstrained d×d matrices.
//    Row r of R_j equals row r of R_i times R̃_ij, i.e. y_j = R̃ᵀ y_i for y = (row r)ᵀ: the d rows
//    decouple into one sparse symmetric positive-definite system (size d(n−1)) with d right-hand
//    sides, solved by a sparse Cholesky (Eigen SimplicialLDLT). Each solution is projected to SO(d)
//    (SVD, determinant fixed).
// 2. Translations: with the rotations fixed, Σ τ‖t_j − t_i − R_i t̃_ij‖² is linear least squares in
//    the t's: a weighted graph Laplacian with d right-hand sides.
// κ, τ are SE-Sync's isotropic weights (costs.h). The anchor is the first node; the result is
// moved so the anchor keeps its input pose.
#include <utility>
#include <vector>

#include "formats/posegraph/posegraph.h"

namespace strata::posegraph_solver {

// Overwrites every node pose with the chordal estimate. Only edges with `edge_mask[k]` (all when
// empty) are used. Throws Error if those edges do not connect every node to the first one.
void ChordalInitialize(posegraph::Graph& graph, const std::vector<bool>& edge_mask = {});
// The same with the edges' endpoints already looked up (`ends` = EdgeEndpoints(graph), costs.h).
void ChordalInitialize(posegraph::Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                       const std::vector<bool>& edge_mask);

}  // namespace strata::posegraph_solver
