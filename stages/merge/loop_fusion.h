#pragma once
// Loop closures of both sensors in the fused graph (issue 24): each loop is checked by the sensor
// that did not find it, then the fused graph is solved once with the robust back end and every
// loop's χ² at that solution says whether it was kept or set aside.
//
// - A visual loop first meets the laser front end's trajectory: if it moves b farther from a
//   than the front end's drift window allows (the window the laser loop closer searches, grown
//   with the trajectory travelled between them), the laser contradicts it.
// - A visual loop (bag of words + RANSAC, strata-loopclose --sensor visual, moved onto the laser
//   keyframes a -> b like the pairs) is checked against the laser: scan b is placed at the loop's
//   a_from_b on a likelihood field of the scans around a (front-end poses, the scans near b left
//   out so b is not matched against itself) and refined there. The laser agrees when the refined
//   fit puts at least `agree_hit_ratio` of b's points on surfaces within `agree_m` /
//   `agree_rad` of the loop. It contradicts when such a fit lies farther, or when at the loop's
//   pose at least `max_free_share` of b's points fall where the older scans' beams passed (b's
//   walls in a's free space, away from any surface); otherwise it has no evidence (little
//   overlap).
// - A laser loop is checked against the camera: the keyframes nearest in stamp to its two nodes
//   are matched (ORB + RANSAC, no jump limits). A match agreeing with the loop within the same
//   tolerance is agreement, a match elsewhere a contradiction. Without a match the camera
//   contradicts only when it should have seen the same scene: at least `min_view_overlap` of
//   keyframe j's points fall inside keyframe i's image and depth range at the laser's pose and
//   the two views differ by at most `max_view_yaw_rad`; else it has no evidence (the camera
//   looks elsewhere, as on most corridor revisits).
// - Contradicted loops are rejected (left out of the graph). The others go in as switchable
//   edges and are scored at the solution of one robust solve of the whole fused graph (DCS, the
//   solver strata-optimize runs): a loop whose χ² exceeds the solver's outlier gate is one the
//   back end sets aside (down-weighted to nothing).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/scan_matching/scan_matching.h"
#include "core/visual/pair.h"
#include "formats/features/features.h"
#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "types/pose2.h"

namespace strata::merge {

struct LoopCheckOptions {
  bool enabled = true;              // cross-check the loops and solve robustly (else: none)
  int laser_map_nodes = 10;         // laser keyframes each side of a in the local map
  int laser_exclude_nodes = 3;      // ... without those this near b (b is not matched to itself)
  double laser_max_range_m = 20.0;  // beams beyond are not used
  double laser_resolution_m = 0.05;
  double laser_sigma_m = 0.05;
  double laser_max_gap_m = 0.5;  // beam points closer are joined in the field
  double laser_voxel_m = 0.05;   // thinning of scan b
  double agree_hit_ratio = 0.5;  // share of points on surfaces for a laser fit
  double agree_m = 0.25;         // the other sensor's fit within this of the loop: agreement
  double agree_rad = 0.1;
  double max_free_share = 0.2;    // laser: more of b's points in free space: contradiction
  double min_view_overlap = 0.5;  // camera: share of j's points i should see
  double max_view_yaw_rad = 0.5;  // camera: views turned farther apart may not match
  // The laser front end's drift window (the laser loop closer's search window, its defaults): a
  // loop that moves b farther from a than the front end's a_from_b allows after the trajectory
  // travelled between them is one the laser trajectory contradicts (perceptual aliasing: the two
  // ends of a symmetric corridor look and scan alike).
  double drift_base_m = 1.0;  // window without travel
  double drift_per_m = 0.02;  // growth per metre travelled between a and b
  double drift_max_m = 5.0;   // cap
  double drift_base_rad = 0.1;
  double drift_rad_per_m = 0.002;
  double drift_max_rad = 0.5;
  double outlier_chi2 = 16.27;  // robust solve: χ² above which a loop is set aside (SE(2))
};

enum class Verdict { kAgrees, kContradicts, kNoEvidence };
const char* VerdictName(Verdict verdict);  // "agrees", "contradicts", "no evidence"

// What the other sensor said about a loop.
struct CrossCheck {
  Verdict verdict = Verdict::kNoEvidence;
  std::string detail;         // the figures, in words
  double hit_ratio = 0.0;     // laser: at the refined fit
  double correction_m = 0.0;  // the other sensor's fit against the loop
  double correction_rad = 0.0;
  int inliers = 0;            // camera: RANSAC inliers
  double view_overlap = 0.0;  // camera: share of j's points inside i's view at the loop's pose
  double free_share = 0.0;    // laser: share of b's points in the older scans' free space
  // Laser: the loop against the front end's a_from_b, the trajectory travelled between them and
  // the drift window that allows.
  double drift_m = 0.0, drift_rad = 0.0, travel_m = 0.0, window_m = 0.0, window_rad = 0.0;
};

// The laser's view of the place: scans at their front-end poses (graph nodes = scan indices).
class LaserEvidence {
 public:
  LaserEvidence(const posegraph::Graph& laser_graph, const log::LaserCalibration& calibration,
                const std::vector<log::LaserScan>& scans, const LoopCheckOptions& options);
  // Checks a_from_b between laser nodes a and b.
  CrossCheck Check(int64_t a, int64_t b, const Pose2& a_from_b) const;

 private:
  const LoopCheckOptions& options_;
  Pose2 base_from_laser_;
  std::vector<int64_t> ids_;                   // node ids in scan order
  std::vector<Pose2> poses_;                   // their front-end poses
  std::vector<double> travel_;                 // trajectory length from the first node
  std::vector<scan_matching::Points> points_;  // their scans' points (base frame)
};

// Checks the planar base_i_from_base_j `laser` against keyframes i and j.
CrossCheck CameraCheck(const features::Keyframe& i, const features::Keyframe& j,
                       const features::Intrinsics& intrinsics,
                       const Eigen::Isometry3d& base_from_camera, const Pose2& laser,
                       const strata::visual::PairOptions& visual, const LoopCheckOptions& options);

}  // namespace strata::merge
