#include "stages/loopclose/visual/visual_loopclose.h"

#include "types/skew.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "common/cpu_time.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/visual/rigid.h"

namespace strata::loopclose::visual {
namespace fs = std::filesystem;
namespace {

// Same name and version as the laser loop closer's audit (stages/loopclose/loopclose.h).
constexpr const char* kAuditFormat = "strata.loop_audit";
constexpr int kAuditVersion = 1;

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buffer[200];
  std::snprintf(buffer, sizeof buffer, fmt, a, b, c);
  return buffer;
}

void CheckOptions(const Options& o) {
  if (o.recent < 0) throw UsageError("--recent must be >= 0");
  if (o.joined_window < 0) throw UsageError("--joined-window must be >= 0");
  if (!(o.threshold_h > 0) || o.threshold_h >= 1)
    throw UsageError("--threshold-h must be in (0, 1)");
  if (!(o.virtual_place_prior > 0) || o.virtual_place_prior >= 1)
    throw UsageError("--virtual-place-prior must be in (0, 1)");
  if (o.prediction_lc.size() < 2) throw UsageError("--prediction-lc needs at least 2 values");
  for (double v : o.prediction_lc) {
    if (!(v >= 0) || v > 1) throw UsageError("--prediction-lc values must be in [0, 1]");
  }
  if (!(o.prediction_lc[0] < 1)) throw UsageError("--prediction-lc: the first value must be < 1");
  if (o.likelihood != "tfidf" && o.likelihood != "l1")
    throw UsageError("--likelihood must be tfidf or l1");
  if (o.min_inliers < 4) throw UsageError("--min-inliers must be at least 4");
  if (o.threads < 1) throw UsageError("--threads must be >= 1");
  if (o.vocabulary.tree_min_words < 0) throw UsageError("--word-tree-min-words must be >= 0");
  if (o.vocabulary.tree_branching < 2) throw UsageError("--word-tree-branching must be >= 2");
  if (o.vocabulary.tree_leaf_words < 1) throw UsageError("--word-tree-leaf-words must be >= 1");
  if (o.vocabulary.tree_checks < 1) throw UsageError("--word-tree-checks must be >= 1");
}

posegraph::Matrix6d Information(const std::vector<Eigen::Vector3d>& to_points, double sigma,
                                double scale) {
  posegraph::Matrix6d h = posegraph::Matrix6d::Zero();
  Eigen::Matrix<double, 3, 6> j;
  for (const auto& p : to_points) {
    j.leftCols<3>().setIdentity();
    j.rightCols<3>() = -Skew(p);
    h += j.transpose() * j;
  }
  h *= scale / (sigma * sigma);
  Eigen::Matrix<double, 6, 1> d;
  d << 1, 1, 1, 2, 2, 2;
  h = d.asDiagonal() * h * d.asDiagonal();
  return 0.5 * (h + h.transpose());
}

// Geometric verification of query t against hypothesis i. Fills the candidate; returns the
// inlier points of the query in its own frame (for the information) when accepted.
std::vector<Eigen::Vector3d> Verify(const features::Keyframe& t, const features::Keyframe& i,
                                    const features::Intrinsics& k, const Options& o, Candidate* c) {
  c->verified = true;
  const auto matches = strata::visual::MatchDescriptors(t.descriptors, i.descriptors, o.descriptor);
  std::vector<std::pair<int, int>> both, t_only, i_only;  // (query index, match index)
  for (const auto& m : matches) {
    const bool vt = t.valid[m.query], vi = i.valid[m.train];
    if (vt && vi) both.emplace_back(m.query, m.train);
    if (!vt && vi) i_only.emplace_back(m.query, m.train);
    if (vt && !vi) t_only.emplace_back(m.query, m.train);
  }
  std::vector<Eigen::Vector3d> inlier_points;
  if (static_cast<int>(both.size()) >= o.min_inliers) {
    c->method = "3d-3d";
    c->matches = static_cast<int>(both.size());
    std::vector<Eigen::Vector3d> b, a;
    for (const auto& [q, m] : both) {
      b.push_back(t.points[q].cast<double>());
      a.push_back(i.points[m].cast<double>());
    }
    strata::visual::RansacOptions ro;
    ro.inlier_threshold_m = o.inlier_threshold_m;
    ro.max_iterations = o.ransac_iterations;
    ro.min_inliers = o.min_inliers;
    ro.seed = o.seed ^ (static_cast<uint64_t>(t.node_id) * 0x9e3779b97f4a7c15ULL +
                        static_cast<uint64_t>(i.node_id));
    const auto fit = strata::visual::RansacRigid(b, a, ro);
    c->inliers = static_cast<int>(fit.inliers.size());
    if (!fit.success) {
      c->reason = "refused: 3D-3D RANSAC found " + std::to_string(c->inliers) + " inliers of " +
                  std::to_string(c->matches) + ", fewer than I = " + std::to_string(o.min_inliers);
      return {};
    }
    c->match_from_query = fit.a_from_b;
    for (int idx : fit.inliers) inlier_points.push_back(b[idx]);
    c->accepted = true;
    c->reason = "accepted: loop probability " + Format("%.3f", c->loop_probability) +
                " >= H, 3D-3D RANSAC " + std::to_string(c->inliers) + " inliers of " +
                std::to_string(c->matches) + " >= I, rmse " + Format("%.4f m", fit.rmse_m);
    return inlier_points;
  }
  // 3D-2D: the side with depth gives the object points, the other its pixels.
  const bool i_has_3d = i_only.size() >= t_only.size();
  const auto& pairs = i_has_3d ? i_only : t_only;
  if (static_cast<int>(pairs.size() + both.size()) < o.min_inliers) {
    c->matches = static_cast<int>(pairs.size() + both.size());
    c->reason =
        "refused: " + std::to_string(c->matches) +
        " descriptor matches with depth on one side at least, fewer than I = " +
        std::to_string(o.min_inliers) +
        (matches.size() >= static_cast<size_t>(o.min_inliers) ? " (the rest lack depth)" : "");
    return {};
  }
  c->method = "3d-2d";
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  auto add = [&](int q, int m) {
    const features::Keyframe& with = i_has_3d ? i : t;
    const features::Keyframe& without = i_has_3d ? t : i;
    const int wi = i_has_3d ? m : q, wo = i_has_3d ? q : m;
    const auto& p = with.points[wi];
    object.emplace_back(p.x(), p.y(), p.z());
    image.emplace_back(without.keypoints[wo].x, without.keypoints[wo].y);
  };
  for (const auto& [q, m] : pairs) add(q, m);
  for (const auto& [q, m] : both) add(q, m);
  c->matches = static_cast<int>(object.size());
  const cv::Matx33d camera(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  cv::setRNGSeed(static_cast<int>(o.seed));
  const bool ok = cv::solvePnPRansac(object, image, camera, cv::noArray(), rvec, tvec, false,
                                     o.ransac_iterations, static_cast<float>(o.reprojection_px),
                                     0.999, inliers, cv::SOLVEPNP_EPNP);
  c->inliers = static_cast<int>(inliers.size());
  if (!ok || c->inliers < o.min_inliers) {
    c->reason = "refused: 3D-2D PnP RANSAC found " + std::to_string(c->inliers) + " inliers of " +
                std::to_string(c->matches) + ", fewer than I = " + std::to_string(o.min_inliers);
    return {};
  }
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d rm;
  cv::cv2eigen(r, rm);
  Eigen::Isometry3d without_from_with = Eigen::Isometry3d::Identity();
  without_from_with.linear() = rm;
  without_from_with.translation() << tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2);
  c->match_from_query = i_has_3d ? without_from_with.inverse() : without_from_with;
  const Eigen::Isometry3d query_from_match = c->match_from_query.inverse();
  for (int idx : inliers) {
    const Eigen::Vector3d p(object[idx].x, object[idx].y, object[idx].z);
    inlier_points.push_back(i_has_3d ? query_from_match * p : p);
  }
  c->accepted = true;
  c->reason = "accepted: loop probability " + Format("%.3f", c->loop_probability) +
              " >= H, 3D-2D PnP RANSAC " + std::to_string(c->inliers) + " inliers of " +
              std::to_string(c->matches) + " >= I";
  return inlier_points;
}

// Adds the process CPU time since the last call to *into.
class Stopwatch {
 public:
  void Lap(double* into) {
    const double now = ProcessCpuSeconds();
    *into += now - last_;
    last_ = now;
  }

