#pragma once
// Planar object detection in one image: ORB matches between each reference view and the scene
// (Lowe ratio test, optional mutual check), a homography by RANSAC with a minimum inlier count,
// and sanity checks on the homography before a detection is accepted. Works on a single image,
// independent of logs and trajectories.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "formats/objectdb/objectdb.h"
#include "stages/label/features.h"

namespace strata::label {

enum class HomographyMethod { kRansac, kMagsac };

struct DetectorOptions {
  SceneFeatureOptions scene;  // ORB on the scene image
  // Further upsampling factors of the scene searched too (multi-scale search for small
  // objects): per view, the detection with the most inliers over all scales is kept.
  std::vector<double> extra_upsample;
  double ratio = 0.8;        // Lowe ratio: best < ratio * second best scene neighbour
  int max_distance = 80;     // matches farther than this (bits of 256) are dropped
  bool cross_check = false;  // keep only mutual nearest neighbours
  // Robust estimator of the homography. MAGSAC (OpenCV's USAC, fixed seed) is as fast on a
  // miss as RANSAC is on a hit: cv::RANSAC runs its 4000 iterations, each with a 9x9 eigen
  // decomposition, for every object not in view, about half of a keyframe's time. MAGSAC also
  // finds more of the small real objects (TUM fr2_desk crops 3/12 against 1/12).
  HomographyMethod method = HomographyMethod::kMagsac;
  double ransac_threshold_px = 3.0;  // inlier reprojection threshold, scene pixels
  int ransac_iterations = 4000;      // RANSAC iteration cap
  int refine_iterations = 3;         // least-squares refits on the inliers after RANSAC
  // The refits use only inliers found on fine scene pyramid levels (localisation scale at most
  // fine_sigma pixels) when at least min_fine_inliers of them cover half the inliers' extent.
  double fine_sigma = 1.25;
  int min_fine_inliers = 30;
  int min_inliers = 10;  // fewer inliers: not found
  // Sanity checks on the homography (scene_from_reference) and its projected outline:
  double min_inlier_spread = 0.10;  // inliers' convex hull / outline area, in the reference
  double min_scale = 0.05;          // sqrt(projected area / reference area) bounds
  double max_scale = 8.0;
  double max_side_ratio = 4.0;       // longer / shorter of two opposite projected sides
  double max_aspect_change = 3.0;    // projected aspect ratio / reference aspect ratio (or inverse)
  double min_corner_angle_deg = 25;  // every projected corner angle within [min, 180 - min]
  double min_area_px = 200;          // projected outline area, scene pixels²
  double min_inside_fraction = 0.5;  // of the projected outline's area inside the image
};

struct Detection {
  int object = -1;                         // index into Database::objects
  int view = -1;                           // index into Object::views
  cv::Matx33d scene_from_reference;        // homography, reference pixels -> scene pixels
  std::array<cv::Point2f, 4> outline;      // the view's outline projected into the scene
  int matches = 0;                         // matches after the ratio test
  int inliers = 0;                         // homography inliers
  double inlier_spread = 0.0;              // inliers' hull area / outline area (reference)
  double rms_px = 0.0;                     // RMS reprojection error of the inliers
  std::vector<cv::Point2f> scene_inliers;  // inlier positions in the scene
};

// Detects one view in a scene; nullopt with the reason in `why_not` (if given) when the view is
// not found or its homography fails a sanity check.
std::optional<Detection> DetectView(const objectdb::View& view, const SceneFeatures& scene,
                                    const DetectorOptions& options, std::string* why_not = nullptr);

// The scene's features at `options.scene.upsample`, then at each of `options.extra_upsample`.
std::vector<SceneFeatures> ComputeScenes(const cv::Mat& image, const DetectorOptions& options);

// DetectView on each scene of `scenes` (one image at several scales): the detection with the
// most inliers (the first scale on ties); nullopt with the first scale's reason.
std::optional<Detection> DetectViewAtScales(const objectdb::View& view,
                                            const std::vector<SceneFeatures>& scenes,
                                            const DetectorOptions& options,
                                            std::string* why_not = nullptr);

// Every object of the database found in the scene (at most one detection per object: its view
// with the most inliers), in database order.
std::vector<Detection> DetectObjects(const objectdb::Database& database, const SceneFeatures& scene,
                                     const DetectorOptions& options);
std::vector<Detection> DetectObjects(const objectdb::Database& database,
                                     const std::vector<SceneFeatures>& scenes,
                                     const DetectorOptions& options);
// ComputeScenes, then DetectObjects over them.
std::vector<Detection> DetectObjects(const objectdb::Database& database, const cv::Mat& image,
                                     const DetectorOptions& options);

// The four projected corners of `outline` under homography `h`; false when a corner maps to
// or behind the horizon (w <= 0).
bool ProjectOutline(const cv::Matx33d& h, const std::array<cv::Point2f, 4>& outline,
                    std::array<cv::Point2f, 4>* projected);

}  // namespace strata::label
