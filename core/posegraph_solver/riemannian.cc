#include "core/posegraph_solver/riemannian.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"

namespace strata::posegraph_solver {

namespace {

double Inner(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a.array() * b.array()).sum();
}

}  // namespace

Preconditioner::Preconditioner(const SeSyncProblem& problem)
    : problem_(problem),
      // SE-Sync's regularised Cholesky: Q + λI with condition number at most 1e6.
      k_(problem.Augmented(Eigen::MatrixXd(), -std::max(problem.SpectralBound() * 1e-6, 1e-12))),
      cholesky_(SparseCholesky::CopyAnalysis(problem.AugmentedAnalysis())) {
  Factorize();
}

void Preconditioner::Factorize() const {
  if (!cholesky_.Factorize(k_)) throw Error("SE-Sync preconditioner: factorisation failed");
  factorized_ = true;
}

SparseCholesky& Preconditioner::Lend() {
  factorized_ = false;
  return cholesky_;
}

Eigen::MatrixXd Preconditioner::Apply(const Eigen::MatrixXd& z) const {
  if (!factorized_) Factorize();
  const Eigen::Index m = static_cast<Eigen::Index>(problem_.n() - 1);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(m + z.rows(), z.cols());
  b.bottomRows(z.rows()) = z;
  return cholesky_.Solve(b).bottomRows(z.rows());
}

Eigen::MatrixXd OrthonormalizeBlocks(const Eigen::MatrixXd& x, int d) {
  Eigen::MatrixXd out = x;
  const Eigen::Index n = x.rows() / d;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < d; ++k) {
      auto row = out.row(d * i + k);
      for (int j = 0; j < k; ++j) row -= row.dot(out.row(d * i + j)) * out.row(d * i + j);
      row /= row.norm();
    }
  }
  return out;
}

Eigen::MatrixXd RiemannianGradient(const Eigen::MatrixXd& x, const Eigen::MatrixXd& qx, int d) {
  return 2.0 * (qx - BlockDiagonalProduct(LagrangeBlocks(x, qx, d), x, d));
}

RtrResult MinimizeRtr(const SeSyncProblem& problem, const Preconditioner& preconditioner,
                      const Eigen::MatrixXd& start, const RtrOptions& options) {
  const int d = problem.d();
  RtrResult result;
  Eigen::MatrixXd x = start;
  SeSyncProblem::Evaluation at = problem.Evaluate(x);
  Eigen::MatrixXd qx = std::move(at.qx);
  double f = at.f;
  Eigen::MatrixXd lambda = LagrangeBlocks(x, qx, d);
  Eigen::MatrixXd grad = 2.0 * (qx - BlockDiagonalProduct(lambda, x, d));
  auto hessian = [&](const Eigen::MatrixXd& xi) {
    ++result.hessian_products;
    return ProjectTangent(x, 2.0 * (problem.QProduct(xi) - BlockDiagonalProduct(lambda, xi, d)), d);
  };
  auto precondition = [&](const Eigen::MatrixXd& g) {
    return ProjectTangent(x, preconditioner.Apply(g), d);
  };
  double grad_norm = grad.norm();
  // The first radius admits the preconditioned gradient step (about twice the Newton step, since
  // the preconditioner approximates (Hess/2)⁻¹) in the trust region's P⁻¹-norm.
  double radius = std::sqrt(std::max(Inner(grad, precondition(grad)), 1e-300));
  const double max_radius = 1e4 * radius;
  constexpr double kKappa = 0.1, kTheta = 0.5;  // inner stop: ‖r‖ ≤ ‖r₀‖ min(κ, ‖r₀‖^θ)
  int iteration = 0;
  for (; iteration < options.max_iterations; ++iteration) {
    if (grad_norm <= options.gradient_tolerance) {
      result.converged = true;
      break;
    }
    // Steihaug-Toint truncated CG on the model m(η) = f + ⟨g, η⟩ + ½⟨η, Hη⟩, ‖η‖_{P⁻¹} ≤ radius.
    Eigen::MatrixXd eta = Eigen::MatrixXd::Zero(x.rows(), x.cols());
    Eigen::MatrixXd h_eta = eta;
    Eigen::MatrixXd r = grad;
    Eigen::MatrixXd z = precondition(r);
    Eigen::MatrixXd delta = -z;
    double rz = Inner(r, z);
    const double r0 = grad_norm;
    double e_pe = 0.0, e_pd = 0.0, d_pd = rz;
    bool boundary = false;
    for (int inner = 0; inner < options.max_inner; ++inner) {
      const Eigen::MatrixXd h_delta = hessian(delta);
      const double curvature = Inner(delta, h_delta);
      const double alpha = rz / curvature;
      const double e_pe_next = e_pe + 2.0 * alpha * e_pd + alpha * alpha * d_pd;
      if (curvature <= 0.0 || e_pe_next >= radius * radius) {
        const double tau =
            (-e_pd + std::sqrt(e_pd * e_pd + d_pd * (radius * radius - e_pe))) / d_pd;
        eta += tau * delta;
        h_eta += tau * h_delta;
        boundary = true;
        break;
      }
      e_pe = e_pe_next;
      eta += alpha * delta;
      h_eta += alpha * h_delta;
      r += alpha * h_delta;
      const double r_norm = r.norm();
      if (r_norm <= r0 * std::min(kKappa, std::pow(r0, kTheta))) break;
      z = precondition(r);
      const double rz_next = Inner(r, z);
      const double beta = rz_next / rz;
      rz = rz_next;
      delta = -z + beta * delta;
      e_pd = beta * (e_pd + alpha * d_pd);
      d_pd = rz + beta * beta * d_pd;
    }
    const double model_decrease = -(Inner(grad, eta) + 0.5 * Inner(eta, h_eta));
    // A model that predicts a decrease at the level of F's rounding error: nothing left to gain.
    if (model_decrease <= 1e-14 * std::max(1.0, std::abs(f))) {
      result.converged = true;
      break;
    }
    const Eigen::MatrixXd candidate = OrthonormalizeBlocks(x + eta, d);
    SeSyncProblem::Evaluation at_candidate = problem.Evaluate(candidate);
    const double f_candidate = at_candidate.f;
    // Regularised ratio (as Manopt's): near the optimum both decreases are at rounding level.
    const double reg = 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(f));
    const double rho = (f - f_candidate + reg) / (model_decrease + reg);
    if (rho < 0.25) {
      // A quarter of the step that failed, when that is inside the region: shrinking the region
      // alone would give the same interior CG step again until the region reached it.
      radius = 0.25 * (boundary ? radius : std::min(radius, std::sqrt(e_pe)));
    } else if (rho > 0.75 && boundary) {
      radius = std::min(2.0 * radius, max_radius);
    }
    if (rho > 0.1 && model_decrease > 0.0) {
      const double decrease = f - f_candidate;
      x = candidate;
      qx = std::move(at_candidate.qx);
      f = f_candidate;
      lambda = LagrangeBlocks(x, qx, d);
      grad = 2.0 * (qx - BlockDiagonalProduct(lambda, x, d));
      grad_norm = grad.norm();
      if (decrease >= 0.0 && decrease <= options.relative_decrease_tolerance * std::abs(f)) {
        result.converged = true;
        ++iteration;
        break;
      }
    }
    if (radius < 1e-14 * max_radius) {  // no step the model trusts: as close as it gets
      result.converged = true;
      ++iteration;
      break;
    }
  }
  result.x = std::move(x);
  result.objective = f;
  result.gradient_norm = grad_norm;
  result.iterations = iteration;
  return result;
}

}  // namespace strata::posegraph_solver
