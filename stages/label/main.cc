// strata-label: the object database and semantic markers (stages/label/label.h).
#include <filesystem>
#include <iostream>
#include <tuple>
#include <vector>

#include "common/cli.h"
#include "common/error.h"
#include "stages/label/label.h"

namespace {

void AddReferenceOptions(CLI::App& app, strata::label::ReferenceFeatureOptions* f) {
  app.add_option("--scales", f->scales, "Reference image pyramid: resize factors")->delimiter(',');
  app.add_option("--tilts", f->tilts, "Affine-simulated tilts of the reference (1 = none)")
      ->delimiter(',');
  app.add_option("--tilt-angles", f->tilt_angles, "Directions per tilt over 180 degrees");
  app.add_option("--features-per-level", f->features_per_level, "ORB keypoints per level");
  app.add_option("--fast-threshold", f->fast_threshold, "ORB FAST threshold of the reference");
}

}  // namespace

// `strata-label LOG TRAJECTORY --db DB --out DIR` finds the objects; the subcommand
// `strata-label build-db FOLDER --out DIR` builds DB.
int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-label",
                         "Semantic markers: finds the database's objects in the RGB-D keyframes "
                         "of a log and fuses them into markers.json (map frame). "
                         "`strata-label build-db --help` builds the database.");
  auto& app = tool.app();
  app.require_subcommand(0, 1);
  strata::label::Options o;
  strata::label::BuildDbOptions b;
  std::filesystem::path out;
  tool.AddOutOption(&out);

  CLI::App* build_db = app.add_subcommand(
      "build-db",
      "Turns an object folder (a sub-folder per object with reference images and optional "
      "object.json) into the ORB feature file objects.odb.");
  build_db->fallthrough();
  build_db->add_option("folder", b.folder, "Object database folder")->required();
  AddReferenceOptions(*build_db, &b.features);

  // Not marked required: CLI11 would then demand them of `build-db` too; checked below.
  auto& d = o.detector;
  std::vector<std::filesystem::path> inputs;
  app.add_option("inputs", inputs,
                 "LOG TRAJECTORY: the input log folder (strata.log) with RGB-D frames and its "
                 "optimised map_from_base trajectory (TUM); more pairs: further sessions in the "
                 "same map frame, fused into the same markers");
  app.add_option("--db", o.db, "Built object database (strata-label build-db); required");
  app.add_option("--grid", o.grid, "Occupancy grid YAML: adds each marker's grid pixel");
  tool.AddThreadsOption(&o.threads);
  app.add_option("--every-n", o.every_n, "Search every N-th RGB-D frame");
  app.add_option("--search-every-n", o.search_every_n,
                 "First pass: every N-th frame, then the frames within N of a detection "
                 "(1 = every frame)");
  app.add_option("--max-pose-gap-s", o.max_pose_gap_s,
                 "Frames farther than this from a trajectory pose are skipped, seconds");
  app.add_option("--scene-features", d.scene.features, "ORB keypoints per keyframe");
  app.add_option("--scene-upsample", d.scene.upsample,
                 "Resize factor of the keyframe before ORB (2 helps small objects)");
  app.add_option("--scene-fast-threshold", d.scene.fast_threshold, "FAST threshold of keyframes");
  app.add_option("--ratio", d.ratio, "Lowe ratio test");
  app.add_option("--min-inliers", d.min_inliers, "Homography inliers needed for a detection");
  app.add_option("--ransac-threshold-px", d.ransac_threshold_px, "RANSAC threshold, pixels");
  app.add_option("--min-inlier-spread", d.min_inlier_spread,
                 "Inliers' hull must cover this fraction of the object");
  app.add_option("--fusion-radius-m", o.fusion.radius_m,
                 "Detections within this distance are one object, metres");
  app.add_option("--min-observations", o.fusion.min_observations,
                 "Detections needed to make a marker");
  app.add_option("--max-size-ratio", o.max_size_ratio,
                 "Measured face size vs object.json size, factor (0 = no check)");
  return tool.Run(argc, argv, [&] {
    if (build_db->parsed()) {
      b.out = out;
      const strata::objectdb::Database db = strata::label::RunBuildDb(b);
      size_t keypoints = 0;
      for (const auto& object : db.objects) {
        for (const auto& view : object.views) keypoints += view.keypoints.size();
      }
      std::cerr << "strata-label build-db: " << db.objects.size() << " objects, " << keypoints
                << " keypoints\n";
      return;
    }
    if (inputs.empty() || o.db.empty()) {
      throw strata::UsageError(
          "strata-label LOG TRAJECTORY [LOG TRAJECTORY]... --db DB --out DIR needs LOG, "
          "TRAJECTORY and --db (or `strata-label build-db FOLDER --out DIR`)");
    }
    auto pairs = strata::cli::PathPairs(inputs, "LOG TRAJECTORY");
    std::tie(o.log, o.trajectory) = pairs.front();
    o.sessions.assign(pairs.begin() + 1, pairs.end());
    o.out = out;
    const strata::label::Summary s = strata::label::Run(o);
    std::cerr << "strata-label: " << s.frames << " keyframes searched (" << s.skipped
              << " without a pose), " << s.detections << " detections, " << s.markers
              << " markers\n";
  });
}
