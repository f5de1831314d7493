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
  strata::loopclose::LaserOptionTable().AddFlags(app, &l);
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
  app.add_option("--joined-window", v.joined_window,
                 "Visual: candidates at most this many keyframes before the query are not "
                 "verified (the full pipeline: strata-merge's pair window joins them)")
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
