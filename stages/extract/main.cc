#include <iostream>

#include "common/cli.h"
#include "stages/extract/extract.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-extract",
                         "RGB-D keyframes of a log: ORB features with 3D points and a "
                         "voxel-subsampled coloured cloud per keyframe.");
  strata::extract::Options o;
  auto& app = tool.app();
  app.add_option("log", o.log, "Input log folder (strata.log)")->required();
  tool.AddOutOption(&o.out);
  tool.AddThreadsOption(&o.threads);
  strata::extract::OptionTable().AddFlags(app, &o);
  return tool.Run(argc, argv, [&] {
    const auto s = strata::extract::Run(o);
    std::cerr << "strata-extract: " << s.keyframes << " keyframes of " << s.frames << " frames, "
              << s.mean_keypoints << " keypoints per keyframe (" << s.mean_valid_keypoints
              << " with depth)\n";
  });
}
