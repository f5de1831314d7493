// strata-import's options described once: the subcommands' flags and the manifests' "options"
// come from these tables (common/options.h).
#include "common/options.h"

#include "stages/import/import.h"

namespace strata::import {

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
