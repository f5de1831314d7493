// strata-label: the object database and semantic markers (stages/label/label.h).
#include <filesystem>
#include <iostream>
#include <tuple>
#include <vector>

#include "common/cli.h"
#include "common/error.h"
#include "stages/label/label.h"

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
  strata::label::BuildDbOptionTable().AddFlags(*build_db, &b);

  // Not marked required: CLI11 would then demand them of `build-db` too; checked below.
  std::vector<std::filesystem::path> inputs;
  app.add_option("inputs", inputs,
                 "LOG TRAJECTORY: the input log folder (strata.log) with RGB-D frames and its "
                 "optimised map_from_base trajectory (TUM); more pairs: further sessions in the "
                 "same map frame, fused into the same markers");
  strata::label::OptionTable().AddFlags(app, &o);
  tool.AddThreadsOption(&o.threads);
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
