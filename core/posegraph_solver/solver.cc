#include "core/posegraph_solver/solver.h"

#include <ceres/ceres.h>
#include <ceres/product_manifold.h>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "common/error.h"
#include "core/posegraph_solver/chordal.h"
#include "core/posegraph_solver/costs.h"
#include "core/posegraph_solver/residuals.h"
#include "core/posegraph_solver/sesync.h"

namespace strata::posegraph_solver {

using posegraph::Edge;
using posegraph::Graph;

Objective ParseObjective(const std::string& name) {
  if (name == "chi2") return Objective::kChi2;
  if (name == "sesync") return Objective::kSeSync;
  throw UsageError("unknown objective '" + name + "' (expected chi2 or sesync)");
}
Robust ParseRobust(const std::string& name) {
  if (name == "none") return Robust::kNone;
  if (name == "huber") return Robust::kHuber;
  if (name == "cauchy") return Robust::kCauchy;
  if (name == "dcs") return Robust::kDcs;
  throw UsageError("unknown robust loss '" + name + "' (expected none, huber, cauchy or dcs)");
}
Initialization ParseInitialization(const std::string& name) {
  if (name == "chordal") return Initialization::kChordal;
  if (name == "tree") return Initialization::kSpanningTree;
  if (name == "none") return Initialization::kNone;
  if (name == "random") return Initialization::kRandom;
  if (name == "twisted") return Initialization::kTwisted;
  throw UsageError("unknown initialisation '" + name +
                   "' (expected chordal, tree, random, twisted or none)");
}
const char* Name(Objective o) { return o == Objective::kChi2 ? "chi2" : "sesync"; }
const char* Name(Robust r) {
  switch (r) {
    case Robust::kNone:
      return "none";
    case Robust::kHuber:
      return "huber";
    case Robust::kCauchy:
      return "cauchy";
    case Robust::kDcs:
      return "dcs";
  }
  return "none";
}
const char* Name(Initialization i) {
  switch (i) {
    case Initialization::kChordal:
      return "chordal";
    case Initialization::kSpanningTree:
      return "tree";
    case Initialization::kNone:
      return "none";
    case Initialization::kRandom:
      return "random";
    case Initialization::kTwisted:
      return "twisted";
  }
  return "none";
}

namespace {

// Dynamic covariance scaling (Agarwal et al. 2013) as a loss on s = ‖r‖²: the robust weight
// ρ'(s) = min(1, 2Φ/(Φ+s))² is DCS's scale squared; ρ(s) = s for s ≤ Φ, Φ(3s − Φ)/(s + Φ) beyond.
class DcsLoss final : public ceres::LossFunction {
 public:
  explicit DcsLoss(double phi) : phi_(phi) {}
  void Evaluate(double s, double rho[3]) const override {
    if (s <= phi_) {
      rho[0] = s;
      rho[1] = 1.0;
      rho[2] = 0.0;
      return;
    }
    const double d = s + phi_;
    rho[0] = phi_ * (3.0 * s - phi_) / d;
    rho[1] = 4.0 * phi_ * phi_ / (d * d);
    rho[2] = -8.0 * phi_ * phi_ / (d * d * d);
  }

