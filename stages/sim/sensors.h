#pragma once
// Sensor models on the ray-cast scene. Each measurement draws its noise from its own stream
// Rng(MixSeed(seed, stream, index)), so a frame's bytes depend only on (seed, frame index) and
// never on which thread renders it or in what order.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "stages/sim/scene.h"
#include "stages/sim/world.h"
#include "types/pose2.h"

namespace strata::sim {

enum Stream : uint64_t { kStreamLaser = 1, kStreamCamera = 2, kStreamOdometry = 3 };

// Noise-free laser ranges (metres, +inf beyond range_max) from the laser at map_from_laser.
std::vector<double> TrueLaserRanges(const Scene& scene, const LaserSpec& spec,
                                    const Pose2& map_from_laser);
// A Hokuyo-like scan: Gaussian range noise sigma = max(sigma_min, fraction * r), millimetre
// quantisation, +inf where nothing is within range_max.
std::vector<float> SimulateScan(const Scene& scene, const LaserSpec& spec,
                                const Pose2& map_from_base, Rng& rng);

struct RgbdImages {
  cv::Mat color;  // CV_8UC3 BGR
  cv::Mat depth;  // CV_16UC1, depth_scale units, 0 = no depth
};
// The true depth (metres along the optical axis, +inf = no surface) of every pixel.
cv::Mat TrueDepth(const Scene& scene, const CameraSpec& spec, const Pose2& map_from_base);
// A Kinect-v1-like frame: shaded textured colour with sensor noise; depth with
// sigma = coeff * z^2 noise, disparity quantisation, holes at grazing incidence, below
// depth_min and beyond depth_max (with a dropout ramp from depth_dropout_start_m).
RgbdImages SimulateRgbd(const Scene& scene, const CameraSpec& spec, const Pose2& map_from_base,
                        Rng& rng);

// Cumulative wheel odometry (odom_from_base, starting at the identity) for true poses sampled at
// the odometry rate: per increment, longitudinal noise with variance sigma_t^2 * distance, lateral
// slip, yaw noise with variance sigma_r^2 * |rotation| + sigma_rm^2 * distance, a distance scale
// bias and a yaw bias per metre.
std::vector<Pose2> SimulateOdometry(const std::vector<Pose2>& map_from_base,
                                    const OdometrySpec& spec, uint64_t seed);

// The camera's pose in the map for a base pose on the floor.
Eigen::Isometry3d MapFromCamera(const CameraSpec& spec, const Pose2& map_from_base);

}  // namespace strata::sim
