#pragma once
// strata-match: the front end. Laser mode (this library): every scan is matched against a local
// submap of the last keyframes (Cartographer's local SLAM), seeded by wheel odometry, with a
// brute-force correlative search then a Ceres refinement on the bicubic likelihood field.
// Keyframes are chosen by travelled distance and rotation; the output pose graph has one node
// per keyframe (id = scan index in the log, stamp = scan stamp), an odometry edge and a scan
// edge between consecutive keyframes. A scan edge's information comes from the curvature of
// its fit; when the fit is degenerate (a corridor: one translation direction unconstrained),
// the pose along the weak axis comes from odometry and the edge carries no information there.
//
// Output folder: manifest.json (strata.posegraph v1, via formats/posegraph), graph.pgr,
// keyframes.txt (formats/keyframes).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/options.h"
#include "core/geometry/odometry.h"
#include "core/scan_matching/scan_matching.h"
#include "formats/keyframes/keyframes.h"
#include "formats/log/log.h"
#include "formats/posegraph/posegraph.h"
#include "types/pose2.h"

namespace strata::match {

struct LaserOptions {
  double keyframe_distance_m = 0.25;   // a new keyframe after this much travel...
  double keyframe_rotation_rad = 0.2;  // ...or this much rotation since the last one
  int submap_keyframes = 20;           // keyframes in the local submap matched against
  double max_range_m = 25.0;           // beams beyond are not used for matching, metres
  double resolution_m = 0.05;          // likelihood field cell size, metres
  double sigma_m = 0.05;               // likelihood field kernel (range noise), metres
  double max_gap_m = 0.5;              // consecutive beam points closer are joined in the field
  double voxel_m = 0.05;               // thinning of the matched scan, metres
  double window_linear_m = 0.15;       // correlative search half-width around odometry, metres
  double window_angular_rad = 0.06;    // correlative search half-width, radians
  double angular_step_rad = 0.005;     // correlative search step, radians
  double translation_penalty = 1.0;    // correlative score discount exp(-p |dt|^2), per m^2
  double rotation_penalty = 1.0;       // correlative score discount exp(-p dyaw^2), per rad^2
  double translation_weight = 1.0;     // refinement pull towards the coarse pose, per metre
  double rotation_weight = 1.0;        // refinement pull towards the coarse pose, per radian
  double min_score = 0.35;             // below: the match is rejected, odometry is used
  int min_points = 20;                 // scans with fewer points are not matched
  double degenerate_ratio = 0.05;      // Hessian eigenvalue ratio (x, y) below: degenerate
  double information_scale = 0.05;     // fit curvature -> information (beam correlation)
  geometry::OdometryNoise odometry;    // noise model of the odometry edges
  // The odometry's distance scale is always estimated from the runs of scans the matches fixed
  // in 2D (geometry::OdometryScale; the manifest's front_end.odometry_scale). When this is on
  // it is also applied: to the odometry's predictions, to the pose along a degenerate match's
  // weak axis and to the odometry edges. Off by default: bench/results.laserloops.txt has what
  // it does on each log (the simulated ward gains; mit-csail's loop closure does not yet hold).
  bool calibrate_odometry_scale = false;
  // A log without odometry: each scan is seeded by the previous scan's motion (constant
  // velocity) and searched over these wider half-widths instead of the window above.
  double no_odometry_window_linear_m = 0.3;
  double no_odometry_window_angular_rad = 0.25;
  // Worker threads inside each match (the correlative search over rotations, the fit's
  // curvature, the field's stamping; 0 = all cores). The scans stay one sequential chain and the
  // output is byte-identical for any value (not an option of the manifest).
  int threads = 1;
};

struct Options {
  std::filesystem::path log;    // log folder (formats/log)
  std::filesystem::path out;    // folder to write; its manifest is written last
  std::string sensor = "auto";  // laser|visual|auto (main.cc: visual on an extract folder)
  LaserOptions laser;
};

struct LaserStats {
  int scans = 0;
  int keyframes = 0;
  int matched = 0;              // scans whose match was accepted
  int rejected = 0;             // scans matched with a score below min_score (odometry used)
  int skipped = 0;              // scans with too few points
  int degenerate = 0;           // accepted matches that were degenerate
  double mean_score = 0.0;      // over accepted matches
  double odometry_scale = 1.0;  // the odometry's estimated distance scale
  double odometry_scale_evidence_m = 0.0;  // odometry travel the estimate rests on
};

struct LaserResult {
  posegraph::Graph graph;
  std::vector<keyframes::Keyframe> keyframes;
  std::vector<Pose2> scan_poses;  // front-end pose of every scan (map_from_base)
  LaserStats stats;
};

// The laser front end on scans in memory (no files).
LaserResult RunLaserFrontEnd(const log::LaserCalibration& calibration,
                             const std::vector<log::LaserScan>& scans,
                             const std::vector<log::OdometrySample>& odometry,
                             const LaserOptions& options,
                             const std::function<void(size_t)>& on_progress = {});

// The laser options but threads: flag, help and key in the manifest's options.laser (this order).
const cli::OptionTable<LaserOptions>& LaserOptionTable();

// Reads the log, runs the front end of the resolved sensor, writes the output folder.
void Run(const Options& options, const std::string& tool);

}  // namespace strata::match