 private:
  double phi_;
};

std::unique_ptr<ceres::LossFunction> MakeLoss(Robust robust, double scale) {
  switch (robust) {
    case Robust::kNone:
      return nullptr;
    case Robust::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case Robust::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case Robust::kDcs:
      return std::make_unique<DcsLoss>(scale);
  }
  return nullptr;
}

// Progress, and (when `function_tolerance` > 0) the end of a solve one linear solve earlier than
// Ceres' own test. Ceres stops when a step's relative cost decrease |Δf|/f falls to the function
// tolerance, and then keeps the point before that step: the last factorisation only confirms
// convergence (intel: steps of 5.8e-2, 7.7e-5, then 2.6e-9, discarded; 3 sparse Cholesky
// factorisations of which the third is a third of the solve). With r_k the relative decrease of
// accepted step k, the next one is predicted as r_k · (r_k / r_{k-1}) (the rate of the last two
// steps: quadratic convergence predicts less, linear convergence at rate ρ predicts ρ r_k); when
// that is below the tolerance, and the step's decrease was the one the model predicted, the solve
// ends here, at the point Ceres would have kept.
class IterationCallback final : public ceres::IterationCallback {
 public:
  static constexpr double kModelTolerance = 0.05;  // |actual / predicted decrease − 1|
  IterationCallback(Progress* progress, double function_tolerance)
      : progress_(progress), function_tolerance_(function_tolerance) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (progress_ != nullptr) progress_->Update(static_cast<size_t>(summary.iteration));
    if (function_tolerance_ <= 0 || summary.iteration == 0 || !summary.step_is_successful) {
      return ceres::SOLVER_CONTINUE;
    }
    const double before = summary.cost + summary.cost_change;
    if (!(before > 0) || !(summary.cost_change >= 0)) return ceres::SOLVER_CONTINUE;
    const double r = summary.cost_change / before;
    const double previous = previous_;
    previous_ = r;
    // Only where the step did what the quadratic model predicted (Gauss-Newton's regime, where
    // the rate holds): on SE-Sync's F from a chordal start intel's steps reach 1.5–1.8 times the
    // predicted decrease and then converge linearly (rate 0.57), and the prediction would stop
    // 2e-5 above Ceres' optimum.
    const bool model_holds = std::abs(summary.relative_decrease - 1.0) < kModelTolerance;
    if (model_holds && previous > 0 && r < previous && r * (r / previous) < function_tolerance_) {
      predicted_stop_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool predicted_stop() const { return predicted_stop_; }

 private:
  Progress* progress_;
  double function_tolerance_;
  double previous_ = 0.0;  // relative decrease of the last accepted step
  bool predicted_stop_ = false;
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Whether the Cholesky factor of the graph's normal equations is sparse enough for a simplicial
// factorisation (CXSparse) to beat a supernodal one (SuiteSparse with this machine's ATLAS BLAS):
// the node graph's factor under AMD, Σ_j c_j² / Σ_j c_j (c_j its column counts: the flops per
// factor entry, CHOLMOD's own simplicial/supernodal criterion, at the level of pose blocks) below
// 40 (the per-graph measurements behind the switch: bench/results.certify.txt). The column
// counts come from the symbolic analysis alone (elimination tree, Eigen's own SimplicialCholesky
// column count loop, the same AMD ordering), far cheaper than a numeric factorisation.
bool FactorIsSparse(const Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                    const std::vector<bool>& mask) {
  constexpr double kSupernodalSwitch = 40.0;
  const Eigen::Index n = static_cast<Eigen::Index>(graph.nodes.size());
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(n + 2 * ends.size());
  for (Eigen::Index i = 0; i < n; ++i) t.emplace_back(i, i, 1.0);
  for (size_t k = 0; k < ends.size(); ++k) {
    if (!mask.empty() && !mask[k]) continue;
    const auto i = static_cast<Eigen::Index>(ends[k].first);
    const auto j = static_cast<Eigen::Index>(ends[k].second);
    if (i == j) continue;
    t.emplace_back(i, j, 1.0);
    t.emplace_back(j, i, 1.0);
  }
  Eigen::SparseMatrix<double> m(n, n);  // the full symmetric pattern
  m.setFromTriplets(t.begin(), t.end());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> pinv;
  Eigen::AMDOrdering<int>()(m, pinv);
  const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p = pinv.inverse();
  // Upper pattern of P M Pᵀ by column: column k lists the rows i < k.
  std::vector<std::vector<int>> above(n);
  for (Eigen::Index c = 0; c < m.outerSize(); ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(m, c); it; ++it) {
      const int a = p.indices()(it.row()), b = p.indices()(c);
      if (a < b) above[b].push_back(a);
    }
  }
  std::vector<int> parent(n, -1), tag(n, 0), below(n, 0);
  for (int k = 0; k < static_cast<int>(n); ++k) {
    tag[k] = k;
    for (int i : above[k]) {
      for (; tag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        ++below[i];
        tag[i] = k;
      }
    }
  }
  double flops = 0.0, entries = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double c = below[j] + 1.0;  // the diagonal and the entries below it
    flops += c * c;
    entries += c;
  }
  return flops < kSupernodalSwitch * entries;
}

double ObjectiveValue(const Graph& g, const std::vector<std::pair<size_t, size_t>>& ends,
                      Objective o, const std::vector<bool>& mask) {
  return o == Objective::kChi2 ? Chi2(g, ends, mask) : SeSyncObjective(g, ends, mask);
}

// One local Levenberg-Marquardt solve's outcome.
struct LocalResult {
  int iterations = 0;
  bool converged = false;
  std::string termination;
  std::string full_report;  // Ceres' FullReport()
};

// One local Levenberg-Marquardt solve of `objective` over the edges in `edge_mask` (all when
// empty) from the current poses, with `robust` on switchable edges.
LocalResult SolveLocalWithEnds(Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                               Objective objective, Robust robust, double robust_scale,
                               const std::vector<bool>& edge_mask, const SolveOptions& options,
                               Progress* progress) {
  const size_t n = graph.nodes.size();
  const bool se2 = graph.is_se2();
  const int block = se2 ? 3 : 7;
  std::vector<double> params(n * block);
  for (size_t i = 0; i < n; ++i) {
    double* p = &params[i * block];
    if (se2) {
      p[0] = graph.nodes[i].pose2.x;
      p[1] = graph.nodes[i].pose2.y;
      p[2] = graph.nodes[i].pose2.yaw;
    } else {
      const Eigen::Quaterniond q(graph.nodes[i].pose3.linear());
      for (int k = 0; k < 3; ++k) p[k] = graph.nodes[i].pose3.translation()(k);
      p[3] = q.x();
      p[4] = q.y();
      p[5] = q.z();
      p[6] = q.w();
    }
  }
  // The costs are owned here, the analytic SE(2) ones in one array (declared before the problem,
  // so they outlive it): the problem then keeps no per-cost ownership table, and the costs are
  // one allocation instead of one each.
  const bool analytic = se2 && objective == Objective::kChi2;
  const std::unique_ptr<Se2Chi2Analytic[]> se2_costs(
      analytic ? new Se2Chi2Analytic[graph.edges.size()] : nullptr);
  std::vector<std::unique_ptr<ceres::CostFunction>> owned_costs;
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(robust, robust_scale);
  ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold> se3_manifold;
  for (size_t k = 0; k < graph.edges.size(); ++k) {
    if (!edge_mask.empty() && !edge_mask[k]) continue;
    const Edge& e = graph.edges[k];
    double* a = &params[ends[k].first * block];
    double* b = &params[ends[k].second * block];
    ceres::LossFunction* edge_loss = e.switchable ? loss.get() : nullptr;
    ceres::CostFunction* cost = nullptr;
    if (se2) {
      if (objective == Objective::kChi2) {
        se2_costs[k].Set(e.measurement2, SqrtInformation2(e));
        cost = &se2_costs[k];
      } else {
        cost = new ceres::AutoDiffCostFunction<Se2SeSync, 4, 3, 3>(
            new Se2SeSync(e.measurement2, SeSyncWeights(e, graph.dimension)));
      }
    } else {
      if (objective == Objective::kChi2) {
        const Eigen::Matrix<double, 6, 6> u = SqrtInformation(e, graph.dimension);
        cost = new ceres::AutoDiffCostFunction<Se3Chi2, 6, 7, 7>(new Se3Chi2(e.measurement3, u));
      } else {
        cost = new ceres::AutoDiffCostFunction<Se3SeSync, 12, 7, 7>(
            new Se3SeSync(e.measurement3, SeSyncWeights(e, graph.dimension)));
      }
    }
    if (!analytic) owned_costs.emplace_back(cost);
    problem.AddResidualBlock(cost, edge_loss, a, b);
  }
  for (size_t i = 0; i < n; ++i) {
    double* p = &params[i * block];
    if (!problem.HasParameterBlock(p)) continue;
    if (!se2) problem.SetManifold(p, &se3_manifold);
  }
  if (problem.HasParameterBlock(&params[0])) problem.SetParameterBlockConstant(&params[0]);

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
#ifndef CERES_NO_CXSPARSE
  solver_options.sparse_linear_algebra_library_type =
      FactorIsSparse(graph, ends, edge_mask) ? ceres::CX_SPARSE : ceres::SUITE_SPARSE;
#else
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
#endif
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  // Without a robust loss the start is a global initialisation (or the caller's own estimate)
  // near the optimum: a wide first trust region takes (nearly) Gauss-Newton steps at once
  // instead of growing the region from Ceres' 1e4 over several iterations (parking-garage: 23
  // iterations -> 6, city10000: 9 -> 2, same optimum). A step that raises the cost is still
  // rejected and the region shrunk, so this changes the path, not the result.
  if (robust == Robust::kNone) {
    solver_options.initial_trust_region_radius = options.initial_trust_region_radius;
  }
  solver_options.num_threads = 1;  // deterministic for any --threads (solver.h)
  solver_options.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = options.verbose;
  // The predicted stop for the solves that start at a global initialisation (the robust rounds
  // keep Ceres' own test).
  IterationCallback callback(progress, robust == Robust::kNone ? options.function_tolerance : 0.0);
  solver_options.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE || !std::isfinite(summary.final_cost)) {
    throw Error("pose-graph solve failed: " + summary.message);
  }
  for (size_t i = 0; i < n; ++i) {
    const double* p = &params[i * block];
    if (se2) {
      graph.nodes[i].pose2 = {p[0], p[1], NormalizeAngle(p[2])};
    } else {
      Eigen::Quaterniond q(p[6], p[3], p[4], p[5]);
      graph.nodes[i].pose3.linear() = q.normalized().toRotationMatrix();
      graph.nodes[i].pose3.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    }
  }
  LocalResult result;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.converged = summary.termination_type == ceres::CONVERGENCE ||
                     (summary.termination_type == ceres::USER_SUCCESS && callback.predicted_stop());
  result.termination = summary.message;
  result.full_report = summary.FullReport();
  return result;
}

}  // namespace

