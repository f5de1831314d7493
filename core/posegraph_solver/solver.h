#pragma once
// Pose-graph optimisation with Ceres, SE(2) and SE(3), for two objectives (costs.h): the g2o χ²
// (maximum likelihood) and SE-Sync's isotropic chordal objective F. A global initialisation
// (chordal relaxation, chordal.h) makes the local solver reach the global optimum on the standard
// benchmarks from any odometry; a robust mode survives false loop closures.
#include <string>
#include <vector>

#include "common/progress.h"
#include "core/posegraph_solver/sesync.h"
#include "formats/posegraph/posegraph.h"
#include "types/pose2.h"

namespace strata::posegraph_solver {

enum class Objective { kChi2, kSeSync };
enum class Robust { kNone, kHuber, kCauchy, kDcs };
enum class Initialization { kChordal, kSpanningTree, kNone, kRandom, kTwisted };

// Parses "chi2"|"sesync", "none"|"huber"|"cauchy"|"dcs",
// "chordal"|"tree"|"random"|"twisted"|"none"; UsageError otherwise.
Objective ParseObjective(const std::string& name);
Robust ParseRobust(const std::string& name);
Initialization ParseInitialization(const std::string& name);
const char* Name(Objective objective);
const char* Name(Robust robust);
const char* Name(Initialization initialization);

struct SolveOptions {
  Objective objective = Objective::kChi2;                    // what is minimised
  Initialization initialization = Initialization::kChordal;  // start of the local solver
  // Robust loss on switchable edges (loop closures); odometry-like edges stay quadratic. With a
  // robust loss the solve runs in rounds: solve with the loss on all edges, set aside the
  // switchable edges whose χ² exceeds `outlier_chi2`, redo the initialisation on the edges kept,
  // until the set aside no longer changes (at most 6 rounds); then a last solve of the plain
  // objective over the edges kept.
  Robust robust = Robust::kNone;
  // Huber/Cauchy: residual norm (√χ²) scale; DCS: Φ in χ² units. 0 = automatic: Φ = the χ²
  // gate below, Huber/Cauchy √gate. The rounds start 100 times wider and narrow tenfold per round.
  double robust_scale = 0.0;
  // χ² above which a switchable edge is set aside; 0 = the 0.999 quantile of χ² with 3 (SE(2))
  // or 6 (SE(3)) degrees of freedom (16.27, 22.46).
  double outlier_chi2 = 0.0;
  int max_iterations = 100;  // Levenberg-Marquardt iteration cap per round
  // Relative cost decrease that ends a solve. Near the optimum LM converges linearly on F
  // (rate ≈ 0.7 on sphere2500), so the gap left is a few times this: far below 0.1 %. A solve
  // without a robust loss also ends when the next step's decrease, predicted from the last two,
  // is below it (and the last step matched its quadratic model): the point Ceres would keep.
  double function_tolerance = 1e-6;
  // Levenberg-Marquardt's first trust region for the solves without a robust loss (their start
  // is the global initialisation); the robust rounds keep Ceres' default (1e4).
  double initial_trust_region_radius = 1e12;
  // Accepted for the stages' --threads, but every solve runs on one thread: Ceres' parallel
  // evaluation sums costs and gradients in a thread-dependent order, which changed robust SE(3)
  // results in the last bits between 1 and 2 threads (parking-garage, sphere2500 --robust dcs),
  // for no gain on the pipeline's graphs (bench/results.certify.txt).
  int threads = 1;
  bool verbose = false;  // print Ceres' per-iteration lines
  // SE-Sync's certificate of the last solve (sesync.h). F is always minimised by the Riemannian
  // trust region; with certify, its optimum over the final edges is certified (escaping
  // uncertified points as `escape` allows), and with the χ² objective the χ² solve starts from
  // that certified F optimum: the certificate is of the SE-Sync problem on the same edges, χ²
  // itself (anisotropic, quaternion errors) has none.
  bool certify = true;
  Escape escape = Escape::kAuto;
  double certificate_eta = 1e-6;  // certified when λ_min(S) ≥ −η
};

struct SolveReport {
  double initial_objective = 0.0;    // the chosen objective at the start of the local solve
  double final_objective = 0.0;      // … at the end (χ² or F, the full sum, no factor ½)
  double chi2 = 0.0;                 // g2o χ² of the solution
  double sesync = 0.0;               // SE-Sync F of the solution
  int iterations = 0;                // Levenberg-Marquardt iterations, all rounds
  double init_seconds = 0.0;         // wall time of the initialisation
  double solve_seconds = 0.0;        // wall time of the local solves (without the certificate)
  double certificate_seconds = 0.0;  // wall time of the certificates (and their escapes' solves
                                     // are in solve_seconds)
  int outliers = 0;                  // edges set aside by the robust mode
  std::vector<bool> kept;            // per edge: in the last solve (false: set aside)
  // Ceres reported convergence in the last round, or the solve ended where the next step's
  // predicted relative decrease was below function_tolerance (solver.cc, IterationCallback)
  bool converged = false;
  std::string termination;     // Ceres' message for the last round
  std::string full_report;     // Ceres' FullReport() of the last round
  SeSyncReport sesync_report;  // the F solve and its certificate (certificate_computed)
};

// Optimises the node poses of `graph` in place. The first node is held fixed. Throws Error when
// the graph is not connected or the solver fails numerically.
SolveReport Solve(posegraph::Graph& graph, const SolveOptions& options, Progress& progress);

}  // namespace strata::posegraph_solver
