#pragma once
// Variance component estimation (Förstner 1979; Koch, "Parameter Estimation and Hypothesis
// Testing in Linear Models", 1999, §3.6) over the fused SE(2) graph: each sensor's edges carry
// information from their own front end's noise model (the laser fit's curvature times a beam
// correlation factor, the wheel odometry model, the RGB-D fit's), and those models are scaled by
// guesses that hold for one sensor alone, not against each other. One scale per group of edges
// sharing a model is estimated from the graph's own residuals, so that each group's χ² at the
// solution equals its redundancy:
//
//   σ²_k = χ²_k / r_k,  r_k = n_k − tr(N⁻¹ N_k),  Ω_e ← Ω_e / σ²_k for e in group k,
//
// χ²_k = Σ_{e∈k} eᵀ Ω_e e at the least-squares solution, n_k the group's residual count (3 per
// edge), N = Σ_k N_k the normal matrix (Jᵀ Ω J of every edge, the first node held fixed) and
// N_k its part from group k; r_k is the share of the redundancy the group holds. Iterated (a
// solve, then new scales) until every σ²_k is within `tolerance` of 1. The traces come from the
// sparse Cholesky factor L of N: tr(N⁻¹ N_k) = Σ_{e∈k} ‖L⁻¹ P Jᵀ_e Uᵀ_e‖²_F (U_e the edge's
// square-root information).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "formats/posegraph/posegraph.h"

namespace strata::merge {

struct VarianceOptions {
  int max_iterations = 10;      // solve + estimate rounds at most
  double tolerance = 0.02;      // converged when every |σ²_k − 1| is below this
  int min_edges = 10;           // a group with fewer edges keeps its scale (too few residuals)
  double min_redundancy = 0.1;  // ... and one whose redundancy share r_k / n_k falls below
};

// Two components per group: [0] the translation rows of the whitened residual U e, [1] its
// rotation row.
struct VarianceGroup {
  std::string name;
  int edges = 0;
  double scale_translation = 1.0;  // factors on the whitened residual's rows (squared)
  double scale_rotation = 1.0;
  Eigen::Vector2d chi2 = Eigen::Vector2d::Zero();        // at the last solution
  Eigen::Vector2d redundancy = Eigen::Vector2d::Zero();  // r_k at the last solution
  bool estimated[2] = {false, false};  // false: too few edges or too little redundancy (1)
};

struct VarianceResult {
  std::vector<VarianceGroup> groups;
  int iterations = 0;
  bool converged = false;
};

// Estimates a scale per group over the edges with use[k] (the others, loops set aside, are left
// out of the solve) and applies it to the information of every edge of the group in `graph`
// (group_of[k] indexes `names`; -1: no group, left as it is, never used); the poses become those
// of the last solve. Throws Error when the graph of the edges used is not connected.
VarianceResult EstimateVarianceComponents(posegraph::Graph& graph, const std::vector<int>& group_of,
                                          const std::vector<bool>& use,
                                          const std::vector<std::string>& names,
                                          const VarianceOptions& options);

}  // namespace strata::merge
