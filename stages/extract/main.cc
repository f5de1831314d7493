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
  app.add_flag("--floor,!--no-floor", o.floor,
               "RGB-D-only logs: z-up map frame on the floor plane of keyframe 0 (default on)");
  app.add_option("--every-n", o.every_n, "Without odometry: keep every N-th frame");
  app.add_option("--by-motion", o.by_motion,
                 "With odometry: keyframes by motion (else every N-th)");
  app.add_option("--keyframe-translation-m", o.keyframe_translation_m,
                 "Odometry motion that makes a new keyframe, metres");
  app.add_option("--keyframe-rotation-rad", o.keyframe_rotation_rad,
                 "Odometry turn that makes a new keyframe, radians");
  app.add_option("--orb-features", o.orb_features, "ORB keypoints per keyframe");
  app.add_option("--orb-levels", o.orb_levels, "ORB pyramid levels");
  app.add_option("--orb-scale", o.orb_scale, "ORB pyramid scale factor");
  app.add_option("--orb-fast-threshold", o.orb_fast_threshold, "FAST corner threshold");
  app.add_option("--depth-min-m", o.depth_min_m, "Depths below are invalid, metres");
  app.add_option("--depth-max-m", o.depth_max_m, "Depths beyond are invalid, metres");
  app.add_option("--cloud-voxel-m", o.cloud_voxel_m, "Voxel edge of the per-node cloud, metres");
  app.add_option("--cloud-stride", o.cloud_stride, "Pixel stride of the per-node cloud");
  return tool.Run(argc, argv, [&] {
    const auto s = strata::extract::Run(o);
    std::cerr << "strata-extract: " << s.keyframes << " keyframes of " << s.frames << " frames, "
              << s.mean_keypoints << " keypoints per keyframe (" << s.mean_valid_keypoints
              << " with depth)\n";
  });
}
