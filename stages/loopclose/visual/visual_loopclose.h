#pragma once
// strata-loopclose --sensor visual: appearance-based loop closure after RTAB-Map (Labbé &
// Michaud, "Appearance-Based Loop Closure Detection for Online Large-Scale and Long-Term
// Operation", IEEE T-RO 2013), on the keyframes of an extract folder.
//
// For each keyframe t in order:
//  1. its ORB descriptors are quantised into the incremental vocabulary (core/visual), new words
//     created as needed, and scored against the earlier keyframes: RTAB-Map's raw TF-IDF
//     likelihood (Memory::computeLikelihood; `likelihood` "tfidf", the default) or DBoW2's L1
//     score ("l1"); the `recent` keyframes just before t (RTAB-Map's short-term memory) are not
//     loop hypotheses;
//  2. Bayesian filter over the hypotheses S_t ∈ {no loop, i}, as RTAB-Map's BayesFilter:
//     prediction with its transition model — p(no loop | no loop) = virtual_place_prior
//     (Bayes/VirtualPlacePriorThr), p(i | no loop) = (1 − that)/N, and from a hypothesis j the
//     values of Bayes/PredictionLC {p(no loop | j), p(j | j), p(j ± 1 | j), p(j ± 2 | j), ...}:
//     the share of a neighbour that is no hypothesis (before 0, or in the recent keyframes) goes
//     to j itself, and the loop part is scaled to 1 − p(no loop | j) (its normalize()) — then the
//     likelihood of RTAB-Map's adjustLikelihood from the mean μ and the sample standard
//     deviation σ of the non-zero scores: L(i) = (s_i − σ + ε)/μ when s_i > μ + σ, else 1;
//     L(no loop) = μ/σ + 1 (2 when nothing scored);
//  3. the hypothesis is the most probable loop i, valued as in RTAB-Map by the sum of the loop
//     probabilities 1 − p(no loop); if that reaches H (threshold_h, Rtabmap/LoopThr) and i's own
//     score is evidence (s_i > μ + σ: a probability reached from the prior alone is no
//     detection), it is a candidate:
//     descriptors of t and i are matched and the transform verified by RANSAC with at least I
//     inliers (min_inliers) — 3D-3D (Umeyama) when both keyframes have depth, else 3D-2D PnP
//     (OpenCV solvePnPRansac; RTAB-Map's default estimation) when one side has depth; without
//     depth on either side the candidate is refused (no metric transform to add).
// Where RTAB-Map differs and we do not follow: its short-term memory holds 10 locations
// (Mem/STMSize) and similar consecutive locations are merged (rehearsal); here `recent` (2)
// keyframes, already spaced by extract, stay out of the hypotheses.
// The geometric checks do not feed back into the filter: they run after it, in parallel, and
// their loops join the graph in keyframe order.
// Accepted loops become switchable loop edges i → t in a copy of the input graph. Every
// candidate (and every keyframe whose best hypothesis stayed below H) goes into loops.json,
// format "strata.loop_audit" v1, with its score, posterior, inliers and the reason.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/visual/matching.h"
#include "core/visual/vocabulary.h"
#include "formats/features/features.h"
#include "formats/posegraph/posegraph.h"

