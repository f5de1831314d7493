#include "core/posegraph_solver/sesync.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "common/error.h"
#include "core/posegraph_solver/chordal.h"
#include "core/posegraph_solver/riemannian.h"

namespace strata::posegraph_solver {

using posegraph::Graph;

Escape ParseEscape(const std::string& name) {
  if (name == "none") return Escape::kNone;
  if (name == "chordal") return Escape::kChordal;
  if (name == "staircase") return Escape::kStaircase;
  if (name == "auto") return Escape::kAuto;
  throw UsageError("unknown escape '" + name + "' (expected none, chordal, staircase or auto)");
}

const char* Name(Escape escape) {
  switch (escape) {
    case Escape::kNone:
      return "none";
    case Escape::kChordal:
      return "chordal";
    case Escape::kStaircase:
      return "staircase";
    case Escape::kAuto:
      return "auto";
  }
  return "none";
}

namespace {

Eigen::MatrixXd NearestRotation(const Eigen::MatrixXd& m) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::MatrixXd u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(u.cols() - 1) *= -1.0;
  return u * svd.matrixV().transpose();
}

// SE-Sync's rounding of a rank-r point to SO(d)ⁿ: Y = U Σ Wᵀ, R̂ = U_dᵀ Y (in the dn×r layout:
// X U_d), the reflection that gives most blocks a positive determinant, each block projected
// to the nearest rotation.
Eigen::MatrixXd RoundToRotations(const Eigen::MatrixXd& x, int d) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> gram(x.transpose() * x);
  Eigen::MatrixXd xd = x * gram.eigenvectors().rightCols(d);  // the d largest
  const Eigen::Index n = x.rows() / d;
  Eigen::Index positive = 0;
  for (Eigen::Index i = 0; i < n; ++i) positive += xd.middleRows(d * i, d).determinant() > 0;
  if (2 * positive < n) xd.col(d - 1) *= -1.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    xd.middleRows(d * i, d) = NearestRotation(xd.middleRows(d * i, d));
  }
  return xd;
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

