#pragma once
// strata-loopclose --sensor visual: appearance-based loop closure after RTAB-Map (Labbé &
// Michaud, "Appearance-Based Loop Closure Detection for Online Large-Scale and Long-Term
// Operation", IEEE T-RO 2013), on the keyframes of an extract folder.
//
// For each keyframe t in order:
//  1. its ORB descriptors are quantised into the incremental vocabulary (core/visual), new words
//     created as needed, and scored by TF-IDF against the earlier keyframes; the `recent`
//     keyframes just before t (RTAB-Map's short-term memory) are not loop hypotheses;
//  2. Bayesian filter over the hypotheses S_t ∈ {no loop, i}, as RTAB-Map's BayesFilter:
//     prediction with its transition model — p(no loop | no loop) = p_stay (the virtual-place
//     prior), p(i | no loop) = (1 − p_stay)/N, p(no loop | j) = 1 − p_stay, p(i | j) a discrete
//     Gaussian over |i − j| ≤ neighbours that sums to p_stay, the share of a neighbour that is
//     no hypothesis going to j itself — then the likelihood of RTAB-Map's adjustLikelihood from
//     the mean μ and standard deviation σ of the non-zero scores: L(i) = (s_i − σ + ε)/μ when
//     s_i > μ + σ, else 1; L(no loop) = μ/σ + 1 (2 when no score stands out);
//  3. the hypothesis is the most probable loop i, valued as in RTAB-Map by the sum of the loop
//     probabilities 1 − p(no loop); if that reaches H (threshold_h) and i's own score is
//     evidence (s_i > μ + σ: a probability reached from the prior alone is no detection), it is
//     a candidate:
//     descriptors of t and i are matched and the transform verified by RANSAC with at least I
//     inliers (min_inliers) — 3D-3D (Umeyama) when both keyframes have depth, else 3D-2D PnP
//     (OpenCV solvePnPRansac; RTAB-Map's default estimation) when one side has depth; without
//     depth on either side the candidate is refused (no metric transform to add).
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
  std::filesystem::path graph;     // front-end graph folder (strata-match)
  std::filesystem::path features;  // extract folder (formats/features) of the same keyframes
  std::filesystem::path out;       // folder to write; its manifest is written last
  strata::visual::VocabularyOptions vocabulary;  // word radius and ratio
  int recent = 2;             // keyframes just before the query that are not hypotheses
  double threshold_h = 0.11;  // H: posterior a loop hypothesis needs (RTAB-Map's default)
  // Transition: probability of staying in the same state class (RTAB-Map's virtual-place
  // prior, 0.9).
  double p_stay = 0.9;
  int neighbours = 8;    // transition: p(i | j) over |i − j| ≤ this (RTAB-Map: its 8 margins)
  int min_inliers = 20;  // I: RANSAC inliers a loop needs
  strata::visual::MatchOptions descriptor;  // descriptor matching for the verification
  double inlier_threshold_m = 0.03;         // 3D-3D RANSAC inlier distance, metres
  double reprojection_px = 4.0;             // PnP RANSAC inlier reprojection error, pixels
  int ransac_iterations = 1000;             // RANSAC samples at most
  double loop_sigma_m = 0.03;               // PnP loops: residual sigma for the information
  double information_scale = 0.1;           // information: feature correlation factor
  uint64_t seed = 1;                        // RANSAC seed
  bool progress = true;                     // progress lines on stderr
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

struct Result {
  posegraph::Graph graph;             // input graph plus accepted loop edges
  std::vector<Candidate> candidates;  // one per keyframe with hypotheses, in order
  int accepted = 0;
};

// Detection and verification on features already read (the graph gets the loop edges).
Result DetectLoops(const features::FeatureFile& file, posegraph::Graph graph,
                   const Eigen::Isometry3d& base_from_camera, const Options& options);

// Reads the graph and extract folders, runs DetectLoops, writes loops.json then the graph.
Result Run(const Options& options);

}  // namespace strata::loopclose::visual