 private:
  double last_ = ProcessCpuSeconds();
};

}  // namespace

std::vector<double> PredictLoopPrior(const std::vector<double>& previous, int n, const Options& o) {
  const std::vector<double>& lc = o.prediction_lc;
  double total = 0, epsilon = lc[0];
  for (double v : lc) {
    total += v;
    epsilon = std::min(epsilon, v);
  }
  const int margins = static_cast<int>(lc.size()) - 1;  // lc[1 + m]: neighbours at margin m
  std::vector<double> prior(n + 1, 0.0);
  // From "no loop": it stays with the virtual-place prior, the rest spreads over the hypotheses.
  prior[0] += o.virtual_place_prior * previous[0];
  for (int i = 0; i < n; ++i) prior[1 + i] += (1 - o.virtual_place_prior) / n * previous[0];
  const double max_norm = 1 - lc[0];
  for (int j = 0; j + 1 < static_cast<int>(previous.size()) && j < n; ++j) {
    const double pj = previous[1 + j];
    if (pj == 0) continue;
    // The neighbours of j that are hypotheses get their margin's value (both sides); what the
    // missing ones would have had goes to j itself.
    const int lo = std::max(0, j - margins + 1), hi = std::min(n - 1, j + margins - 1);
    double added = 0;
    for (int i = lo; i <= hi; ++i) added += lc[1 + std::abs(i - j)];
    double self = 0;
    if (added < total - lc[0]) {
      self = total - lc[0] - added;
      added = total - lc[0];
    }
    // A model summing to less than 1 spreads the rest over every other hypothesis.
    const double other = total < 1 && n > 0 ? (1 - total) / n : 0.0;
    const int others = n - (hi - lo + 1);
    added += other * others;
    double scale = 1;
    if (added < max_norm - 1e-4 || added > max_norm + 1e-4) scale = max_norm / added;
    auto value = [&](double v) {
      v *= scale;
      return scale != 1 && v < epsilon ? 0.0 : v;
    };
    for (int i = lo; i <= hi; ++i) {
      prior[1 + i] += value(lc[1 + std::abs(i - j)] + (i == j ? self : 0.0)) * pj;
    }
    if (others > 0 && other > 0) {
      const double v = value(other) * pj;
      for (int i = 0; i < n; ++i) {
        if (i < lo || i > hi) prior[1 + i] += v;
      }
    }
    prior[0] += lc[0] * pj;
  }
  return prior;
}

