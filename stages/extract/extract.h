#pragma once
// strata-extract: RGB-D keyframes of a log → ORB features with 3D points and one
// voxel-subsampled coloured cloud per keyframe (formats/features).
//
// Keyframes: with wheel odometry, a frame becomes a keyframe when the base moved at least
// `keyframe_translation_m` or turned `keyframe_rotation_rad` since the last keyframe (odometry
// interpolated at the frame's stamp); without odometry, every `every_n`-th frame. Node ids are
// the keyframe numbers 0, 1, 2, …
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "common/options.h"
#include "formats/features/features.h"

namespace strata::extract {

struct Options {
  std::filesystem::path log;  // input log folder (formats/log)
  std::filesystem::path out;  // output folder; its manifest is written last
  int every_n = 1;            // without odometry (or with by_motion off): every N-th frame
  bool by_motion = true;      // with odometry: keyframes by motion, else every N-th frame
  double keyframe_translation_m = 0.10;  // motion that makes a new keyframe (odometry)
  double keyframe_rotation_rad = 0.17;   // turn that makes a new keyframe (odometry)
  int orb_features = 2000;               // ORB keypoints kept per keyframe
  int orb_levels = 8;                    // ORB pyramid levels
  double orb_scale = 1.2;                // ORB pyramid scale factor between levels
  int orb_fast_threshold = 5;            // FAST corner threshold (lower finds more on weak texture)
  double depth_min_m = 0.3;              // depths below are invalid (Kinect minimum range)
  double depth_max_m = 4.0;              // depths beyond are invalid (and the log's limit if lower)
  double cloud_voxel_m = 0.02;           // voxel edge of the per-node cloud
  int cloud_stride = 2;                  // pixel stride when building the per-node cloud
  // RGB-D-only logs (no odometry, no laser, no camera mount): the map frame is z up with the
  // floor at z = 0 when a floor plane is found in keyframe 0 (manifest: map_frame and
  // map_from_first_base, the first node's pose for strata-match).
  bool floor = true;
  // Floor normal within this of the camera's up (−y optical): 1 rad (57°) takes a handheld
  // camera pitched 40° down (TUM fr3_cabinet: the floor is 42.6° off its −y); walls in view
  // stay out (in front of a camera pitched down the camera is behind them, side walls are 90°
  // off) unless it looks up by more than 33°.
  double floor_max_tilt_rad = 1.0;
  double floor_threshold_m = 0.02;  // RANSAC inlier distance to the floor plane
  int threads = 0;                  // worker threads (0 = all cores); output never depends on it
  bool progress = true;             // progress lines on stderr
};

struct FrameResult {
  features::Keyframe keyframe;
  features::NodeCloud cloud;
};

// Features and cloud of one RGB-D frame (colour CV_8UC3 BGR, depth CV_16UC1 in
// `depth_scale` units per metre). Pure function of its inputs.
FrameResult ExtractFrame(const cv::Mat& color_bgr, const cv::Mat& depth,
                         const features::Intrinsics& intrinsics, double depth_scale,
                         const Options& options);

// Keypoint of a frame to 3D: the depth at the rounded pixel, or the nearest (smallest) valid
// depth of its 3×3 neighbourhood; false when none is within [min, max].
bool BackProject(const cv::Mat& depth, float u, float v, const features::Intrinsics& intrinsics,
                 double depth_scale, double min_m, double max_m, Eigen::Vector3f* point);

struct Summary {
  int frames = 0;     // RGB-D frames in the log
  int keyframes = 0;  // keyframes written
  double mean_keypoints = 0.0;
  double mean_valid_keypoints = 0.0;
};

// Runs the stage: reads the log, writes features.feat, clouds/*.ncl, then manifest.json.
// features.feat is streamed in node order as keyframes finish (features::FeatureWriter), so
// memory is O(threads) keyframes, not O(keyframes).
// Every option with its flag, help and manifest key (main.cc's flags, the manifest's options).
const cli::OptionTable<Options>& OptionTable();

Summary Run(const Options& options);

}  // namespace strata::extract
