#pragma once
// strata-import: converts public recordings into a Strata log (formats/log/README.md).
//
//   strata-import carmen FILE --out DIR   CARMEN logs (.clf/.log, gzip or plain): FLASER,
//                                         ROBOTLASER1, RAWLASER1-4, ODOM; corrected logs give
//                                         ground truth
//   strata-import tum DIR --out DIR       TUM RGB-D folders (rgb.txt + depth.txt, or an
//                                         associations file; groundtruth.txt)
//   strata-import icl DIR --out DIR       ICL-NUIM / Redwood folders (mm depth, intrinsics.txt,
//                                         TUM poses or a Redwood .log trajectory)
//   strata-import g2o|toro FILE --out DIR pose graphs into a pose-graph folder (formats/posegraph)
//   strata-import bag PATH --out DIR      ROS 1 bags, rosbag2 folders / .db3 files, MCAP files
//                                         (LaserScan, Odometry or /tf, Image / CompressedImage +
//                                         CameraInfo; extrinsics from the TF tree); --list
//   strata-import cut LOG --out DIR       a strata log cut to a time window, its odometry
//                                         re-based to a given or random pose (the start pose
//                                         withheld: a session whose place is unknown)
//
// Spec of the conversions: stages/import/README.md. The output folder's manifest is written
// last; on any error nothing is left that passes for a log.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/options.h"

