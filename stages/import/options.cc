// strata-import's options described once: the subcommands' flags and the manifests' "options"
// come from these tables (common/options.h).
#include "common/options.h"

#include "stages/import/import.h"

namespace strata::import {

// In the manifest's order (so --laser comes first in --help); the manifest records the laser,
// odometry and maximum range as chosen and --corrected as whether the log is corrected
// (carmen.cc); the seed only for the synthetic odometry, with the noise (OdometryNoiseTable()).
const cli::OptionTable<CarmenOptions>& CarmenOptionTable() {
  using C = CarmenOptions;
  static const cli::OptionTable<C> table = {
      {"laser", "--laser", &C::laser,
       "auto|FLASER|ROBOTLASER1|RAWLASER1..4: the scan message to import"},
      {"corrected", "--corrected", &C::corrected,
       "auto|yes|no: a corrected (GMapping) log's FLASER poses become the ground truth; auto "
       "detects NEFF lines and re-anchoring ODOM lines"},
      {"odometry", "--odometry", &C::odometry,
       "auto|odom|laser-pose|increments|synthetic: ODOM lines, the laser messages' odometry pose, "
       "a corrected log's ODOM increments, or true increments with seeded noise"},
      {"time_offset_s", "--time-offset", &C::time_offset_s,
       "Seconds added to every stamp (Intel corrected log: 976052857.337)"},
      {"restamp_period_s", "--restamp", &C::restamp_period_s,
       "> 0: replace the stamps by scan index x PERIOD seconds (for logs whose stamps lost their "
       "precision)"},
      {"unordered_stamps", "--unordered-stamps", &C::unordered_stamps,
       "error|drop: a scan whose stamp does not increase is an error, or dropped (the longest "
       "increasing run of scans is kept)"},
      {"max_range_m", "--max-range", &C::max_range_m,
       "Readings at or beyond are no return, metres (0 = the message's maximum range; for FLASER "
       "the largest repeated reading)"},
      {"seed", "--seed", &C::seed, "Seed of the synthetic odometry noise"}};
  return table;
}

// The manifest's "odometry_noise" of a synthetic odometry.
const cli::OptionTable<OdometryNoise>& OdometryNoiseTable() {
  using N = OdometryNoise;
  static const cli::OptionTable<N> table = {
      {"trans_per_m", "--noise-trans", &N::trans_per_m,
       "Synthetic odometry: translation sigma per metre travelled"},
      {"rot_per_rad", "--noise-rot", &N::rot_per_rad,
       "Synthetic odometry: rotation sigma per radian turned"},
      {"rot_per_m", "--noise-rot-per-m", &N::rot_per_m,
       "Synthetic odometry: rotation sigma per metre travelled, rad/m"},
      {"scale_bias", "--noise-scale-bias", &N::scale_bias,
       "Synthetic odometry: systematic distance scale error (0.01 = +1 %)"},
      {"yaw_bias_per_m", "--noise-yaw-bias", &N::yaw_bias_per_m,
       "Synthetic odometry: systematic heading drift, rad per metre"}};
  return table;
}

// The options of tum and icl, in the manifest's order (the intrinsics as used, rgbd.cc); the
// files given are inputs, not options.
const cli::OptionTable<RgbdOptions>& RgbdOptionTable() {
  using R = RgbdOptions;
  static const cli::OptionTable<R> table = {
      {"preset", "--preset", &R::preset,
       "fr1|fr2|fr3 (TUM Kinect intrinsics, depth 5000/m) or icl (525/525/319.5/239.5, depth "
       "1000/m); default: intrinsics.txt in the folder"},
      {"width", "--width", &R::width, "Image width (0 = preset, intrinsics.txt or images)"},
      {"height", "--height", &R::height, "Image height"},
      {"fx", "--fx", &R::fx, "Focal length x, pixels (overrides the preset)"},
      {"fy", "--fy", &R::fy, "Focal length y, pixels"},
      {"cx", "--cx", &R::cx, "Principal point x, pixels"},
      {"cy", "--cy", &R::cy, "Principal point y, pixels"},
      {"depth_scale", "--depth-scale", &R::depth_scale,
       "Depth units per metre (TUM 5000, mm 1000)"},
      {"depth_max_m", "--depth-max", &R::depth_max_m,
       "Depths beyond are not trusted (0 = no limit)"},
      {"", "--associations", &R::associations,
       "Associations file 'stamp_rgb rgb stamp_depth depth' (default: rgb.txt + depth.txt, else "
       "associations.txt)",
       cli::kNotInManifest},
      {"groundtruth_mode", "--groundtruth-mode", &R::groundtruth_mode,
       "interpolate|nearest: ground truth at each frame stamp"},
      {"groundtruth_tolerance_s", "--groundtruth-tolerance", &R::groundtruth_tolerance_s,
       "Max gap in seconds to the ground-truth poses used for a frame"}};
  return table;
}

const cli::OptionTable<RgbdOptions>& TumOptionTable() {
  using R = RgbdOptions;
  static const cli::OptionTable<R> table = {
      {"tolerance_s", "--tolerance", &R::tolerance_s, "Max rgb-depth stamp difference, seconds"},
      {"", "--groundtruth", &R::groundtruth, "Ground truth (default: groundtruth.txt)",
       cli::kNotInManifest}};
  return table;
}

const cli::OptionTable<RgbdOptions>& IclOptionTable() {
  using R = RgbdOptions;
  static const cli::OptionTable<R> table = {
      {"", "--poses", &R::poses,
       "Poses: a Redwood .log trajectory or a TUM file (default: trajectory.log or "
       "groundtruth*.txt in the folder)",
       cli::kNotInManifest},
      {"fps", "--fps", &R::fps, "Frame rate for stamps when the index has none"}};
  return table;
}

// strata-import cut's window and its random re-basing (recorded only when a seed is given, cut.cc);
// --rebase x y yaw, three values, is registered and recorded by hand between the two.
const cli::OptionTable<CutOptions>& CutWindowTable() {
  using C = CutOptions;
  static const cli::OptionTable<C> table = {
      {"from_s", "--from", &C::from_s, "First stamp kept, s (the log's own stamps)"},
      {"to_s", "--to", &C::to_s, "Last stamp kept, s"}};
  return table;
}

const cli::OptionTable<CutOptions>& CutRandomRebaseTable() {
  using C = CutOptions;
  static const cli::OptionTable<C> table = {
      {"rebase_seed", "--rebase-seed", &C::rebase_seed,
       "Re-base to a pose drawn from this seed (x, y within --rebase-extent, any yaw); 0: no "
       "random re-basing"},
      {"rebase_extent_m", "--rebase-extent", &C::rebase_extent_m,
       "Random re-basing: |x|, |y| at most this, m"}};
  return table;
}

// In the manifest's order; a bag's topics and frames are recorded as chosen (bag.cc).
const cli::OptionTable<BagOptions>& BagOptionTable() {
  using B = BagOptions;
  static const cli::OptionTable<B> table = {
      {"scan_topic", "--scan-topic", &B::scan_topic,
       "sensor_msgs/LaserScan topic (default: the only one)"},
      {"odom_topic", "--odom-topic", &B::odom_topic,
       "nav_msgs/Odometry topic, or /tf for the odom -> base transform (default: the only "
       "Odometry topic, else /tf)"},
      {"rgb_topic", "--rgb-topic", &B::rgb_topic, "Colour Image or CompressedImage topic"},
      {"depth_topic", "--depth-topic", &B::depth_topic, "Depth Image or CompressedImage topic"},
      {"camera_info_topic", "--camera-info-topic", &B::camera_info_topic,
       "sensor_msgs/CameraInfo topic (default: the one of the images' frame)"},
      {"base_frame", "--base-frame", &B::base_frame,
       "Robot base frame (default: the odometry's child frame, else base_link or base_footprint "
       "in the TF tree)"},
      {"odom_frame", "--odom-frame", &B::odom_frame,
       "Odometry frame (default: the odometry's frame, else odom)"},
      {"unordered_stamps", "--unordered-stamps", &B::unordered_stamps,
       "error|drop: a header stamp that jumps (see --stamp-jump) or repeats is an error, or the "
       "message is dropped; messages merely out of order are sorted"},
      {"stamp_jump_s", "--stamp-jump", &B::stamp_jump_s,
       "Seconds: a header stamp this far before or after the previous message of its topic is a "
       "jump"},
      {"depth_scale", "--depth-scale", &B::depth_scale,
       "Units per metre of 16UC1 depth images (ROS: millimetres, 1000; a TUM recording's own "
       "PNGs: 5000)"},
      {"groundtruth_frame", "--groundtruth-frame", &B::groundtruth_frame,
       "A TF frame (e.g. a motion-capture 'world') whose transform to the base at each scan or "
       "RGB-D frame is written as the log's ground truth"},
      {"depth_max_m", "--depth-max", &B::depth_max_m,
       "Depths beyond this many metres are not trusted (0 = no limit; a bag's CameraInfo does not "
       "say)"},
      {"object_database", "--object-database", &B::object_database,
       "A folder of object folders (formats/objectdb/README.md, 'Source folder'), copied into the "
       "log for strata-label's markers (a bag holds none)",
       cli::kGivenInManifest, CLI::ExistingDirectory}};
  return table;
}

}  // namespace strata::import
