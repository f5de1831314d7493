#pragma once
// A dedicated sparse Levenberg-Marquardt for the g2o χ² of an SE(2) pose graph without a robust
// loss: the solve every SE(2) graph ends with (solver.h). It minimises the same objective from the
// same start as the Ceres solve in solver.cc, with the same trust-region rules (Ceres'
// LEVENBERG_MARQUARDT: D = √diag(JᵀJ) clamped to [1e-6, 1e32], radius μ grown by
// 1/max(1/3, 1 − (2ρ − 1)³) on success and shrunk by v = 2, 4, 8… on failure, a step accepted when
// its gain ratio ρ exceeds 1e-3, stop when |Δcost|/cost ≤ function_tolerance or the step is below
// 1e-8 (|x| + 1e-8)), but without Ceres' general machinery:
//
//   - analytic 3×3 Jacobians of r = U e (U upper, UᵀU = Ω), e = (R_zᵀ(R_aᵀ(t_b − t_a) − t_z),
//     wrap(θ_b − θ_a − θ_z)):
//       ∂e_xy/∂t_a = −R_zᵀR_aᵀ, ∂e_xy/∂t_b = R_zᵀR_aᵀ, ∂e_xy/∂θ_a = R_zᵀ (l_y, −l_x) with
//       l = R_aᵀ(t_b − t_a); ∂e_θ/∂θ_a = −1, ∂e_θ/∂θ_b = 1;
//   - JᵀJ accumulated straight into 3×3 blocks, scattered into a fixed compressed lower triangle;
//   - one fill-reducing ordering (approximate minimum degree) computed on the node graph (n − 1
//     nodes, not 3(n − 1) scalars) and expanded to the 3×3 blocks, one symbolic analysis, then a
//     numeric simplicial Cholesky (Eigen SimplicialLLT) per step.
// The first node is held fixed; nodes no kept edge touches keep their pose. Single-threaded and
// deterministic.
#include <vector>

#include "core/posegraph_solver/solver.h"
#include "formats/posegraph/posegraph.h"

namespace strata::pgo {

// Optimises the SE(2) poses of `graph` in place over the edges in `edge_mask` (all when empty).
// Uses options.max_iterations, function_tolerance, initial_trust_region_radius, verbose. Throws
// Error when the graph is not SE(2) or the factorisation fails numerically.
LocalResult SolveSe2Chi2(posegraph::Graph& graph, const std::vector<bool>& edge_mask,
                         const SolveOptions& options, Progress* progress);

}  // namespace strata::pgo
