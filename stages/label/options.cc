// strata-label's options described once: the flags of the tool and of `build-db`, and their
// manifests' "options", come from these tables (common/options.h). The files given are inputs,
// not options.
#include "common/options.h"

#include "stages/label/label.h"

namespace strata::label {

// The manifest records the pyramid as the levels it gives ("levels", label.cc), then the rest.
const cli::OptionTable<BuildDbOptions>& BuildDbOptionTable() {
  using B = BuildDbOptions;
  using R = ReferenceFeatureOptions;
  using T = cli::OptionTable<B>;
  static const T table = {
      {"", "--scales", T::Member(&B::features, &R::scales),
       "Reference image pyramid: resize factors", cli::kNotInManifest},
      {"", "--tilts", T::Member(&B::features, &R::tilts),
       "Affine-simulated tilts of the reference (1 = none)", cli::kNotInManifest},
      {"", "--tilt-angles", T::Member(&B::features, &R::tilt_angles),
       "Directions per tilt over 180 degrees", cli::kNotInManifest},
      {"features_per_level", "--features-per-level",
       T::Member(&B::features, &R::features_per_level), "ORB keypoints per level"},
      {"fast_threshold", "--fast-threshold", T::Member(&B::features, &R::fast_threshold),
       "ORB FAST threshold of the reference"},
      {"min_level_side", "--min-level-side", T::Member(&B::features, &R::min_level_side),
       "Pyramid levels smaller than this (either side, pixels) are skipped"}};
  return table;
}

const cli::OptionTable<Options>& OptionTable() {
  using O = Options;
  using D = DetectorOptions;
  using S = SceneFeatureOptions;
  using T = cli::OptionTable<O>;
  static const T table = {
      {"", "--db", &O::db, "Built object database (strata-label build-db); required",
       cli::kNotInManifest},
      {"", "--grid", &O::grid, "Occupancy grid YAML: adds each marker's grid pixel",
       cli::kNotInManifest},
      {"every_n", "--every-n", &O::every_n, "Search every N-th RGB-D frame"},
      {"search_every_n", "--search-every-n", &O::search_every_n,
       "First pass: every N-th frame, then the frames within N of a detection (1 = every frame)"},
      {"max_pose_gap_s", "--max-pose-gap-s", &O::max_pose_gap_s,
       "Frames farther than this from a trajectory pose are skipped, seconds"},
      {"scene_features", "--scene-features", T::Member(&O::detector, &D::scene, &S::features),
       "ORB keypoints per keyframe"},
      {"scene_upsample", "--scene-upsample", T::Member(&O::detector, &D::scene, &S::upsample),
       "Resize factor of the keyframe before ORB (2 helps small objects)"},
      {"scene_extra_upsample", "--scene-extra-upsample",
       T::Member(&O::detector, &D::extra_upsample),
       "Further resize factors of the keyframe searched too (the detection with the most inliers "
       "is kept)"},
      {"scene_fast_threshold", "--scene-fast-threshold",
       T::Member(&O::detector, &D::scene, &S::fast_threshold), "FAST threshold of keyframes"},
      {"ratio", "--ratio", T::Member(&O::detector, &D::ratio), "Lowe ratio test"},
      {"max_distance", "--max-distance", T::Member(&O::detector, &D::max_distance),
       "Matches farther than this (bits of 256) are dropped"},
      {"cross_check", "--cross-check", T::Member(&O::detector, &D::cross_check),
       "Keep only mutual nearest neighbours", cli::kOnOff},
      {"method", "--method",
       T::Names(T::Member(&O::detector, &D::method),
                {{"ransac", HomographyMethod::kRansac}, {"magsac", HomographyMethod::kMagsac}}),
       "Robust estimator of the homography"},
      {"ransac_threshold_px", "--ransac-threshold-px",
       T::Member(&O::detector, &D::ransac_threshold_px), "RANSAC threshold, pixels"},
      {"min_inliers", "--min-inliers", T::Member(&O::detector, &D::min_inliers),
       "Homography inliers needed for a detection"},
      {"min_inlier_spread", "--min-inlier-spread", T::Member(&O::detector, &D::min_inlier_spread),
       "Inliers' hull must cover this fraction of the object"},
      {"min_scale", "--min-scale", T::Member(&O::detector, &D::min_scale),
       "Smallest projected size of the object (square root of the area ratio)"},
      {"max_scale", "--max-scale", T::Member(&O::detector, &D::max_scale),
       "Largest projected size of the object (square root of the area ratio)"},
      {"centroid_shrink", "--centroid-shrink", T::Member(&O::centroid, &CentroidOptions::shrink),
       "The outline is shrunk towards its centre by this factor before its depths are read"},
      {"fusion_radius_m", "--fusion-radius-m", T::Member(&O::fusion, &FusionOptions::radius_m),
       "Detections within this distance are one object, metres"},
      {"min_observations", "--min-observations",
       T::Member(&O::fusion, &FusionOptions::min_observations),
       "Detections needed to make a marker"},
      {"max_size_ratio", "--max-size-ratio", &O::max_size_ratio,
       "Measured face size vs object.json size, factor (0 = no check)"}};
  return table;
}

}  // namespace strata::label
