#pragma once
// strata-merge LASER_GRAPH EXTRACT_DIR LOG --out DIR: visual and laser constraints in one graph
// (issue 5: "when a log has wheel odometry and laser, visual and laser constraints go into the
// same graph"). The one place where the RGB-D front end's edges meet the laser graph.
//
// 1. Every RGB-D keyframe of EXTRACT_DIR is matched against the `window` keyframes before it by
//    the pair matcher of core/visual (ORB, RANSAC, then ICP on the node clouds) that the visual
//    front end uses, which gives camera_i_from_camera_j with an information Ω_c over the g2o
//    error of that camera-frame transform.
// 2. Base frame: T_b = B · T_c · B⁻¹ (B = base_from_camera of the extract manifest). A right
//    perturbation ξ = (ρ, θ) moves as ξ_b = Ad_B ξ_c with Ad_B = [R, [t]×R; 0, R], and the g2o
//    error is e = (ρ, θ/2), so Σ_b = Ad_B Σ_c Ad_Bᵀ with Σ_c = D Ω_c⁻¹ D, D = diag(1,1,1,2,2,2).
// 3. SE(2): the planar part (x, y, yaw) of T_b; its covariance is the marginal of Σ_b over
//    (ρx, ρy, θz) (z, roll and pitch are not in the laser graph, so they are integrated out).
// 4. Laser nodes: each keyframe goes to the laser keyframe nearest in stamp; the small motion
//    between the two stamps is bridged by wheel odometry (interpolated): a_from_b =
//    odo(a→i) · T_ij · odo(j→b), its covariance propagated with the SE(2) adjoints and the
//    odometry noise model of the laser front end (core/geometry/odometry.h). Pairs whose keyframes
//    fall on the same laser node, or farther than max_stamp_gap_s from any, are left out and
//    counted.
// 5. The loops of both sensors, checked by the other sensor and scored with the pairs by one
//    robust solve (loop_fusion.h; pairs and loops are switchable edges, so a wrong pair is set
//    aside as a false loop is); each noise model's information then scaled by its variance
//    components (variance_components.h) over the edges kept, and the edges scored again.
// 6. The laser graph with these edges (kind "visual") added after its own: a strata.posegraph
//    folder for strata-optimize, plus merge.json ("strata.visual_merge" v1: every pair, its
//    laser nodes and why it was merged or not) and loops.json.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/manifest.h"
#include "common/options.h"
#include "core/visual/pair.h"
#include "formats/features/features.h"
#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "stages/merge/loop_fusion.h"
#include "stages/merge/variance_components.h"
#include "types/pose2.h"

