#include "core/posegraph_solver/se2_lm.h"

#include <Eigen/Cholesky>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "common/error.h"
#include "core/posegraph_solver/costs.h"

namespace strata::pgo {

using posegraph::Graph;

namespace {

// Ceres' LEVENBERG_MARQUARDT constants (Solver::Options defaults).
constexpr double kMinDiagonal = 1e-6;
constexpr double kMaxDiagonal = 1e32;
constexpr double kMaxRadius = 1e16;
constexpr double kMinRadius = 1e-32;
constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kParameterTolerance = 1e-8;
constexpr double kGradientTolerance = 1e-10;

// Upper U with UᵀU = Ω for the χ² (costs.h: without the translation-rotation cross terms when
// the full matrix is not positive definite), in fixed size.
Eigen::Matrix3d SqrtInformation2(Eigen::Matrix3d omega) {
  Eigen::LLT<Eigen::Matrix3d> llt(omega);
  if (llt.info() != Eigen::Success) {
    omega.topRightCorner<2, 1>().setZero();
    omega.bottomLeftCorner<1, 2>().setZero();
    llt.compute(omega);
  }
  return llt.matrixU();
}

double Wrap(double a) { return a - 2.0 * M_PI * std::floor((a + M_PI) / (2.0 * M_PI)); }

struct Term {
  size_t node_a = 0, node_b = 0;  // indices in graph.nodes
  int var_a = -1, var_b = -1;     // free-variable indices, −1 for the fixed first node
  int slot = -1;                  // off-diagonal block of (var_a, var_b), −1 if one is fixed
  bool a_first = true;            // the slot holds H(var_a, var_b) (else H(var_b, var_a))
  double zx = 0, zy = 0, zt = 0, cz = 1, sz = 0;
  Eigen::Matrix3d u;  // upper square-root information
};

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

class Problem {
 public:
  Problem(const Graph& graph, const std::vector<bool>& mask) {
    const size_t n = graph.nodes.size();
    const auto ends = EdgeEndpoints(graph);
    var_of_node_.assign(n, -1);
    std::vector<char> touched(n, 0);
    for (size_t k = 0; k < graph.edges.size(); ++k) {
      if (!mask.empty() && !mask[k]) continue;
      touched[ends[k].first] = touched[ends[k].second] = 1;
    }
    for (size_t i = 1; i < n; ++i) {
      if (touched[i]) {
        var_of_node_[i] = static_cast<int>(node_of_var_.size());
        node_of_var_.push_back(i);
      }
    }
    const int nv = static_cast<int>(node_of_var_.size());
    std::vector<std::pair<int, int>> pairs;
    for (size_t k = 0; k < graph.edges.size(); ++k) {
      if (!mask.empty() && !mask[k]) continue;
      const auto& e = graph.edges[k];
      Term t;
      t.node_a = ends[k].first;
      t.node_b = ends[k].second;
      t.var_a = var_of_node_[t.node_a];
      t.var_b = var_of_node_[t.node_b];
      t.zx = e.measurement2.x;
      t.zy = e.measurement2.y;
      t.zt = e.measurement2.yaw;
      t.cz = std::cos(t.zt);
      t.sz = std::sin(t.zt);
      t.u = SqrtInformation2(e.information2);
      if (t.var_a >= 0 && t.var_b >= 0) {
        pairs.emplace_back(std::min(t.var_a, t.var_b), std::max(t.var_a, t.var_b));
      }
      terms_.push_back(t);
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    pairs_ = pairs;
    for (Term& t : terms_) {
      if (t.var_a < 0 || t.var_b < 0) continue;
      const std::pair<int, int> key(std::min(t.var_a, t.var_b), std::max(t.var_a, t.var_b));
      t.slot =
          static_cast<int>(std::lower_bound(pairs_.begin(), pairs_.end(), key) - pairs_.begin());
      t.a_first = t.var_a < t.var_b;
    }
    diag_.resize(nv);
    off_.resize(pairs_.size());
    gradient_.resize(3 * nv);

    // Fill-reducing ordering on the node graph, expanded to 3×3 blocks.
    std::vector<Eigen::Triplet<double>> pattern;
    pattern.reserve(nv + 2 * pairs_.size());
    for (int v = 0; v < nv; ++v) pattern.emplace_back(v, v, 1.0);
    for (const auto& [p, q] : pairs_) {
      pattern.emplace_back(p, q, 1.0);
      pattern.emplace_back(q, p, 1.0);
    }
    Eigen::SparseMatrix<double> node_graph(nv, nv);
    node_graph.setFromTriplets(pattern.begin(), pattern.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;
    Eigen::AMDOrdering<int>()(node_graph, order);
    // order.indices()[k] is the variable eliminated k-th; position_[v] the inverse.
    position_.assign(nv, 0);
    for (int k = 0; k < nv; ++k) position_[order.indices()[k]] = k;

    // Upper triangle of H in the permuted order, built column by column; each stored value
    // refers to one entry of a 3×3 block (index into the flat array: diagonal blocks first, then
    // off-diagonal ones, column-major within a block), so a step refills the matrix by one
    // gather. Block column P holds the blocks of the neighbours eliminated before P, then P's own.
    std::vector<std::vector<std::pair<int, int>>> above(nv);  // position -> (neighbour pos, id)
    for (size_t s = 0; s < pairs_.size(); ++s) {
      const int pp = position_[pairs_[s].first], pq = position_[pairs_[s].second];
      // H(first, second) = B: block row min(pp, pq), block column max(pp, pq); the entry (r, c)
      // there is B(r, c) when first is the row, Bᵀ(r, c) = B(c, r) otherwise.
      const int code = 2 * static_cast<int>(s) + (pp < pq ? 0 : 1);
      above[std::max(pp, pq)].emplace_back(std::min(pp, pq), code);
    }
    std::vector<int> var_at(nv);
    for (int v = 0; v < nv; ++v) var_at[position_[v]] = v;
    const Eigen::Index size = 3 * static_cast<Eigen::Index>(nv);
    size_t nonzeros = 0;
    for (int p = 0; p < nv; ++p) {
      std::sort(above[p].begin(), above[p].end());
      nonzeros += 9 * above[p].size() + 6;
    }
    h_.resize(size, size);
    h_.resizeNonZeros(static_cast<Eigen::Index>(nonzeros));
    gather_.resize(nonzeros);
    diagonal_index_.assign(size, 0);
    int* outer = h_.outerIndexPtr();
    int* inner = h_.innerIndexPtr();
    int k = 0;
    for (int p = 0; p < nv; ++p) {
      const int v = var_at[p];
      for (int c = 0; c < 3; ++c) {
        outer[3 * p + c] = k;
        for (const auto& [q, code] : above[p]) {
          const int base = 9 * (nv + code / 2);
          for (int r = 0; r < 3; ++r) {
            inner[k] = 3 * q + r;
            gather_[k++] = (code % 2 == 0) ? base + 3 * c + r : base + 3 * r + c;
          }
        }
        for (int r = 0; r <= c; ++r) {
          if (r == c) diagonal_index_[3 * p + c] = k;
          inner[k] = 3 * p + r;
          gather_[k++] = 9 * v + 3 * c + r;
        }
      }
    }
    outer[size] = k;
    llt_.analyzePattern(h_);
  }

  int variables() const { return static_cast<int>(node_of_var_.size()); }
  int edges() const { return static_cast<int>(terms_.size()); }
  Eigen::Index factor_nonzeros() const { return llt_.matrixL().nestedExpression().nonZeros(); }

  // ½ Σ ‖r‖² at `x` (3 values per node, all nodes).
  double Cost(const std::vector<double>& x) const {
    double cost = 0.0;
    for (const Term& t : terms_) {
      Vec3 r;
      Residual(t, x, &r, nullptr, nullptr);
      cost += r.squaredNorm();
    }
    return 0.5 * cost;
  }

  // Cost, JᵀJ blocks and gradient Jᵀr at `x`.
  double Linearize(const std::vector<double>& x) {
    for (Mat3& m : diag_) m.setZero();
    for (Mat3& m : off_) m.setZero();
    gradient_.setZero();
    double cost = 0.0;
    Mat3 ja, jb;
    Vec3 r;
    for (const Term& t : terms_) {
      Residual(t, x, &r, &ja, &jb);
      cost += r.squaredNorm();
      if (t.var_a >= 0) {
        diag_[t.var_a].noalias() += ja.transpose() * ja;
        gradient_.segment<3>(3 * t.var_a).noalias() += ja.transpose() * r;
      }
      if (t.var_b >= 0) {
        diag_[t.var_b].noalias() += jb.transpose() * jb;
        gradient_.segment<3>(3 * t.var_b).noalias() += jb.transpose() * r;
      }
      if (t.slot >= 0) {
        if (t.a_first) {
          off_[t.slot].noalias() += ja.transpose() * jb;
        } else {
          off_[t.slot].noalias() += jb.transpose() * ja;
        }
      }
    }
    return 0.5 * cost;
  }

  const Eigen::VectorXd& gradient() const { return gradient_; }

  // Solves (JᵀJ + diag(JᵀJ)/μ) δ = −g (the diagonal clamped to [1e-6, 1e32]); false when the
  // factorisation fails.
  bool Step(double radius, Eigen::VectorXd* step) {
    double* values = h_.valuePtr();
    const int nv = variables();
    for (size_t k = 0; k < gather_.size(); ++k) {
      const int id = gather_[k];
      const int block = id / 9, within = id % 9;
      const Mat3& m = block < nv ? diag_[block] : off_[block - nv];
      values[k] = m.data()[within];
    }
    for (int s = 0; s < 3 * nv; ++s) {
      double& d = values[diagonal_index_[s]];
      d += std::clamp(d, kMinDiagonal, kMaxDiagonal) / radius;
    }
    llt_.factorize(h_);
    if (llt_.info() != Eigen::Success) return false;
    Eigen::VectorXd rhs(3 * nv);
    for (int v = 0; v < nv; ++v) {
      rhs.segment<3>(3 * position_[v]) = -gradient_.segment<3>(3 * v);
    }
    const Eigen::VectorXd solution = llt_.solve(rhs);
    if (llt_.info() != Eigen::Success || !solution.allFinite()) return false;
    step->resize(3 * nv);
    for (int v = 0; v < nv; ++v) {
      step->segment<3>(3 * v) = solution.segment<3>(3 * position_[v]);
    }
    return true;
  }

  // The model's cost decrease for `step`: −(gᵀδ + ½ δᵀ JᵀJ δ).
  double ModelDecrease(const Eigen::VectorXd& step) const {
    double quadratic = 0.0;
    for (size_t v = 0; v < diag_.size(); ++v) {
      const Vec3 d = step.segment<3>(3 * v);
      quadratic += d.dot(diag_[v] * d);
    }
    for (size_t s = 0; s < pairs_.size(); ++s) {
      quadratic +=
          2.0 *
          step.segment<3>(3 * pairs_[s].first).dot(off_[s] * step.segment<3>(3 * pairs_[s].second));
    }
    return -(gradient_.dot(step) + 0.5 * quadratic);
  }

  void Apply(const Eigen::VectorXd& step, const std::vector<double>& x,
             std::vector<double>* out) const {
    *out = x;
    for (size_t v = 0; v < node_of_var_.size(); ++v) {
      for (int k = 0; k < 3; ++k) (*out)[3 * node_of_var_[v] + k] += step[3 * v + k];
    }
  }

  double Norm(const std::vector<double>& x) const {
    double s = 0.0;
    for (size_t i : node_of_var_) {
      for (int k = 0; k < 3; ++k) s += x[3 * i + k] * x[3 * i + k];
    }
    return std::sqrt(s);
  }

 private:
  static void Residual(const Term& t, const std::vector<double>& x, Vec3* r, Mat3* ja, Mat3* jb) {
    const double* a = &x[3 * t.node_a];
    const double* b = &x[3 * t.node_b];
    const double c = std::cos(a[2]), s = std::sin(a[2]);
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double lx = c * dx + s * dy, ly = -s * dx + c * dy;
    const double ex = lx - t.zx, ey = ly - t.zy;
    const Vec3 e(t.cz * ex + t.sz * ey, -t.sz * ex + t.cz * ey, Wrap(b[2] - a[2] - t.zt));
    *r = t.u * e;
    if (ja == nullptr) return;
    // ∂l/∂(x_a, y_a, θ_a) = [[−c, −s, l_y], [s, −c, −l_x]]; ∂l/∂(x_b, y_b) = R_aᵀ; e_xy = R_zᵀ(l −
    // t_z).
    const double r00 = t.cz * c - t.sz * s, r01 = t.cz * s + t.sz * c;  // R_zᵀ R_aᵀ
    const double r10 = -t.sz * c - t.cz * s, r11 = -t.sz * s + t.cz * c;
    Mat3 ea, eb;
    ea << -r00, -r01, t.cz * ly - t.sz * lx,  //
        -r10, -r11, -t.sz * ly - t.cz * lx,   //
        0.0, 0.0, -1.0;
    eb << r00, r01, 0.0,  //
        r10, r11, 0.0,    //
        0.0, 0.0, 1.0;
    ja->noalias() = t.u * ea;
    jb->noalias() = t.u * eb;
  }

  std::vector<int> var_of_node_;
  std::vector<size_t> node_of_var_;
  std::vector<Term> terms_;
  std::vector<std::pair<int, int>> pairs_;
  std::vector<Mat3> diag_, off_;
  Eigen::VectorXd gradient_;
  std::vector<int> position_;
  Eigen::SparseMatrix<double> h_;
  std::vector<int> gather_;
  std::vector<int> diagonal_index_;
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>> llt_;
};

std::string Format(const char* fmt, double a, double b) {
  char buffer[200];
  std::snprintf(buffer, sizeof buffer, fmt, a, b);
  return buffer;
}

}  // namespace

LocalResult SolveSe2Chi2(Graph& graph, const std::vector<bool>& edge_mask,
                         const SolveOptions& options, Progress* progress) {
  if (!graph.is_se2()) throw Error("SolveSe2Chi2: the graph is not SE(2)");
  LocalResult result;
  const size_t n = graph.nodes.size();
  std::vector<double> x(3 * n);
  for (size_t i = 0; i < n; ++i) {
    x[3 * i] = graph.nodes[i].pose2.x;
    x[3 * i + 1] = graph.nodes[i].pose2.y;
    x[3 * i + 2] = graph.nodes[i].pose2.yaw;
  }
  Problem problem(graph, edge_mask);
  const double initial_cost = problem.Cost(x);
  result.converged = problem.variables() == 0;
  result.termination = "CONVERGENCE (no free variables)";
  double cost = initial_cost;
  if (problem.variables() > 0) cost = problem.Linearize(x);
  double radius = options.initial_trust_region_radius;
  double decrease_factor = 2.0;
  int iteration = 0;
  Eigen::VectorXd step;
  std::vector<double> candidate;
  if (options.verbose)
    std::printf("iter  cost  cost_change  |gradient|  |step|  tr_ratio  tr_radius\n");
  while (!result.converged) {
    if (problem.gradient().lpNorm<Eigen::Infinity>() <= kGradientTolerance) {
      result.converged = true;
      result.termination = Format("CONVERGENCE (Gradient tolerance reached. |g| %.6e <= %.6e)",
                                  problem.gradient().lpNorm<Eigen::Infinity>(), kGradientTolerance);
      break;
    }
    if (iteration >= options.max_iterations) {
      result.termination =
          Format("NO_CONVERGENCE (maximum iterations %.0f reached, cost %.6e)", iteration, cost);
      break;
    }
    if (radius < kMinRadius) {
      result.converged = true;
      result.termination = Format("CONVERGENCE (Minimum trust region radius reached. %.6e <= %.6e)",
                                  radius, kMinRadius);
      break;
    }
    if (!problem.Step(radius, &step)) {
      ++iteration;
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      continue;
    }
    const double x_norm = problem.Norm(x);
    if (step.norm() <= kParameterTolerance * (x_norm + kParameterTolerance)) {
      result.converged = true;
      result.termination = Format(
          "CONVERGENCE (Parameter tolerance reached. |step| %.6e, |x| %.6e)", step.norm(), x_norm);
      break;
    }
    problem.Apply(step, x, &candidate);
    const double candidate_cost = problem.Cost(candidate);
    const double change = cost - candidate_cost;
    if (std::isfinite(candidate_cost) && std::fabs(change) <= options.function_tolerance * cost) {
      // Converged: keep the last step when it lowered the cost.
      if (change > 0) {
        x = candidate;
        cost = candidate_cost;
      }
      result.converged = true;
      result.termination =
          Format("CONVERGENCE (Function tolerance reached. |cost_change|/cost: %.6e <= %.6e)",
                 std::fabs(change) / std::max(cost, 1e-300), options.function_tolerance);
      break;
    }
    ++iteration;
    const double model = problem.ModelDecrease(step);
    const double ratio = std::isfinite(candidate_cost) && model > 0 ? change / model : -1.0;
    if (options.verbose) {
      std::printf("%4d %.6e %.2e %.2e %.2e %.2e %.2e\n", iteration, candidate_cost, change,
                  problem.gradient().lpNorm<Eigen::Infinity>(), step.norm(), ratio, radius);
    }
    if (ratio > kMinRelativeDecrease) {
      x.swap(candidate);
      cost = problem.Linearize(x);
      const double t = 2.0 * ratio - 1.0;
      radius = std::min(kMaxRadius, radius / std::max(1.0 / 3.0, 1.0 - t * t * t));
      decrease_factor = 2.0;
    } else {
      radius /= decrease_factor;
      decrease_factor *= 2.0;
    }
    if (progress != nullptr) progress->Update(static_cast<size_t>(iteration));
  }
  if (!std::isfinite(cost)) throw Error("pose-graph solve failed: the cost is not finite");
  for (size_t i = 0; i < n; ++i) {
    graph.nodes[i].pose2 = {x[3 * i], x[3 * i + 1], NormalizeAngle(x[3 * i + 2])};
  }
  result.iterations = iteration;
  char report[400];
  std::snprintf(report, sizeof report,
                "SE(2) sparse Levenberg-Marquardt (se2_lm.h)\n"
                "variables %d nodes x 3, residual blocks %d, Cholesky factor nonzeros %lld\n"
                "cost initial %.6e final %.6e (1/2 chi2), iterations %d\n"
                "termination %s\n",
                problem.variables(), problem.edges(),
                static_cast<long long>(problem.factor_nonzeros()), initial_cost, cost, iteration,
                result.termination.c_str());
  result.full_report = report;
  return result;
}

}  // namespace strata::pgo
