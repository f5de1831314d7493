#pragma once
// strata-optimize: pose-graph optimisation as a library call (main.cc only adapts argv).
//
//   strata-optimize GRAPH --out DIR [--objective chi2|sesync] [--robust none|huber|cauchy|dcs]
//                   [--init chordal|tree|none] [--robust-scale S] [--max-iterations N]
//
// GRAPH is a strata.posegraph folder (or its manifest.json, or a .pgr file) or any g2o (.g2o) or
// TORO (.graph, .toro) file. DIR receives:
//   graph.g2o        the optimised graph in g2o (same ids, a VERTEX line for every node)
//   graph.pgr        the same in our format, so DIR is itself a strata.posegraph folder
//   trajectory.tum   node poses with their stamps as SE(3) (z = 0 for SE(2)), when every node
//                    has a stamp (formats/trajectory)
//   solve.json       format "strata.optimize_report" v1: objective values before and after, χ²,
//                    SE-Sync F, iterations, outliers (no times: the file is deterministic)
//   certificate.json format "strata.certificate" v2 (unless --no-certify): SE-Sync's dual
//                    certificate of the final problem (core/posegraph_solver/certificate.h):
//                    certified, λ_min, η, duality gap, relative suboptimality bound, the escape
//                    taken; its time goes to resources.json (certificate_s), as the file is
//                    deterministic
//   manifest.json    written last
#include <filesystem>
#include <string>

#include "common/options.h"
#include "common/progress.h"
#include "core/posegraph_solver/solver.h"
#include "formats/posegraph/posegraph.h"

namespace strata::optimize {

inline constexpr const char* kReportFormat = "strata.optimize_report";
inline constexpr int kReportVersion = 1;
inline constexpr const char* kCertificateFormat = "strata.certificate";
inline constexpr int kCertificateVersion = 2;

struct Options {
  std::filesystem::path graph;     // input pose graph (folder, .pgr, .g2o, .graph)
  std::filesystem::path out;       // output folder; its manifest is written last
  std::string objective = "chi2";  // chi2 (g2o maximum likelihood) or sesync (SE-Sync's F)
  std::string robust = "none";     // loss on loop closures: none, huber, cauchy, dcs
  double robust_scale = 0.0;       // Huber/Cauchy scale (√χ²); DCS Φ (χ²); 0 = automatic
  std::string init = "chordal";  // chordal, tree (odometry chain), random, twisted, none (as given)
  int max_iterations = 100;      // Levenberg-Marquardt iteration cap per round
  double function_tolerance = 1e-6;  // relative cost decrease that ends the solve
  int threads = 1;      // accepted; the solve runs on one thread (posegraph_solver::SolveOptions)
  bool certify = true;  // SE-Sync's certificate of the result (certificate.json)
  std::string escape = "auto";    // when uncertified: none, chordal, staircase, auto (both)
  double certificate_eta = 1e-6;  // certified when λ_min(S) ≥ −η
};

struct Result {
  posegraph::Graph graph;                // the optimised graph
  posegraph_solver::SolveReport report;  // costs, iterations, timings
  double input_chi2 = 0.0;               // χ² of the graph as read (its own initial poses)
  double input_sesync = 0.0;             // F of the graph as read
};

// Every option but --threads with its flag, help and manifest key (threads is the Tool's flag:
// outputs do not depend on it, and the manifest must not either).
const cli::OptionTable<Options>& OptionTable();

// One line on the certificate of `report` (certified or not, λ_min, η, bounds, escape; `chi2`:
// the objective was χ², refined from the certified F optimum) and the warning alone, for stderr
// and the manifest.
std::string CertificateVerdict(const posegraph_solver::SolveReport& report, bool chi2);
std::string CertificateWarning(const posegraph_solver::SolveReport& report);

// Reads, optimises and writes. Throws Error (bad input, solver failure) or UsageError (bad
// option values) before anything is written to DIR.
Result Run(const Options& options, Progress& progress);

}  // namespace strata::optimize
