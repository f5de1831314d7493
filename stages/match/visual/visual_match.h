#pragma once
// strata-match --sensor visual: the RGB-D front end. Each keyframe of an extract folder
// (formats/features) is matched against the `window` keyframes before it: ORB descriptors by
// Hamming distance (ratio test and cross check), then RANSAC of a rigid transform on the 3D-3D
// correspondences (3-point samples, Umeyama fit) with a minimum inlier count. Every accepted pair
// becomes a visual edge whose information comes from the fit (below). When a keyframe matches
// none of its predecessors, tracking is lost there: the keyframe is joined to the previous one by
// a constant-velocity edge with low information, and the pair report says so (never silent).
//
// Information of an accepted pair: H = s · Σ_inliers Jᵢᵀ Jᵢ / σ², Jᵢ = ∂(q − (R p + t))/∂(t, θ)
// = [I, −[p]×] (p in the newer frame, right perturbation of the fit), σ = max(inlier RMSE,
// sigma_floor_m), mapped to the g2o error (translation, quaternion vector part ≈ θ/2, so the
// rotation block is ×4, cross terms ×2); s < 1 accounts for the correlation of neighbouring
// features.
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

#include "core/visual/icp.h"
#include "core/visual/matching.h"
#include "core/visual/rigid.h"
#include "formats/features/features.h"
#include "formats/posegraph/posegraph.h"

namespace strata::match::visual {

inline constexpr const char* kPairsFormat = "strata.visual_pairs";
inline constexpr int kPairsVersion = 1;

struct Options {
  std::filesystem::path features;  // extract output folder (formats/features)
  std::filesystem::path out;       // folder to write; its manifest is written last
  int window = 3;                  // each keyframe is matched against this many predecessors
  strata::visual::MatchOptions descriptor;  // Hamming matching (ratio, cross check)
  double inlier_threshold_m = 0.03;         // RANSAC inlier distance, metres
  int ransac_iterations = 1000;             // RANSAC samples at most
  int min_inliers = 10;                     // fewer inliers: the pair is refused
  double min_inlier_ratio = 0.0;            // inliers / correspondences below: refused
  double max_translation_m = 1.0;           // implausible jumps between keyframes are refused
  double max_rotation_rad = 0.8;            // implausible turns between keyframes are refused
  double sigma_floor_m = 0.01;              // information: residual sigma never below this
  double information_scale = 0.1;           // information: feature correlation factor
  double lost_sigma_m = 0.5;                // constant-velocity edge: translation sigma, metres
  double lost_sigma_rad = 0.5;              // constant-velocity edge: rotation sigma, radians
  bool icp = true;                          // refine accepted pairs by ICP on the node clouds
  strata::visual::IcpOptions icp_options = {0.02};  // ICP subsampling, distances, overlap
  int icp_max_gap = 3;                  // ICP only for pairs at most this many keyframes apart
  double icp_information_scale = 0.05;  // ICP information: point correlation factor
  double icp_max_change_m = 0.10;       // ICP moving RANSAC's answer farther: ICP refused
  double icp_max_change_rad = 0.10;     // ... or turning it more than this
  uint64_t seed = 1;                    // RANSAC seed (outputs are a function of it)
  int threads = 0;                      // pairs matched in parallel (0 = all cores); no effect
                                        // on the outputs
  bool progress = true;                 // progress lines on stderr
};

struct PairResult {
  int64_t from = 0;  // older keyframe
  int64_t to = 0;    // newer keyframe
  bool accepted = false;
  std::string reason;   // why it was accepted or refused
  int matches = 0;      // descriptor matches with 3D points on both sides
  int inliers = 0;      // RANSAC inliers
  double rmse_m = 0.0;  // inlier RMS residual
  Eigen::Isometry3d from_from_to = Eigen::Isometry3d::Identity();  // camera frames
  posegraph::Matrix6d information = posegraph::Matrix6d::Zero();
  bool icp_refined = false;  // the transform and information come from ICP
  double icp_rmse_m = 0.0;
  double icp_overlap = 0.0;
};

// Matches keyframe `to` against keyframe `from` (both with 3D points in their camera frames).
PairResult MatchPair(const features::Keyframe& from, const features::Keyframe& to,
                     const Options& options);

// The information matrix (g2o SE(3) error order) of a fit a_from_b from its inlier pairs.
posegraph::Matrix6d FitInformation(const std::vector<Eigen::Vector3d>& b_points,
                                   const Eigen::Isometry3d& a_from_b, double rmse_m,
                                   const Options& options);

struct Result {
  posegraph::Graph graph;         // SE(3), front-end poses chained along the best edges
  std::vector<PairResult> pairs;  // every pair tried, in order
  std::vector<int64_t> lost;      // keyframes joined by a constant-velocity edge
};

// Refines an accepted pair by ICP of `to`'s cloud onto `from`'s (camera frames), each prepared
// once with options.icp_options.
void RefinePair(const strata::visual::IcpCloud& from, const strata::visual::IcpCloud& to,
                const Options& options, PairResult* pair);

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
