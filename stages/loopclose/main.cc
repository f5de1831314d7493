// strata-loopclose GRAPH LOG --out DIR: loop closures (branch-and-bound scan-to-submap).
#include <filesystem>

#include "common/cli.h"
#include "common/manifest.h"
#include "formats/features/features.h"
#include "stages/loopclose/loopclose.h"
#include "stages/loopclose/visual/visual_loopclose.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool(
      "strata-loopclose",
      "Finds loop closures for a front-end pose graph (branch-and-bound "
      "scan-to-submap matching), writes the graph with loop edges and loops.json.");
  strata::loopclose::Options options;
  strata::loopclose::LaserOptions& l = options.laser;
  CLI::App& app = tool.app();
  app.add_option("graph", options.graph,
                 "Front-end graph folder (strata-match); with --sensor visual, the extract folder "
                 "itself: no front end, the loops alone (the full pipeline's, for strata-merge)")
      ->required();
  app.add_option("log", options.log, "Log folder the graph was built from")->required();
  tool.AddOutOption(&options.out);
  app.add_option(
      "--sensor", options.sensor,
      "laser|visual|auto (auto: visual when LOG is a strata-extract folder, else what the "
      "log holds)");
  app.add_option("--submap-nodes", l.submap_nodes, "Keyframes per submap, at most")
      ->capture_default_str();
  app.add_option("--submap-length", l.submap_length_m,
                 "Trajectory length a submap spans, at most, m (0: no limit)")
      ->capture_default_str();
  app.add_option("--max-range", l.max_range_m, "Beams beyond are not used, m");
  app.add_option("--query-stride", l.query_stride, "Every n-th keyframe is a query");
  app.add_option("--min-travel", l.min_travel_m,
                 "Submaps nearer along the trajectory are skipped, m");
  app.add_option("--base-radius", l.base_radius_m, "Search radius without drift, m");
  app.add_option("--radius-per-m", l.radius_per_m, "Search radius growth per metre travelled");
  app.add_option("--max-radius", l.max_radius_m, "Search radius cap, m");
  app.add_option("--base-angle", l.base_angle_rad, "Yaw window without drift, rad");
  app.add_option("--angle-per-m", l.angle_per_m, "Yaw window growth per metre travelled, rad/m");
  app.add_option("--max-angle", l.max_angle_rad, "Yaw window cap, rad");
  app.add_option("--min-score", l.min_score, "Minimum match score");
  app.add_option("--min-hit-ratio", l.min_hit_ratio, "Minimum fraction of points on surfaces");
  app.add_option("--strong-score", l.strong_score, "Score accepted without a consistent partner");
  app.add_option("--consistency-m", l.consistency_m, "Cycle tolerance between loops, m");
  app.add_option("--consistency-rad", l.consistency_rad, "Cycle tolerance between loops, rad");
  app.add_option("--information-scale", l.information_scale, "Fit curvature to information factor");
  app.add_option("--degenerate-ratio", l.degenerate_ratio,
                 "Hessian eigenvalue ratio below which a loop is degenerate");
  app.add_option("--degenerate-loops", l.degenerate,
                 "Degenerate (corridor) loops: weak-axis (kept without information along the "
                 "corridor), reject, accept")
      ->capture_default_str();
  app.add_option("--degenerate-min-partners", l.degenerate_min_partners,
                 "Consistent partners a weak-axis (degenerate) loop needs, whatever its score")
      ->capture_default_str();
  app.add_option("--independent-partners", l.independent_partners,
                 "A consistent partner needs another query and another submap (true|false)")
      ->capture_default_str();
  app.add_option("--passes", l.passes,
                 "Loop searches: each after the first from the poses optimised with the loops "
                 "found before")
      ->capture_default_str();
  app.add_option("--max-candidates", l.max_candidates_per_query, "Submaps searched per query");
  app.add_option("--uncovered-drift-weight", l.uncovered_drift_weight,
                 "Candidate ranking: metres added per metre of drift radius beyond --max-radius "
                 "(0: by distance alone)")
      ->capture_default_str();
  // Visual (--sensor visual): RTAB-Map's Bayes filter and the geometric check.
  strata::loopclose::visual::Options v;
  app.add_option("--threshold-h", v.threshold_h,
                 "Visual: loop probability a hypothesis needs (RTAB-Map's Rtabmap/LoopThr)")
      ->capture_default_str();
  app.add_option("--virtual-place-prior", v.virtual_place_prior,
                 "Visual: p(no loop | no loop) (RTAB-Map's Bayes/VirtualPlacePriorThr)")
      ->capture_default_str();
  app.add_option("--likelihood", v.likelihood,
                 "Visual: raw likelihood, tfidf (RTAB-Map) or l1 (DBoW2's score)")
      ->capture_default_str();
  app.add_option("--recent", v.recent, "Visual: keyframes before the query that are no hypotheses")
      ->capture_default_str();
  app.add_option("--min-inliers", v.min_inliers, "Visual: RANSAC inliers a loop needs (I)")
      ->capture_default_str();
  app.add_option("--word-tree-min-words", v.vocabulary.tree_min_words,
                 "Visual: words from which the nearest word comes from the vocabulary tree "
                 "(approximate) rather than the exact scan (0: from the start)")
      ->capture_default_str();
  app.add_option("--word-tree-checks", v.vocabulary.tree_checks,
                 "Visual: words the vocabulary tree compares per descriptor, at least")
      ->capture_default_str();
  l.threads = 0;
  tool.AddThreadsOption(&l.threads);
  return tool.Run(argc, argv, [&] {
    if (l.threads == 0) l.threads = strata::cli::DefaultThreads();
    const bool keyframes =
        strata::ManifestFormatOf(options.log) == strata::features::kManifestFormat;
    if (options.sensor == "visual" || (options.sensor == "auto" && keyframes)) {
      // RGB-D: LOG is the strata-extract folder
      std::error_code ec;
      if (!std::filesystem::equivalent(options.graph, options.log, ec)) v.graph = options.graph;
      v.features = options.log;
      v.out = options.out;
      v.threads = l.threads;
      strata::loopclose::visual::Run(v);
      return;
    }
    strata::loopclose::Run(options, tool.name());
  });
}
