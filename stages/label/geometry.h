#pragma once
// From a detection to a marker: the object's 3D centroid from the depth pixels inside its
// projected outline, and the fusion of detections from many keyframes into one position.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace strata::label {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pinhole, pixels
  double depth_scale = 1000.0;            // depth units per metre
  double depth_max_m = 0.0;               // depths beyond are ignored (0 = no limit)
};

struct CentroidOptions {
  double shrink = 0.8;              // the outline is shrunk towards its centre by this factor
  double min_band_m = 0.05;         // depths within max(min_band_m, 3 robust sigmas) of the median
  int min_pixels = 30;              // fewer valid depth pixels: no centroid
  double min_valid_fraction = 0.2;  // of the shrunk outline's pixels with a kept depth
  double plane_inlier_m = 0.02;     // refit: points within max(this, 3 rms) of the first plane
  // The face centre is where the ray through the outline's centre (its diagonals' crossing)
  // meets the depth plane; false: the mean of the kept depth points.
  bool centre_on_outline = true;
};

struct Centroid {
  Eigen::Vector3d face_camera;          // centre of the visible face (camera frame, metres)
  Eigen::Vector3d surface_mean_camera;  // mean of the kept depth points
  Eigen::Vector3d normal_camera;        // plane normal of the kept points, pointing to the camera
  Eigen::Vector3d object_camera;        // face_camera pushed back by half the object's depth
  bool centred_on_outline = false;      // face_camera from the outline's centre ray
  int pixels = 0;                       // depth pixels kept
  double median_depth_m = 0.0;
  double plane_rms_m = 0.0;  // RMS distance of the kept points to their plane
};

// The centroid of the surface inside `outline` (scene pixels) from a CV_16UC1 depth image:
// depths within a band around the median (background and foreground pixels dropped) are back-
// projected and a plane fitted to them (refitted without the points off it); the face centre is
// where the ray through the outline's centre meets that plane (the mean of the points when the
// ray grazes it). `object_depth_m` (0 = unknown) moves it from the visible face to the middle of
// the object along the face normal. nullopt when too few depth pixels survive.
std::optional<Centroid> ObjectCentroid(const cv::Mat& depth, const Intrinsics& intrinsics,
                                       const std::array<cv::Point2f, 4>& outline,
                                       double object_depth_m, const CentroidOptions& options,
                                       std::string* why_not = nullptr);

// One detection placed in the map.
struct Observation {
  int object = -1;                                     // index into the database
  int64_t keyframe = 0;                                // frame id
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // map frame, metres
  int inliers = 0;                                     // homography inliers (a confidence)
};

struct FusionOptions {
  double radius_m = 0.3;     // observations within this of a cluster's centre join it
  int min_observations = 2;  // smaller clusters make no marker
};

struct FusedObject {
  int object = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // mean of the cluster
  double spread_m = 0.0;                               // RMS distance of members to position
  int observations = 0;                                // cluster members
  int dropped = 0;                                     // observations outside the cluster
  std::vector<int64_t> keyframes;                      // increasing, unique
};

// Per object: clusters of observations (greedy, the best-supported seed first, centres
// re-estimated as the medians of their members), the largest cluster kept, the rest dropped as
// outliers. Deterministic for any input order. Sorted by object index.
std::vector<FusedObject> FuseObservations(const std::vector<Observation>& observations,
                                          const FusionOptions& options);

}  // namespace strata::label