namespace strata::loopclose::visual {

struct Options {
  // Front-end graph folder (strata-match). Empty: no front end (the full pipeline, whose graph
  // is the laser's): the output graph holds the keyframes (stamps, identity poses) and the
  // loops alone, for strata-merge to move onto the laser keyframes.
  std::filesystem::path graph;
  std::filesystem::path features;  // extract folder (formats/features) of the same keyframes
  std::filesystem::path out;       // folder to write; its manifest is written last
  // Word radius and ratio; the nearest words by the exact scan up to 2^16 words (where the two
  // cost the same here), by the vocabulary tree beyond (README: the growth with the log).
  strata::visual::VocabularyOptions vocabulary = {.tree_min_words = 65536};
  int recent = 2;  // keyframes just before the query that are not hypotheses
  // A candidate at most this many keyframes before its query is not verified (0: every one is):
  // the full pipeline joins such keyframes by strata-merge's pairs (its --visual-window), which
  // skips loops that close. Not a filter change: those keyframes stay hypotheses.
  int joined_window = 0;
  double threshold_h = 0.11;  // H: loop probability a hypothesis needs (Rtabmap/LoopThr)
  // p(no loop | no loop), RTAB-Map's Bayes/VirtualPlacePriorThr.
  double virtual_place_prior = 0.9;
  // RTAB-Map's Bayes/PredictionLC: {p(no loop | j), then the loop values at margins 0, 1, 2, ...
  // around j} (a Gaussian of sigma 1.6).
  std::vector<double> prediction_lc = {0.1,     0.36,     0.30,    0.16,    0.062,   0.0151,
                                       0.00255, 0.000324, 2.5e-05, 1.3e-06, 4.8e-08, 1.2e-09,
                                       1.9e-11, 2.2e-13,  1.7e-15, 8.5e-18, 2.9e-20, 6.9e-23};
  std::string likelihood = "tfidf";  // raw likelihood: tfidf (RTAB-Map) or l1 (DBoW2's score)
  int min_inliers = 20;              // I: RANSAC inliers a loop needs
  strata::visual::MatchOptions descriptor;  // descriptor matching for the verification
  double inlier_threshold_m = 0.03;         // 3D-3D RANSAC inlier distance, metres
  double reprojection_px = 4.0;             // PnP RANSAC inlier reprojection error, pixels
  int ransac_iterations = 1000;             // RANSAC samples at most
  double loop_sigma_m = 0.03;               // PnP loops: residual sigma for the information
  double information_scale = 0.1;           // information: feature correlation factor
  uint64_t seed = 1;                        // RANSAC seed
  // Worker threads (>= 1) for the vocabulary search and the geometric checks; the outputs are
  // the same for any number.
  int threads = 1;
  bool progress = true;  // progress lines on stderr
};

struct Candidate {
  int64_t query = 0;              // node t
  int64_t match = -1;             // node i of the best hypothesis (-1: none)
  double score = 0.0;             // TF-IDF score s_i
  double posterior = 0.0;         // p(S_t = i)
  double no_loop = 0.0;           // p(S_t = no loop)
  double loop_probability = 0.0;  // 1 - no_loop: the value that must reach H (RTAB-Map)
  bool verified = false;          // reached the geometric check
  std::string method;             // "3d-3d", "3d-2d" or ""
  int matches = 0;                // descriptor matches used by the check
  int inliers = 0;
  bool accepted = false;
  std::string reason;
  Eigen::Isometry3d match_from_query = Eigen::Isometry3d::Identity();  // camera frames
};

// Process CPU seconds of each part of DetectLoops (for the benchmarks; written to no file).
struct Timings {
  double quantize_s = 0;  // the vocabulary: nearest words, new words, the tree
  double score_s = 0;     // likelihood over the inverted index, and adding the image to it
  double filter_s = 0;    // likelihood adjustment, prediction and posterior over all hypotheses
  double verify_s = 0;    // descriptor matching and RANSAC of the candidates
};

struct Result {
  posegraph::Graph graph;             // input graph plus accepted loop edges
  std::vector<Candidate> candidates;  // one per keyframe with hypotheses, in order
  int accepted = 0;
  size_t words = 0;  // vocabulary size at the end
  Timings timings;
};

// RTAB-Map's BayesFilter prediction (generatePrediction and normalize) applied to the previous
// posterior: previous[0] is "no loop", previous[1 + j] hypothesis j, for hypotheses 0 .. n-1
// now (`previous` may be shorter: hypotheses added since start at 0, as in its
// updatePosterior). Returns the prior, same layout, size n + 1.
std::vector<double> PredictLoopPrior(const std::vector<double>& previous, int n,
                                     const Options& options);

// A graph of the keyframes in order joined by a chain of (empty) visual edges: the input tests
// and benchmarks give DetectLoops when they have no front end's graph.
posegraph::Graph ChainGraph(const features::FeatureFile& file);

// Detection and verification on features already read (the graph gets the loop edges).
Result DetectLoops(const features::FeatureFile& file, posegraph::Graph graph,
                   const Eigen::Isometry3d& base_from_camera, const Options& options);

// The keyframes as nodes (stamps, identity poses), no edges: DetectLoops' graph without a front
// end.
posegraph::Graph KeyframeNodes(const features::FeatureFile& file);

// Reads the graph and extract folders, runs DetectLoops, writes loops.json then the graph.
Result Run(const Options& options);

}  // namespace strata::loopclose::visual
