#include "core/posegraph_solver/certificate.h"

#include <Spectra/SymEigsShiftSolver.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/cpu_time.h"

namespace strata::posegraph_solver {

namespace {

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

Certificate Certify(const SeSyncProblem& problem, const Eigen::MatrixXd& x, double eta) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  const int d = problem.d();
  Certificate c;
  c.eta = eta;
  c.rank = static_cast<int>(x.cols());
  const Eigen::MatrixXd qx = problem.QProduct(x);
  c.objective = problem.Objective(x, qx);
  const Eigen::MatrixXd lambda = LagrangeBlocks(x, qx, d);
  const Eigen::Index size = x.rows();
  const Eigen::Index translations = static_cast<Eigen::Index>(problem.n() - 1);

  // The largest shift σ ≤ −η at which S − σI is positive definite.
  SparseCholesky cholesky(problem.supernodal());
  double sigma = -eta;
  bool analysed = false;
  const double floor = -10.0 * std::max(problem.SpectralBound(), 1.0);
  for (;;) {
    const Eigen::SparseMatrix<double> k = problem.Augmented(lambda, sigma);
    if (!analysed) {
      cholesky.Analyze(k);
      analysed = true;
    }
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
    const Eigen::Index ncv = std::min<Eigen::Index>(size, 20);
    Spectra::SymEigsShiftSolver<ShiftInvertOp> eigs(op, 1, ncv, sigma);
    eigs.init();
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
