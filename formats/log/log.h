#pragma once
// Strata log v1: the input of the pipeline. A folder (spec: formats/log/README.md):
//
//   manifest.json    format "strata.log", version 1: sensors present, calibration, time base
//   odometry.txt     "# strata.odometry 1" then "stamp x y yaw" per line (cumulative
//                    wheel odometry, odom_from_base), stamps strictly increasing
//   scans.bin        binary file kind "SCAN" major 1: every laser scan (stamp + ranges)
//   rgbd.txt         "# strata.rgbd_index 1" then "stamp color_path depth_path" per line
//   rgbd/…           colour PNG/JPEG images and 16-bit depth PNGs (paths relative to the folder)
//   groundtruth.tum  optional true trajectory map_from_base (TUM format, formats/trajectory)
//   objects/         optional object database reference (path in the manifest)
//
// Stamps are seconds in the log's own time base (CARMEN ipc_timestamp, TUM stamps), kept as they
// are so results can be scored against benchmark files. Frames: `base` (robot base, z up, x
// forward), `laser`, `camera` (optical: z forward, x right, y down), `odom`, `map`.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "formats/trajectory/tum.h"
#include "types/pose2.h"

namespace strata {
class AtomicFileStream;  // common/file_stream.h
}  // namespace strata

namespace strata::log {

inline constexpr const char* kFormat = "strata.log";
inline constexpr int kVersion = 1;

struct LaserCalibration {
  Pose2 base_from_laser;           // mount pose of the laser on the base
  double mount_height_m = 0.0;     // height of the scan plane above the floor
  int beam_count = 0;              // ranges per scan
  double angle_min_rad = 0.0;      // angle of beam 0 in the laser frame (counter-clockwise)
  double angle_increment_rad = 0;  // angle between consecutive beams
  double range_min_m = 0.0;        // readings below are invalid
  double range_max_m = 0.0;        // readings at or beyond are "no return"
};

struct CameraCalibration {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pinhole intrinsics, pixels
  double depth_scale = 1000.0;            // depth image units per metre (TUM 5000, mm 1000)
  double depth_max_m = 0.0;               // depths beyond are not trusted (0 = no limit)
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
};

struct LogInfo {
  std::string name;                         // human name of the recording
  std::string source;                       // e.g. "carmen", "tum", "icl", "strata-sim"
  std::optional<LaserCalibration> laser;    // present when the log has laser scans
  std::optional<CameraCalibration> camera;  // present when the log has RGB-D frames
  bool has_odometry = false;
  bool has_ground_truth = false;
  std::string object_database;  // relative path of an object database, or empty
  // Added after the v1 contract (optional in the manifest, empty when absent):
  std::string time_base;        // what the stamps count, e.g. "unix" or "carmen ipc_timestamp"
  std::string odometry_source;  // where odometry comes from, e.g. "wheel encoders (ODOM)"
};

struct OdometrySample {
  double stamp = 0.0;
  Pose2 odom_from_base;  // cumulative wheel odometry
};

// A laser scan. Ranges are metres; a beam with no return is +infinity. NaN never appears.
struct LaserScan {
  double stamp = 0.0;
  std::vector<float> ranges;
};

struct RgbdFrame {
  double stamp = 0.0;
  std::string color_path;  // relative to the log folder
  std::string depth_path;  // relative to the log folder; 16-bit PNG in depth_scale units
};

// The sensor a run uses: `requested` if laser|visual, else what the log holds (laser first).
// Throws UsageError for unknown names, Error naming `manifest` if the log lacks the sensor.
std::string ResolveSensor(const std::string& requested, const LogInfo& info,
                          const std::filesystem::path& manifest);

// A log opened for reading: the manifest is parsed and checked at open; streams are read on
// request, each checked in full (stamps increasing, beam counts, finite values, paths inside
// the folder). Every error names the file and the line or byte offset.
class LogReader {
 public:
  explicit LogReader(std::filesystem::path dir);
  const LogInfo& info() const { return info_; }
  const std::filesystem::path& dir() const { return dir_; }
  const std::filesystem::path& manifest_path() const { return manifest_path_; }

  std::vector<OdometrySample> ReadOdometry() const;
  std::vector<LaserScan> ReadScans() const;
  std::vector<RgbdFrame> ReadRgbdIndex() const;
  // Loads images of a frame: colour as 8-bit BGR, depth as CV_16UC1. Throws Error naming the
  // file when missing or of the wrong size or type.
  cv::Mat LoadColor(const RgbdFrame& frame) const;
  cv::Mat LoadDepth(const RgbdFrame& frame) const;
  // The ground-truth trajectory file (TUM) if the log has one.
  std::optional<std::filesystem::path> GroundTruthPath() const;
  // The ground-truth trajectory, read and checked (formats/trajectory); empty when the log has
  // none.
  trajectory::Trajectory ReadGroundTruth() const;

 private:
  std::filesystem::path dir_;
  std::filesystem::path manifest_path_;
  LogInfo info_;
};

// Writes a log folder. Streams are written as they come (odometry and scans into temporary
// files, images under their names); Finish() puts the stream files in place atomically, then
// writes the manifest last. A writer destroyed without Finish() leaves no manifest (nor stream
// files), so the folder is never taken for a complete log.
class LogWriter {
 public:
  LogWriter(std::filesystem::path dir, LogInfo info);
  ~LogWriter();
  void AddOdometry(const OdometrySample& sample);
  void AddScan(LaserScan scan);
  // Writes rgbd/<index>-color.png and rgbd/<index>-depth.png (index = frame number, 6 digits).
  void AddRgbdFrame(double stamp, const cv::Mat& color_bgr, const cv::Mat& depth_u16);
  // Adds a frame whose image files the caller already placed inside the folder.
  void AddRgbdFrameFiles(const RgbdFrame& frame);
  // Writes the ground-truth trajectory into the folder as groundtruth.tum.
  void SetGroundTruth(const trajectory::Trajectory& truth);
  // Copies a TUM ground-truth trajectory file (a dataset's own) into the folder as
  // groundtruth.tum, after reading it: a malformed file is an Error naming its line.
  void SetGroundTruthFile(const std::filesystem::path& tum_file);
  // The producer and options to record in the manifest.
  void SetProvenance(const std::string& tool, const nlohmann::ordered_json& options);
  // Records an input file (role, path relative to the log folder, SHA-256) in the manifest.
  void AddInput(const std::filesystem::path& input, const std::string& role);
  // Free-form facts about how the log was made (counts, dropped readings), stored in the
  // manifest as "report". Must be deterministic.
  void SetReport(const nlohmann::ordered_json& report);
  void Finish();

 private:
  std::filesystem::path dir_;
  LogInfo info_;
  // The streams go to their files as they come (temporaries until Finish), so a writer holds
  // one scan at a time, not the log.
  void OpenOdometry();
  void OpenScans();
  std::unique_ptr<AtomicFileStream> odometry_file_, scans_file_;
  uint64_t odometry_count_ = 0, scan_count_ = 0;
  double last_odometry_stamp_ = 0, last_scan_stamp_ = 0;
  std::vector<RgbdFrame> frames_;
  std::string tool_;
  nlohmann::ordered_json options_;
  struct Input {
    std::string role, path, sha256;
  };
  std::vector<Input> inputs_;
  nlohmann::ordered_json report_;
  bool has_ground_truth_file_ = false;
  bool finished_ = false;
};

}  // namespace strata::log