posegraph::Graph KeyframeNodes(const features::FeatureFile& file) {
  posegraph::Graph g;
  g.dimension = posegraph::Dimension::kSE3;
  for (const auto& k : file.keyframes) {
    posegraph::Node n;
    n.id = k.node_id;
    n.stamp = k.stamp;
    g.nodes.push_back(n);
  }
  return g;
}

posegraph::Graph ChainGraph(const features::FeatureFile& file) {
  posegraph::Graph g = KeyframeNodes(file);
  for (size_t k = 1; k < g.nodes.size(); ++k) {
    posegraph::Edge e;
    e.from = g.nodes[k - 1].id;
    e.to = g.nodes[k].id;
    e.kind = posegraph::EdgeKind::kVisual;
    g.edges.push_back(e);
  }
  return g;
}

Result DetectLoops(const features::FeatureFile& file, posegraph::Graph graph,
                   const Eigen::Isometry3d& base_from_camera, const Options& o) {
  CheckOptions(o);
  Result result;
  strata::visual::Vocabulary vocabulary(o.vocabulary);
  const auto& kfs = file.keyframes;
  // Posterior of the previous step: [0] = no loop, [1 + i] = hypothesis i (index into kfs).
  std::vector<double> previous;
  // Pairs the input graph already joins (the front end's window): no loop edge duplicates them.
  std::set<std::pair<int64_t, int64_t>> joined;
  for (const posegraph::Edge& e : graph.edges) {
    joined.insert({std::min(e.from, e.to), std::max(e.from, e.to)});
  }
  const Eigen::Isometry3d camera_from_base = base_from_camera.inverse();
  const bool tfidf = o.likelihood == "tfidf";
  // Candidates that reach the geometric check: index in result.candidates, keyframes t and i.
  struct Check {
    size_t candidate, query, match;
  };
  std::vector<Check> checks;
  Progress progress =
      o.progress ? Progress("strata-loopclose", "keyframes", kfs.size()) : Progress::Silent();
  Timings& time = result.timings;
  Stopwatch watch;
  for (size_t t = 0; t < kfs.size(); ++t) {
    const std::vector<int> words = vocabulary.Quantize(kfs[t].descriptors, true, o.threads);
    watch.Lap(&time.quantize_s);
    const int n_hyp = static_cast<int>(t) - o.recent;  // hypotheses: keyframes 0 .. n_hyp-1
    if (n_hyp > 0) {
      // Raw likelihood of every hypothesis (images 0 .. t-1 are stored, by index).
      const auto scores = tfidf ? vocabulary.TfIdfLikelihood(words) : vocabulary.Score(words);
      watch.Lap(&time.score_s);
      std::vector<double> s(n_hyp);
      for (int i = 0; i < n_hyp; ++i) s[i] = scores[i].second;
      // RTAB-Map's adjustLikelihood: mean and sample standard deviation of the non-zero
      // scores (its uVariance divides by n - 1).
      double mean = 0, var = 0, max = 0;
      int nonzero = 0;
      for (double v : s) {
        if (v > 0) {
          mean += v;
          ++nonzero;
        }
        max = std::max(max, v);
      }
      if (nonzero > 0) mean /= nonzero;
      for (double v : s) {
        if (v > 0) var += (v - mean) * (v - mean);
      }
      const double sd = nonzero > 1 ? std::sqrt(var / (nonzero - 1)) : 0.0;
      constexpr double kEpsilon = 1e-4;
      // Likelihood (Rtabmap/VirtualPlaceLikelihoodRatio 0): a hypothesis scoring above
      // mean + std gets (s - std + eps) / mean, every other one 1; "no loop" gets mean / std + 1
      // when some hypothesis scored at all, else 2.
      std::vector<double> likelihood(n_hyp + 1, 1.0);
      for (int i = 0; i < n_hyp; ++i) {
        if (mean > 0 && s[i] > mean + sd) likelihood[1 + i] = (s[i] - (sd - kEpsilon)) / mean;
      }
      likelihood[0] = sd > kEpsilon && max > 0 ? mean / sd + 1.0 : 2.0;
      // First step: a uniform posterior (RTAB-Map's updatePosterior starts every location at 1).
      if (previous.empty()) previous.assign(n_hyp + 1, 1.0 / (n_hyp + 1));
      std::vector<double> posterior = PredictLoopPrior(previous, n_hyp, o);
      double total = 0;
      for (int i = 0; i <= n_hyp; ++i) {
        posterior[i] *= likelihood[i];
        total += posterior[i];
      }
      if (total > 0) {
        for (double& p : posterior) p /= total;
      }
      int best = -1;
      for (int i = 0; i < n_hyp; ++i) {
        if (best < 0 || posterior[1 + i] > posterior[1 + best]) best = i;
      }
      Candidate c;
      c.query = kfs[t].node_id;
      c.no_loop = posterior[0];
      // RTAB-Map's hypothesis: the most probable loop, valued by the sum of the loop
      // probabilities (1 - p(no loop)), which is what must reach H.
      c.loop_probability = 1.0 - c.no_loop;
      if (best >= 0) {
        c.match = kfs[best].node_id;
        c.score = s[best];
        c.posterior = posterior[1 + best];
      }
      const bool evidence = best >= 0 && mean > 0 && s[best] > mean + sd;
      if (best < 0 || c.loop_probability < o.threshold_h) {
        c.reason = "no candidate: loop probability " + Format("%.3f", c.loop_probability) +
                   " < H = " + Format("%.3f", o.threshold_h);
      } else if (!evidence) {
        c.reason = "no candidate: loop probability " + Format("%.3f", c.loop_probability) +
                   " >= H from the prior alone (score of the best hypothesis not above mean + "
                   "std of the hypotheses)";
      } else if (joined.count({c.match, c.query})) {
        c.reason = "no candidate: loop probability " + Format("%.3f", c.loop_probability) +
                   " >= H, but the front end already joins these keyframes";
      } else if (static_cast<int>(t) - best <= o.joined_window) {
        c.reason = "no candidate: loop probability " + Format("%.3f", c.loop_probability) +
                   " >= H, but the keyframes are " + std::to_string(static_cast<int>(t) - best) +
                   " apart, joined by the pair window (" + std::to_string(o.joined_window) + ")";
      } else {
        checks.push_back({result.candidates.size(), t, static_cast<size_t>(best)});
      }
      result.candidates.push_back(c);
      previous = std::move(posterior);
      watch.Lap(&time.filter_s);
    }
    vocabulary.AddImage(static_cast<int>(t), words);
    watch.Lap(&time.score_s);
    progress.Update(t + 1);
  }
  progress.Finish();
  result.words = vocabulary.word_count();
  // The geometric checks, independent of each other and of the filter, then their loops in
  // keyframe order.
  std::vector<std::vector<Eigen::Vector3d>> inlier_points(checks.size());
  ParallelFor(checks.size(), o.threads, [&](size_t k) {
    const Check& check = checks[k];
    inlier_points[k] = Verify(kfs[check.query], kfs[check.match], file.intrinsics, o,
                              &result.candidates[check.candidate]);
  });
  watch.Lap(&time.verify_s);
  for (size_t k = 0; k < checks.size(); ++k) {
    const Candidate& c = result.candidates[checks[k].candidate];
    if (!c.accepted) continue;
    posegraph::Edge e;
    e.from = c.match;
    e.to = c.query;
    e.kind = posegraph::EdgeKind::kLoop;
    e.switchable = true;
    e.measurement3 = base_from_camera * c.match_from_query * camera_from_base;
    const double sigma = c.method == "3d-3d" ? o.inlier_threshold_m : o.loop_sigma_m;
    e.information3 = strata::visual::InformationToBase(
        Information(inlier_points[k], sigma, o.information_scale), base_from_camera);
    if (graph.IndexOf(e.from) < 0 || graph.IndexOf(e.to) < 0) {
      throw Error("loop " + std::to_string(e.from) + " -> " + std::to_string(e.to) +
                  ": node missing from the input graph (graph and features disagree)");
    }
    graph.edges.push_back(e);
    ++result.accepted;
  }
  result.graph = std::move(graph);
  return result;
}

