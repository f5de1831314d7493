#pragma once
// SE-Sync's pipeline on one pose graph: the Riemannian trust region on the rotations (the
// translations eliminated, riemannian.h) from the graph's current poses, then the certificate
// (certificate.h), and when it fails an escape, until certified or a documented limit:
//
//  1. precision: when |λ_min| is within 10‖grad F‖ the certificate cannot tell an imprecise
//     stationary point from a saddle, so the gradient tolerance is tightened a thousandfold and
//     the solve resumed (at most twice per point; at every point certified, the staircase's
//     too);
//  2. chordal restart (escape chordal or auto, when the start was not the chordal estimate):
//     solve again from the chordal relaxation (chordal.h) and certify that;
//  3. the Riemannian staircase (escape staircase or auto): lift X to rank r + 1 with a zero
//     column, step along the certificate's negative eigenvector v (the direction [0 | v] is
//     tangent, has zero gradient and curvature 2λ_min < 0), backtrack until F decreases,
//     solve at rank r + 1 and certify there; at most kMaxStaircaseSteps ranks above d. A
//     certified rank-r point is rounded to SO(d)ⁿ (the top d right singular vectors of Y, the
//     sign that puts most determinants at +1, each block projected to SO(d)), polished at rank d
//     and certified again: the certificate reported is always the rank-d one of the poses
//     written. When that rounded point is not certified, SE-Sync's relaxation is not exact on
//     the graph (its optimum has rank above d and lies below F of the poses): no certificate of
//     global optimality exists, and the relaxation's dual value bounds the poses'
//     suboptimality (SeSyncReport::relaxation_*).
#include <string>
#include <utility>
#include <vector>

#include "core/posegraph_solver/certificate.h"
#include "formats/posegraph/posegraph.h"

namespace strata::posegraph_solver {

enum class Escape { kNone, kChordal, kStaircase, kAuto };
Escape ParseEscape(const std::string& name);  // "none"|"chordal"|"staircase"|"auto"
const char* Name(Escape escape);

inline constexpr int kMaxStaircaseSteps = 5;  // the staircase's limit: rank d + 5

struct SeSyncOptions {
  bool certify = true;  // compute the certificate (and escape when it fails)
  double eta = 1e-6;    // certified when λ_min(S) ≥ −η (SE-Sync's min_eig_num_tol)
  Escape escape = Escape::kAuto;
  bool start_is_chordal = true;  // the start is the chordal estimate (no chordal restart then)
  // ‖grad F‖ ≤ this × max(1, F at the start) ends the trust region.
  double relative_gradient_tolerance = 1e-6;
};

struct SeSyncReport {
  bool certificate_computed = false;
  Certificate certificate;      // of the poses written (rank d)
  Certificate first;            // the first certificate, before any escape
  std::string escape = "none";  // what ended uncertified points: none, chordal restart, staircase
  int staircase_rank = 0;       // highest rank the staircase solved at (0: not used)
  bool limit_reached = false;   // the escape ended at its limit without a certificate
  // The staircase certified a point of the relaxation at rank relaxation_rank > d. When the
  // rank-d point rounded from it is not certified, the relaxation is not exact on this graph:
  // no rank-d certificate exists, and the certificate's lower bound (and with it the duality gap
  // and the relative suboptimality bound) is the relaxation's, which bounds every rank-d point.
  bool relaxation_certified = false;
  int relaxation_rank = 0;
  double relaxation_objective = 0.0;    // F at the certified rank-r point
  double relaxation_lower_bound = 0.0;  // its dual bound: a lower bound on the global optimum
  Eigen::MatrixXd relaxation_x;         // the certified rank-r point (dn×r)
  double initial_objective = 0.0;
  double objective = 0.0;  // F of the poses written
  double gradient_norm = 0.0;
  int iterations = 0;  // trust-region iterations, all solves
  int hessian_products = 0;
  int tightenings = 0;               // gradient-tolerance tightenings (step 1 above)
  bool converged = false;            // the last trust-region solve met a tolerance
  double solve_seconds = 0.0;        // trust-region solves, rounding, preconditioner
  double certificate_seconds = 0.0;  // all certificates
  double certificate_cpu_seconds = 0.0;
};

// Minimises F over the edges in `edge_mask` (all when empty) from the graph's poses, certifies
// and escapes as above, and writes the result into the graph's poses (first node unchanged).
SeSyncReport SolveSeSync(posegraph::Graph& graph,
                         const std::vector<std::pair<size_t, size_t>>& ends,
                         const std::vector<bool>& edge_mask, const SeSyncOptions& options);

// The odometry chain (posegraph::InitializeBySpanningTree) with one full turn about z wound in
// along the node order (node i turned by 2π i / n): a poor start that leaves a long loop twisted,
// the classic spurious local minimum of synchronisation (torus3D: F 1.86 f*), for exercising the
// certificate and its escape.
void TwistedInitialize(posegraph::Graph& graph);

// Uniformly random rotations (fixed seed: deterministic) with their optimal translations: the
// poor start of SE-Sync's experiments and of the local-minimum tests.
void RandomInitialize(posegraph::Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                      const std::vector<bool>& edge_mask, unsigned seed = 1);

}  // namespace strata::posegraph_solver
