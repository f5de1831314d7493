#pragma once
// strata-match --sensor visual: the RGB-D front end. Each keyframe of an extract folder
// (formats/features) is matched against the `window` keyframes before it: ORB descriptors by
// Hamming distance, RANSAC of a rigid transform and optional ICP (core/visual/pair.h, which also
// gives the information of a fit). Every accepted pair becomes a visual edge. When a keyframe
// matches none of its predecessors, tracking is lost there: the keyframe is joined to the previous
// one by a constant-velocity edge with low information, and the pair report says so (never silent).
//
// The first node's pose is the extract manifest's map_from_first_base (z up on the floor for
// RGB-D-only logs, identity otherwise), so the map frame is the one strata-extract chose.
//
// Output: a pose-graph folder (formats/posegraph, SE(3), nodes map_from_base, edges
// from_from_to) plus pairs.json ("strata.visual_pairs" v1: every pair tried, its inliers and
// the reason it was accepted or refused).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/visual/pair.h"
#include "formats/features/features.h"
#include "formats/posegraph/posegraph.h"

namespace strata::match::visual {

inline constexpr const char* kPairsFormat = "strata.visual_pairs";
inline constexpr int kPairsVersion = 1;

// The pair matching (window, RANSAC, ICP, information) is core/visual's; the rest is the front
// end's own.
struct Options : strata::visual::PairOptions {
  std::filesystem::path features;  // extract output folder (formats/features)
  std::filesystem::path out;       // folder to write; its manifest is written last
  double lost_sigma_m = 0.5;       // constant-velocity edge: translation sigma, metres
  double lost_sigma_rad = 0.5;     // constant-velocity edge: rotation sigma, radians
  int threads = 0;       // pairs matched in parallel (0 = all cores); no effect on the outputs
  bool progress = true;  // progress lines on stderr
};

using strata::visual::PairResult;

struct Result {
  posegraph::Graph graph;         // SE(3), front-end poses chained along the best edges
  std::vector<PairResult> pairs;  // every pair tried, in order
  std::vector<int64_t> lost;      // keyframes joined by a constant-velocity edge
};

// The front end on features already read; base_from_camera maps camera edges to base edges.
// With options.icp and a non-empty `extract_dir`, node clouds are read from there for ICP.
Result MatchKeyframes(const features::FeatureFile& file, const Eigen::Isometry3d& base_from_camera,
                      const Options& options, const std::filesystem::path& extract_dir = {});

// Keyframes in file order: the next one into *k, false after the last.
using KeyframeSource = std::function<bool(features::Keyframe* k)>;
// MatchKeyframes on `count` keyframes read from `next` as they are needed: only the keyframes of
// the current block of pairs and the `window` before it are in memory (same outputs).
Result MatchKeyframeSource(size_t count, const KeyframeSource& next,
                           const Eigen::Isometry3d& base_from_camera, const Options& options,
                           const std::filesystem::path& extract_dir = {});

// Streams the extract folder (features::OpenExtractFolder) through MatchKeyframeSource, writes
// pairs.json then the graph folder.
Result Run(const Options& options);

}  // namespace strata::match::visual