Result Run(const Options& o) {
  CheckOptions(o);
  Manifest in;
  const features::FeatureFile file = features::ReadExtractFolder(o.features, &in);
  const Eigen::Isometry3d base_from_camera =
      features::BaseFromCamera(in, o.features / "manifest.json");
  posegraph::Graph graph =
      o.graph.empty() ? KeyframeNodes(file) : posegraph::ReadGraphFolder(o.graph);
  if (graph.is_se2()) {
    throw ErrorInFile(o.graph,
                      "the visual loop closer needs an SE(3) graph (strata-match --sensor visual)");
  }
  Result result = DetectLoops(file, std::move(graph), base_from_camera, o);
  EnsureWritableDirectory(o.out);
  Json candidates = Json::array();
  for (const Candidate& c : result.candidates) {
    Json j = {{"query", c.query},      {"match", c.match},
              {"score", c.score},      {"posterior", c.posterior},
              {"no_loop", c.no_loop},  {"loop_probability", c.loop_probability},
              {"verified", c.verified}};
    if (c.verified) {
      j["method"] = c.method;
      j["matches"] = c.matches;
      j["inliers"] = c.inliers;
    }
    j["accepted"] = c.accepted;
    j["reason"] = c.reason;
    candidates.push_back(std::move(j));
  }
  WriteJsonFile(o.out / "loops.json", Json{{"format", kAuditFormat},
                                           {"version", kAuditVersion},
                                           {"sensor", "visual"},
                                           {"candidates_total", result.candidates.size()},
                                           {"accepted", result.accepted},
                                           {"threshold_h", o.threshold_h},
                                           {"min_inliers", o.min_inliers},
                                           {"candidates", std::move(candidates)}});
  Manifest m;
  m.tool = "strata-loopclose";
  m.tool_version = kVersion;
  if (!o.graph.empty()) m.AddInput(o.out, ManifestDir(o.graph) / "manifest.json", "graph");
  m.AddInput(o.out, o.features / "manifest.json", "features");
  m.options = {{"sensor", "visual"},
               {"front_end", !o.graph.empty()},
               {"radius_bits", o.vocabulary.radius_bits},
               {"word_ratio", o.vocabulary.ratio},
               {"word_tree_min_words", o.vocabulary.tree_min_words},
               {"word_tree_branching", o.vocabulary.tree_branching},
               {"word_tree_leaf_words", o.vocabulary.tree_leaf_words},
               {"word_tree_checks", o.vocabulary.tree_checks},
               {"recent", o.recent},
               {"joined_window", o.joined_window},
               {"threshold_h", o.threshold_h},
               {"virtual_place_prior", o.virtual_place_prior},
               {"prediction_lc", o.prediction_lc},
               {"likelihood", o.likelihood},
               {"min_inliers", o.min_inliers},
               {"max_distance", o.descriptor.max_distance},
               {"ratio", o.descriptor.ratio},
               {"cross_check", o.descriptor.cross_check},
               {"inlier_threshold_m", o.inlier_threshold_m},
               {"reprojection_px", o.reprojection_px},
               {"ransac_iterations", o.ransac_iterations},
               {"loop_sigma_m", o.loop_sigma_m},
               {"information_scale", o.information_scale},
               {"seed", o.seed}};
  m.AddFile(o.out, "loop_audit", "loops.json");
  m.extra["loops"] = {{"candidates", result.candidates.size()}, {"accepted", result.accepted}};
  posegraph::WriteGraphFolder(o.out, result.graph, m);
  return result;
}

}  // namespace strata::loopclose::visual
