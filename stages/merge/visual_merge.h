#pragma once
// strata-merge LASER_GRAPH EXTRACT_DIR LOG --out DIR: visual and laser constraints in one graph
// (issue 5: "when a log has wheel odometry and laser, visual and laser constraints go into the
// same graph"). The one place where the RGB-D front end's edges meet the laser graph.
//
// 1. Every RGB-D keyframe of EXTRACT_DIR is matched against the `window` keyframes before it by
//    the visual front end's pair matcher (stages/match/visual: ORB, RANSAC, optional ICP), which
//    gives camera_i_from_camera_j with an information Ω_c over the g2o error of that camera-frame
//    transform.
// 2. Base frame: T_b = B · T_c · B⁻¹ (B = base_from_camera of the extract manifest). A right
//    perturbation ξ = (ρ, θ) moves as ξ_b = Ad_B ξ_c with Ad_B = [R, [t]×R; 0, R], and the g2o
//    error is e = (ρ, θ/2), so Σ_b = Ad_B Σ_c Ad_Bᵀ with Σ_c = D Ω_c⁻¹ D, D = diag(1,1,1,2,2,2).
// 3. SE(2): the planar part (x, y, yaw) of T_b; its covariance is the marginal of Σ_b over
//    (ρx, ρy, θz) (z, roll and pitch are not in the laser graph, so they are integrated out).
// 4. Laser nodes: each keyframe goes to the laser keyframe nearest in stamp; the small motion
//    between the two stamps is bridged by wheel odometry (interpolated): a_from_b =
//    odo(a→i) · T_ij · odo(j→b), its covariance propagated with the SE(2) adjoints and the
//    odometry noise model of the laser front end (stages/match). Pairs whose keyframes fall on
//    the same laser node, or farther than max_stamp_gap_s from any, are left out and counted.
// 5. The laser graph with these edges (kind "visual") added after its own: a strata.posegraph
//    folder for strata-optimize, plus merge.json ("strata.visual_merge" v1: every pair, its
//    laser nodes and why it was merged or not).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry/pose2.h"
#include "formats/posegraph/posegraph.h"
#include "stages/match/visual/visual_match.h"

namespace strata::merge {

inline constexpr const char* kReportFormat = "strata.visual_merge";
inline constexpr int kReportVersion = 1;

struct Options {
  std::filesystem::path laser_graph;  // laser pose graph folder (SE(2), nodes with stamps)
  std::filesystem::path features;     // extract folder (RGB-D keyframes)
  std::filesystem::path log;          // the log (wheel odometry, to bridge stamp offsets)
  std::filesystem::path out;          // folder to write; its manifest is written last
  match::visual::Options visual;      // pair matching (window, RANSAC, ICP, information)
  double max_stamp_gap_s = 0.5;       // keyframe farther than this from every laser node: unused
  double information_scale = 1.0;     // extra factor on the merged edges' information
  bool progress = true;               // progress lines on stderr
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
  std::string reason;
};

struct Result {
  posegraph::Graph graph;  // the laser graph plus the visual edges
  std::vector<PairRecord> pairs;
  int visual_edges = 0;
};

Result Run(const Options& options);

}  // namespace strata::merge