SolveReport Solve(Graph& graph, const SolveOptions& options, Progress& progress) {
  SolveReport report;
  if (graph.nodes.empty()) throw Error("pose graph has no nodes");
  std::vector<bool> mask;  // all edges
  const auto ends = EdgeEndpoints(graph);
  auto initialise = [&](Initialization init, const std::vector<bool>& m) {
    const auto start = std::chrono::steady_clock::now();
    if (init == Initialization::kChordal) ChordalInitialize(graph, ends, m);
    if (init == Initialization::kSpanningTree) posegraph::InitializeBySpanningTree(graph);
    if (init == Initialization::kRandom) RandomInitialize(graph, ends, m);
    if (init == Initialization::kTwisted) TwistedInitialize(graph);
    report.init_seconds += Seconds(start);
  };
  // The last solve, over the edges `kept`: SE-Sync's F by the Riemannian trust region with its
  // certificate and escape (sesync.h) when F is the objective or a certificate is asked for;
  // with the χ² objective, Levenberg-Marquardt on χ² then starts from that (certified) F optimum.
  auto final_solve = [&](const std::vector<bool>& kept, bool start_is_chordal) {
    const auto start = std::chrono::steady_clock::now();
    // The χ² solve never returns worse than its start (a graph given at its χ² optimum, --init
    // none, stays there): the start is kept when Levenberg-Marquardt from the F optimum ends
    // above it.
    const bool chi2 = options.objective == Objective::kChi2;
    const std::vector<posegraph::Node> start_nodes =
        chi2 && options.certify ? graph.nodes : std::vector<posegraph::Node>{};
    const double start_chi2 = chi2 && options.certify ? Chi2(graph, ends, kept) : 0.0;
    if (options.objective == Objective::kSeSync || options.certify) {
      SeSyncOptions sesync;
      sesync.certify = options.certify;
      sesync.eta = options.certificate_eta;
      sesync.escape = options.escape;
      sesync.start_is_chordal = start_is_chordal;
      report.sesync_report = SolveSeSync(graph, ends, kept, sesync);
      report.certificate_seconds = report.sesync_report.certificate_seconds;
      if (options.objective == Objective::kSeSync) {
        report.iterations += report.sesync_report.iterations;
        report.converged = report.sesync_report.converged;
        report.termination =
            "Riemannian trust region: " + std::to_string(report.sesync_report.iterations) +
            " iterations, " + std::to_string(report.sesync_report.hessian_products) +
            " Hessian products, |grad F| " + std::to_string(report.sesync_report.gradient_norm);
        report.full_report = report.termination;
      }
    }
    if (options.objective == Objective::kChi2) {
      const LocalResult r = SolveLocalWithEnds(graph, ends, Objective::kChi2, Robust::kNone, 1.0,
                                               kept, options, &progress);
      report.iterations += r.iterations;
      report.converged = r.converged;
      report.termination = r.termination;
      report.full_report = r.full_report;
      if (options.certify && Chi2(graph, ends, kept) > start_chi2) graph.nodes = start_nodes;
    }
    report.solve_seconds += Seconds(start) - report.certificate_seconds;
  };
  if (options.robust == Robust::kNone) {
    initialise(options.initialization, mask);
    report.initial_objective = ObjectiveValue(graph, ends, options.objective, mask);
    final_solve(mask, options.initialization == Initialization::kChordal);
    report.kept = mask.empty() ? std::vector<bool>(graph.edges.size(), true) : mask;
  } else {
    // Rounds: solve with the robust loss on all edges; set aside the switchable edges whose
    // robust weight ρ'(s) fell below 1/4; redo the global initialisation on the edges kept;
    // repeat until the set aside is stable (at most kMaxRounds). The first start is the chordal
    // estimate over all edges: false loops bend it, but the loss then pulls the estimate back
    // to the consistent edges, and each round's initialisation no longer sees them.
    constexpr int kMaxRounds = 8;
    constexpr double kRelativeGate = 50.0;
    // χ² gate: the 0.999 quantile of χ² with 3 (SE(2)) or 6 (SE(3)) degrees of freedom.
    const double gate =
        options.outlier_chi2 > 0 ? options.outlier_chi2 : (graph.is_se2() ? 16.27 : 22.46);
    initialise(options.initialization, mask);
    report.initial_objective = ObjectiveValue(graph, ends, options.objective, mask);
    std::vector<bool> kept(graph.edges.size(), true);
    // Default scale: DCS Φ at the gate; Huber/Cauchy at its square root (their scale is a residual
    // norm).
    const double base_scale = options.robust_scale > 0         ? options.robust_scale
                              : options.robust == Robust::kDcs ? gate
                                                               : std::sqrt(gate);
    for (int round = 0; round < kMaxRounds; ++round) {
      // Graduated: the loss scale starts 100 times wider and narrows tenfold per round to the
      // one asked for, so a start bent by false loops does not make true loops look like outliers.
      const double scale = base_scale * std::max(1.0, 100.0 / std::pow(10.0, round));
      const auto start = std::chrono::steady_clock::now();
      // The robust rounds minimise χ² (the loss scale and the gate are in χ² units).
      const LocalResult r = SolveLocalWithEnds(graph, ends, Objective::kChi2, options.robust, scale,
                                               {}, options, &progress);
      report.solve_seconds += Seconds(start);
      report.iterations += r.iterations;
      // The gate is the χ² quantile, or 50 times the median χ² of the loop closures when that
      // is lower: benchmark graphs carry information far from the true noise (intel.g2o's loop
      // closures have a median χ² of 0.016 and a maximum 38 times that), and a false loop that
      // bent a weakly held part of the graph would pass the nominal gate there.
      std::vector<double> chi2(graph.edges.size(), 0.0), loops;
      for (size_t k = 0; k < graph.edges.size(); ++k) {
        if (!graph.edges[k].switchable) continue;
        chi2[k] = EdgeChi2(graph, graph.edges[k], graph.nodes[ends[k].first],
                           graph.nodes[ends[k].second]);
        if (kept[k]) loops.push_back(chi2[k]);
      }
      double round_gate = gate;
      if (!loops.empty()) {
        std::nth_element(loops.begin(), loops.begin() + loops.size() / 2, loops.end());
        round_gate = std::min(gate, kRelativeGate * loops[loops.size() / 2]);
      }
      std::vector<bool> next(graph.edges.size(), true);
      for (size_t k = 0; k < graph.edges.size(); ++k) {
        if (graph.edges[k].switchable && chi2[k] > round_gate) next[k] = false;
      }
      const bool stable = next == kept;
      kept = next;
      if (options.initialization == Initialization::kNone) break;
      if (stable) {
        if (scale == base_scale) break;
        continue;
      }
      initialise(options.initialization, kept);
    }
    report.outliers = static_cast<int>(std::count(kept.begin(), kept.end(), false));
    report.kept = kept;
    // Last: the plain objective over the edges kept, so that a correct classification gives
    // exactly the optimum of the clean graph; its certificate is that of this final
    // (reweighted: 1 kept, 0 set aside) least-squares problem.
    final_solve(kept, false);
  }
  report.chi2 = Chi2(graph, ends, {});
  report.sesync = SeSyncObjective(graph, ends, {});
  report.final_objective = options.objective == Objective::kChi2 ? report.chi2 : report.sesync;
  return report;
}

}  // namespace strata::posegraph_solver
