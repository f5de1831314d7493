#include "core/posegraph_solver/certificate.h"

#include <Spectra/SymEigsShiftSolver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "common/cpu_time.h"

namespace strata::posegraph_solver {

namespace {

constexpr Eigen::Index kLanczosVectors = 6;

// (S − σI)⁻¹ as a Spectra operator: K(Λ + σI) [z; y] = [0; x] (sesync_problem.h), the
// factorisation done before the solver is built (set_shift only records the shift).
class ShiftInvertOp {
 public:
  using Scalar = double;
  ShiftInvertOp(const SparseCholesky& cholesky, Eigen::Index translations, Eigen::Index size,
                int* products)
      : cholesky_(cholesky), translations_(translations), size_(size), products_(products) {}
  Eigen::Index rows() const { return size_; }
  Eigen::Index cols() const { return size_; }
  void set_shift(const Scalar&) {}
  void perform_op(const Scalar* x_in, Scalar* y_out) const {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(translations_ + size_);
    b.tail(size_) = Eigen::Map<const Eigen::VectorXd>(x_in, size_);
    Eigen::Map<Eigen::VectorXd>(y_out, size_) = cholesky_.Solve(b).bottomRows(size_);
    ++*products_;
  }

 private:
  const SparseCholesky& cholesky_;
  Eigen::Index translations_, size_;
  int* products_;
};

}  // namespace

Certificate Certify(const SeSyncProblem& problem, const Eigen::MatrixXd& x, double eta,
                    const Eigen::VectorXd& lanczos_start, SparseCholesky* factor) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  const int d = problem.d();
  Certificate c;
  c.eta = eta;
  c.rank = static_cast<int>(x.cols());
  const SeSyncProblem::Evaluation at = problem.Evaluate(x);
  c.objective = at.f;
  const Eigen::MatrixXd lambda = LagrangeBlocks(x, at.qx, d);
  const Eigen::Index size = x.rows();
  const Eigen::Index translations = static_cast<Eigen::Index>(problem.n() - 1);

  // The largest shift σ ≤ −η at which S − σI is positive definite.
  // K's symbolic analysis is the problem's, shared with the preconditioner's factorisation.
  std::optional<SparseCholesky> own;
  if (factor == nullptr) {
    factor = &own.emplace(SparseCholesky::CopyAnalysis(problem.AugmentedAnalysis()));
  }
  SparseCholesky& cholesky = *factor;
  double sigma = -eta;
  const double floor = -10.0 * std::max(problem.SpectralBound(), 1.0);
  for (;;) {
    const Eigen::SparseMatrix<double> k = problem.Augmented(lambda, sigma);
    ++c.factorizations;
    if (cholesky.Factorize(k)) break;
    if (sigma < floor) {  // cannot happen for a finite S (|λ| ≤ the Gershgorin bound of Q + Λ)
      c.lambda_min = sigma;
      c.lambda_converged = false;
      break;
    }
    sigma *= 10.0;
  }
  c.certified = sigma == -eta && c.lambda_converged;

  if (c.lambda_converged) {
    ShiftInvertOp op(cholesky, translations, size, &c.products);
    // Few Lanczos vectors: in (S − σI)⁻¹ the wanted eigenvalue 1/(λ_min − σ) stands far from
    // the rest (certified: σ = −η puts it near 1/η = 1e6, the next ones near 1/λ_{d+1}), so
    // the Ritz value converges in a few products; implicit restarts cover the other cases.
    // More than d of them: at a critical point S X ≈ 0, a d-fold cluster at the top (3 vectors
    // in 3D did not converge in 1000 products; 5 took 9, 6 take 7, 20 took 21).
    const Eigen::Index ncv = std::min<Eigen::Index>(size, kLanczosVectors);
    Spectra::SymEigsShiftSolver<ShiftInvertOp> eigs(op, 1, ncv, sigma);
    if (lanczos_start.size() == size && lanczos_start.norm() > 0.0) {
      eigs.init(lanczos_start.data());
    } else {
      eigs.init();
    }
    eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-10, Spectra::SortRule::SmallestAlge);
    if (eigs.info() == Spectra::CompInfo::Successful) {
      c.lambda_min = eigs.eigenvalues()(0);
      c.eigenvector = eigs.eigenvectors().col(0);
      c.eigenvector.normalize();
    } else {
      c.lambda_converged = false;
      c.lambda_min = sigma;  // what the factorisation proves: λ_min > σ
    }
  }
  const double dn = static_cast<double>(size);
  c.duality_gap = dn * std::max(-c.lambda_min, 0.0);
  c.lower_bound = c.objective - c.duality_gap;
  c.relative_suboptimality_bound =
      c.lower_bound > 0.0 ? c.duality_gap / c.lower_bound : (c.duality_gap > 0.0 ? INFINITY : 0.0);
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.cpu_seconds = ProcessCpuSeconds() - cpu_start;
  return c;
}

}  // namespace strata::posegraph_solver