namespace strata::import {

struct OdometryNoise {
  double trans_per_m = 0.05;      // sigma of the translation error per metre travelled
  double rot_per_rad = 0.05;      // sigma of the rotation error per radian turned
  double rot_per_m = 0.01;        // sigma of the rotation error per metre travelled, rad/m
  double scale_bias = 0.01;       // systematic scale error of the travelled distance
  double yaw_bias_per_m = 0.002;  // systematic heading drift, rad per metre travelled
};

struct CarmenOptions {
  std::string corrected = "auto";  // auto|yes|no: a corrected log's FLASER poses are the truth
  std::string odometry = "auto";   // auto|odom|laser-pose|increments|synthetic (README)
  std::string laser = "auto";      // auto|FLASER|ROBOTLASER1|RAWLASER1..4: the scan message
  double time_offset_s = 0.0;      // added to every stamp (intel corrected: 976052857.337)
  double restamp_period_s = 0.0;   // > 0: stamps become index * period (stamps lost precision)
  std::string unordered_stamps = "error";  // error|drop: scans whose stamp does not increase
  double max_range_m = 0.0;  // readings at or beyond are no return (0 = from the data)
  uint64_t seed = 1;         // seed of the synthetic odometry noise
  OdometryNoise noise;       // synthetic odometry noise model
};

struct RgbdOptions {
  std::string preset;         // fr1|fr2|fr3 (TUM), icl (525/525/319.5/239.5, mm)
  int width = 0, height = 0;  // image size (0 = from the preset, intrinsics.txt or images)
  double fx = 0, fy = 0, cx = 0, cy = 0;         // pinhole intrinsics in pixels (0 = preset/file)
  double depth_scale = 0;                        // depth units per metre (0 = preset/file)
  double depth_max_m = 0;                        // depths beyond are not trusted (0 = no limit)
  std::filesystem::path associations;            // associations file (default: found in the folder)
  std::filesystem::path groundtruth;             // TUM ground truth (default: found in the folder)
  std::filesystem::path poses;                   // ICL: Redwood .log or TUM poses (default: found)
  double tolerance_s = 0.02;                     // max |stamp difference| for rgb-depth association
  std::string groundtruth_mode = "interpolate";  // interpolate|nearest
  double groundtruth_tolerance_s = 0.02;  // nearest: max gap; interpolate: max gap to each side
  double fps = 30.0;                      // ICL: stamps = frame index / fps when none are given
};

struct BagOptions {
  bool list = false;              // print the bag's topics and what the import would use
  std::string scan_topic;         // sensor_msgs/LaserScan topic ("" = the only one)
  std::string odom_topic;         // nav_msgs/Odometry topic, or "/tf" for the odom -> base TF
  std::string rgb_topic;          // colour Image / CompressedImage topic
  std::string depth_topic;        // depth Image / CompressedImage topic
  std::string camera_info_topic;  // sensor_msgs/CameraInfo topic
  std::string base_frame;         // robot base frame ("" = odometry's child frame, base_link, ...)
  std::string odom_frame;         // odometry frame ("" = odometry's frame, else "odom")
  std::string unordered_stamps = "error";  // error|drop: header stamps that jump or repeat
  double stamp_jump_s = 10.0;     // a stamp this far before/after the previous message is a jump
  double depth_scale = 1000.0;    // units per metre of 16UC1/mono16 depth (ROS: millimetres)
  std::string groundtruth_frame;  // TF frame whose transform to the base is the ground truth
  double depth_max_m = 0;         // depths beyond are not trusted (0 = no limit)
  std::filesystem::path object_database;  // a folder of object folders copied into the log
};

// strata-import cut: the part of a strata log in [from_s, to_s] (its own stamps, kept), the
// odometry re-based so that its first sample in the window is `rebase` (or a pose drawn from
// `rebase_seed`: x, y uniform in +-rebase_extent_m, yaw uniform in [-pi, pi)). Scans and RGB-D
// frames (images copied) in the window, the ground truth's rows in the window unchanged (its frame
// is the map's, not the odometry's), the object database copied.
struct CutOptions {
  double from_s = -1e300;         // first stamp kept
  double to_s = 1e300;            // last stamp kept
  std::vector<double> rebase;     // x y yaw (m, m, rad) of the first odometry sample, or empty
  uint64_t rebase_seed = 0;       // 0: no random re-basing
  double rebase_extent_m = 50.0;  // random re-basing: |x|, |y| at most this
};

struct Options {
  std::string source;           // carmen|tum|icl|g2o|toro|bag
  std::filesystem::path input;  // CARMEN file, or the RGB-D folder
  std::filesystem::path out;    // log folder to write; its manifest is written last
  CarmenOptions carmen;
  RgbdOptions rgbd;
  BagOptions bag;
  CutOptions cut;
};

// The flags of `strata-import carmen` and the manifest's options of a CARMEN log (options.cc).
const cli::OptionTable<CarmenOptions>& CarmenOptionTable();
const cli::OptionTable<OdometryNoise>& OdometryNoiseTable();
// The flags of tum and icl (RgbdOptionTable() and the subcommand's own) and their manifest's
// options (options.cc).
const cli::OptionTable<RgbdOptions>& RgbdOptionTable();
const cli::OptionTable<RgbdOptions>& TumOptionTable();
const cli::OptionTable<RgbdOptions>& IclOptionTable();
// The flags of `strata-import cut` but --rebase, and its manifest's "cut" (options.cc).
const cli::OptionTable<CutOptions>& CutWindowTable();
const cli::OptionTable<CutOptions>& CutRandomRebaseTable();
// The flags of `strata-import bag` and the manifest's options of a bag's log (options.cc).
const cli::OptionTable<BagOptions>& BagOptionTable();

// Converts options.input into a log in options.out. Throws Error (bad data: file and line) or
// UsageError (bad options). `tool` names the producer in the manifest.
void Run(const Options& options, const std::string& tool);

void ImportCarmen(const Options& options, const std::string& tool);
void ImportTum(const Options& options, const std::string& tool);
void ImportIcl(const Options& options, const std::string& tool);
// g2o (VERTEX_SE2/EDGE_SE2, VERTEX_SE3:QUAT/EDGE_SE3:QUAT) or TORO 2D graph -> pose-graph folder.
void ImportGraph(const Options& options, const std::string& tool);
// ROS 1 bag, rosbag2 folder or .db3, or MCAP file -> Strata log (README "ROS bags"); with
// options.bag.list prints the topics and the choice instead.
void ImportBag(const Options& options, const std::string& tool);
// A strata log (options.input) cut and re-based as options.cut says.
void CutLog(const Options& options, const std::string& tool);

}  // namespace strata::import