namespace strata::merge {

inline constexpr const char* kReportFormat = "strata.visual_merge";
inline constexpr int kReportVersion = 1;

struct Options {
  std::filesystem::path laser_graph;   // laser pose graph folder (SE(2), nodes with stamps, loops)
  std::filesystem::path features;      // extract folder (RGB-D keyframes)
  std::filesystem::path log;           // the log (wheel odometry, to bridge stamp offsets)
  std::filesystem::path out;           // folder to write; its manifest is written last
  strata::visual::PairOptions visual;  // pair matching (window, RANSAC, ICP, information)
  double max_stamp_gap_s = 0.5;        // keyframe farther than this from every laser node: unused
  double information_scale = 1.0;      // extra factor on the merged edges' information
  // Visual loops: a strata-loopclose --sensor visual folder run without a front end (its graph's
  // loop edges between keyframes, base frame); empty: none. They are moved onto the laser
  // keyframes like the pairs; with the laser graph's loops they are checked by the other sensor
  // and scored by one robust solve (loop_fusion.h), and audited in loops.json.
  std::filesystem::path visual_loops;
  LoopCheckOptions loops;
  // With the loop check: each sensor's information scaled by its variance component, estimated
  // from the fused graph's residuals (variance_components.h).
  bool variance_components = true;
  VarianceOptions variance;
  // Worker threads (>= 1) for the pairs and their ICP clouds; the outputs are the same for any
  // number.
  int threads = 1;
  bool progress = true;  // progress lines on stderr
};

// Covariance (x, y, yaw) of the planar part of base_i_from_base_j, from the information of the
// camera-frame fit (g2o SE(3) error order) and base_from_camera. Throws Error when the
// information is not positive definite.
Eigen::Matrix3d PlanarCovariance(const posegraph::Matrix6d& camera_information,
                                 const Eigen::Isometry3d& base_from_camera);
// The planar part (x, y, yaw) of a base-frame transform (z up).
Pose2 Planar(const Eigen::Isometry3d& t);
// Covariance of a * v * c (right perturbations, SE(2)) from those of a, v and c.
Eigen::Matrix3d ComposeCovariance(const Pose2& a, const Eigen::Matrix3d& cov_a, const Pose2& v,
                                  const Eigen::Matrix3d& cov_v, const Pose2& c,
                                  const Eigen::Matrix3d& cov_c);

struct PairRecord {
  int64_t from_keyframe = 0, to_keyframe = 0;  // extract node ids
  int64_t from_node = -1, to_node = -1;        // laser nodes (-1: none)
  bool merged = false;
  bool set_aside = false;  // merged, then set aside by the robust solve (chi2 above its gate)
  std::string reason;
};

// One loop closure of either sensor in the fused graph.
struct LoopRecord {
  std::string sensor;                    // "laser" or "visual"
  int64_t from = 0, to = 0;              // as its own stage found it (nodes or keyframes)
  int64_t from_node = -1, to_node = -1;  // laser nodes (-1: not attached)
  Pose2 measurement;                     // from_node_from_to_node
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  CrossCheck other;       // the other sensor's check
  bool in_graph = false;  // added to the fused graph
  double chi2 = -1;       // at the robust solution (-1: not in the graph)
  std::string outcome;    // kept, down-weighted, rejected, skipped
  std::string reason;
};

// The noise model an edge of the fused graph was weighted by: its variance component
// (variance_components.h) is estimated per model.
enum EdgeModel : int {
  kOdometry,       // the laser graph's wheel odometry edges
  kLaserMatch,     // its scan matches (and any other edge of the laser graph)
  kLaserLoop,      // its loops
  kVisualPair,     // RGB-D pairs, RANSAC fits
  kVisualPairIcp,  // RGB-D pairs refined by ICP
  kVisualLoop,     // visual loops
  kEdgeModels
};
const char* EdgeModelName(EdgeModel model);

struct Result {
  posegraph::Graph graph;             // the laser graph plus the visual edges
  std::vector<EdgeModel> edge_model;  // per edge of graph
  std::vector<PairRecord> pairs;
  int visual_edges = 0;
  int visual_edges_set_aside = 0;  // of those, set aside by the robust solve
  std::vector<LoopRecord> loops;   // the laser graph's loops, then the visual loops
  VarianceResult variance;         // the sensors' scales (variance_components)
  // Per edge of graph: a switchable edge (loop or visual pair) the last robust solve set aside
  // (empty without the loop check).
  std::vector<bool> set_aside;
};

// What the loop fusion needs from Run: the inputs read and how keyframe stamps are attached to
// the laser nodes (the pairs' rules).
struct LoopContext {
  const log::LogReader* reader = nullptr;
  const features::FeatureFile* file = nullptr;
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  size_t laser_edges = 0;  // the laser graph's edges come first in the graph
  std::function<Pose2(double s, double t)> odometry;  // s_from_t by wheel odometry
  // base_i_from_base_j with its information (g2o error of the transform in fit_frame's
  // conjugation) as an edge between the laser nodes nearest to stamps s_i, s_j; false with the
  // reason when it cannot be attached.
  std::function<bool(double s_i, double s_j, const Eigen::Isometry3d& base_i_from_base_j,
                     const posegraph::Matrix6d& information, const Eigen::Isometry3d& fit_frame,
                     int64_t* from_node, int64_t* to_node, posegraph::Edge* edge,
                     std::string* reason)>
      attach;
};

// The loops of both sensors into result->graph (loop_fusion.h): the laser graph's loops checked
// by the camera, the visual loops of options.visual_loops attached and checked by the laser, the
// contradicted ones left out, the rest scored by one robust solve; result->loops lists them.
void FuseLoops(const Options& options, const LoopContext& context, Result* result);

// loops.json (strata.loop_audit v2): the candidates of both loop closers' audits (their
// loops.json, when the folders have one) with the sensor of each and, for the loops, the fusion's
// checks and outcome; loops found in no audit (added to a graph by other means) are listed too.
Json LoopAuditJson(const Options& options, const Result& result);

// Every option but --threads with its flag, help and key in the manifest's "options" (the
// loop check's under "loops").
const cli::OptionTable<Options>& OptionTable();
const cli::OptionTable<LoopCheckOptions>& LoopOptionTable();

Result Run(const Options& options);

}  // namespace strata::merge