SeSyncReport SolveSeSync(Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                         const std::vector<bool>& edge_mask, const SeSyncOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  SeSyncReport report;
  const SeSyncProblem problem(graph, ends, edge_mask);
  Preconditioner preconditioner(problem);
  const int d = problem.d();
  const Eigen::MatrixXd x0 = problem.RotationsOf(graph);
  report.initial_objective = problem.Objective(x0);

  // A trust-region solve to ‖grad F‖ ≤ rel · max(1, F), resumed while F fell enough to tighten
  // the bound (at most 3 runs).
  auto solve = [&](Eigen::MatrixXd start, double rel) {
    RtrResult r;
    double f = problem.Objective(start);
    for (int run = 0; run < 3; ++run) {
      RtrOptions o;
      o.gradient_tolerance = rel * std::max(1.0, f);
      r = MinimizeRtr(problem, preconditioner, start, o);
      report.iterations += r.iterations;
      report.hessian_products += r.hessian_products;
      const bool improved = r.objective < f - 1e-14 * std::abs(f);
      f = r.objective;
      // Met, or a run that could not lower F: the gradient is at its rounding floor.
      if (r.gradient_norm <= rel * std::max(1.0, f) || !improved) break;
      start = r.x;
    }
    return r;
  };
  auto certify = [&](const Eigen::MatrixXd& x, const Eigen::VectorXd& lanczos_start) {
    Certificate c = Certify(problem, x, options.eta, lanczos_start, &preconditioner.Lend());
    report.certificate_seconds += c.seconds;
    report.certificate_cpu_seconds += c.cpu_seconds;
    return c;
  };
  // 1. Precision, at every point certified: a λ_min the gradient can explain tightens the
  // gradient tolerance a thousandfold and resumes the solve (at most twice per point), the
  // Lanczos iteration starting from the last eigenvector.
  double rel = options.relative_gradient_tolerance;
  auto refine = [&](RtrResult& r, Certificate& c) {
    for (int k = 0; k < 2 && !c.certified && std::abs(c.lambda_min) <= 10.0 * r.gradient_norm;
         ++k) {
      rel *= 1e-3;
      ++report.tightenings;
      r = solve(r.x, rel);
      c = certify(r.x, c.eigenvector);
    }
  };

  RtrResult best = solve(x0, rel);
  if (options.certify) {
    report.certificate_computed = true;
    Certificate cert = certify(best.x, Eigen::VectorXd());
    report.first = cert;
    refine(best, cert);
    // 2. Chordal restart.
    const bool chordal = options.escape == Escape::kChordal || options.escape == Escape::kAuto;
    if (!cert.certified && chordal && !options.start_is_chordal) {
      report.escape = "chordal restart";
      Graph restart = graph;
      ChordalInitialize(restart, ends, edge_mask);
      RtrResult r = solve(problem.RotationsOf(restart), rel);
      Certificate c = certify(r.x, Eigen::VectorXd());
      refine(r, c);
      if (c.certified || r.objective < best.objective) {
        best = r;
        cert = c;
      }
    }
    // 3. The Riemannian staircase.
    const bool staircase = options.escape == Escape::kStaircase || options.escape == Escape::kAuto;
    if (!cert.certified && staircase) {
      report.escape = report.escape == "none" ? "staircase" : report.escape + ", staircase";
      RtrResult rr = best;
      Certificate cr = cert;
      bool certified_high = false;
      for (int step = 1; step <= kMaxStaircaseSteps; ++step) {
        const Eigen::MatrixXd& xr = rr.x;
        if (cr.eigenvector.size() != xr.rows() || !(cr.lambda_min < 0.0)) break;
        const Eigen::Index r = xr.cols() + 1;
        Eigen::MatrixXd lifted = Eigen::MatrixXd::Zero(xr.rows(), r);
        lifted.leftCols(r - 1) = xr;
        Eigen::MatrixXd direction = Eigen::MatrixXd::Zero(xr.rows(), r);
        direction.col(r - 1) = cr.eigenvector;
        // Backtracking from a step that moves each block by O(1).
        double alpha = std::sqrt(static_cast<double>(problem.n()));
        bool descended = false;
        Eigen::MatrixXd candidate;
        for (int k = 0; k < 60 && !descended; ++k, alpha *= 0.5) {
          candidate = OrthonormalizeBlocks(lifted + alpha * direction, d);
          descended = problem.Objective(candidate) < rr.objective;
        }
        if (!descended) break;
        rr = solve(candidate, rel);
        report.staircase_rank = static_cast<int>(r);
        cr = certify(rr.x, Eigen::VectorXd());
        refine(rr, cr);
        if (cr.certified) {
          certified_high = true;
          break;
        }
      }
      if (certified_high) {
        // The relaxation's optimum, certified at rank r: its dual bound holds for every
        // rank-d point too (the rank-d feasible set lies inside the rank-r one).
        report.relaxation_certified = true;
        report.relaxation_rank = static_cast<int>(rr.x.cols());
        report.relaxation_objective = rr.objective;
        report.relaxation_lower_bound = cr.lower_bound;
        report.relaxation_x = rr.x;
        RtrResult rp = solve(RoundToRotations(rr.x, d), rel);
        Certificate cp = certify(rp.x, Eigen::VectorXd());
        refine(rp, cp);
        if (cp.certified || rp.objective < best.objective) {
          best = rp;
          cert = cp;
        }
      }
    }
    if (!cert.certified && report.relaxation_certified &&
        report.relaxation_lower_bound > cert.lower_bound) {
      // Not exact (the relaxation's optimum lies below every rank-d point found): the best
      // bound on the poses' suboptimality is the relaxation's.
      cert.lower_bound = report.relaxation_lower_bound;
      cert.duality_gap = cert.objective - cert.lower_bound;
      cert.relative_suboptimality_bound =
          cert.lower_bound > 0.0 ? cert.duality_gap / cert.lower_bound : INFINITY;
    }
    report.limit_reached =
        !cert.certified && report.escape != "none" && !report.relaxation_certified;
    report.certificate = cert;
  }
  problem.WritePoses(best.x, graph);
  report.objective = best.objective;
  report.gradient_norm = best.gradient_norm;
  report.converged = best.converged;
  report.solve_seconds = Seconds(start_time) - report.certificate_seconds;
  return report;
}

void TwistedInitialize(Graph& graph) {
  posegraph::InitializeBySpanningTree(graph);
  const double n = static_cast<double>(graph.nodes.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const double turn = 2.0 * M_PI * static_cast<double>(i) / n;
    if (graph.is_se2()) {
      graph.nodes[i].pose2.yaw = NormalizeAngle(graph.nodes[i].pose2.yaw + turn);
    } else {
      graph.nodes[i].pose3.linear() =
          Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
          graph.nodes[i].pose3.linear();
    }
  }
}

void RandomInitialize(Graph& graph, const std::vector<std::pair<size_t, size_t>>& ends,
                      const std::vector<bool>& edge_mask, unsigned seed) {
  const SeSyncProblem problem(graph, ends, edge_mask);
  const int d = problem.d();
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd x(d * static_cast<Eigen::Index>(problem.n()), d);
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(problem.n()); ++i) {
    if (d == 2) {
      const double yaw = std::atan2(normal(rng), normal(rng));
      x.middleRows(2 * i, 2) = Eigen::Rotation2Dd(yaw).toRotationMatrix().transpose();
    } else {
      const double w = normal(rng), a = normal(rng), b = normal(rng), c = normal(rng);
      x.middleRows(3 * i, 3) =
          Eigen::Quaterniond(w, a, b, c).normalized().toRotationMatrix().transpose();
    }
  }
  problem.WritePoses(x, graph);
}

}  // namespace strata::posegraph_solver
