#pragma once
// ORB features of reference images and of scene images, and the object database build
// (`strata-label build-db`): a folder per object with reference images and optional metadata
// (formats/objectdb/README.md) becomes an objectdb::Database.
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "formats/objectdb/objectdb.h"

namespace strata::label {

struct ReferenceFeatureOptions {
  // Resize factors of the reference image pyramid. ORB's own pyramid only shrinks, and its
  // 31-pixel patches leave a small reference image few keypoints, so levels above 1 enlarge it.
  std::vector<double> scales = {3.0, 2.0, 1.41421356, 1.0, 0.70710678, 0.5};
  // Affine simulation of oblique views (ASIFT): each tilt t > 1 adds, at every scale, images
  // compressed by t along `tilt_angles` directions evenly spread over 180 degrees.
  std::vector<double> tilts = {1.0};
  int tilt_angles = 4;
  int features_per_level = 1000;  // ORB nfeatures on each level
  int fast_threshold = 12;        // ORB FAST threshold (lower finds corners on low-contrast prints)
  // Levels whose image would be smaller than this (either side, pixels) are skipped.
  int min_level_side = 48;
};

// The levels (scale, tilt, angle) `options` asks for, in the order they are stored.
std::vector<objectdb::Level> ReferenceLevels(const ReferenceFeatureOptions& options);

// ORB keypoints and descriptors of one reference image (8-bit gray or BGR) over the pyramid in
// `options`, keypoints in reference-image pixels; the outline is the image's corners.
objectdb::View ComputeView(const cv::Mat& image, const ReferenceFeatureOptions& options);

// Reads DB_FOLDER (a sub-folder per object, its images in file-name order, optional
// object.json) and computes every view. Throws Error naming the file for unreadable images,
// bad metadata, empty objects or a folder without objects.
// `inputs` (if given) receives every file read, in reading order.
objectdb::Database BuildDatabase(const std::filesystem::path& folder,
                                 const ReferenceFeatureOptions& options,
                                 std::vector<std::filesystem::path>* inputs = nullptr);

// Options of the scene (keyframe) features.
struct SceneFeatureOptions {
  int features = 4000;       // ORB nfeatures on the (resized) scene image
  double upsample = 1.0;     // resize factor applied before ORB (2 helps small objects)
  int fast_threshold = 12;   // ORB FAST threshold
  int levels = 8;            // ORB pyramid levels
  double level_scale = 1.2;  // ORB pyramid scale factor
};

struct SceneFeatures {
  std::vector<cv::KeyPoint> keypoints;  // in original scene pixels (divided by `upsample`)
  cv::Mat descriptors;                  // keypoints.size() x 32, CV_8UC1
  cv::Size image_size;                  // original scene size
};

SceneFeatures ComputeSceneFeatures(const cv::Mat& image, const SceneFeatureOptions& options);

// 8-bit gray copy of a gray or BGR image.
cv::Mat ToGray(const cv::Mat& image);

}  // namespace strata::label
