#pragma once
// The object database feature file (spec: formats/objectdb/README.md): every object of the
// database with its metadata and, per reference image ("view"), ORB keypoints and descriptors
// computed on a pyramid of that image, mapped back to reference-image pixel coordinates, and
// the outline of the object in that image. Written by `strata-label build-db`, read by
// `strata-label`.
//
// Binary file kind "OBJD", major 1 (common/binary.h). Little-endian, field by field.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace strata::objectdb {

inline constexpr const char* kKind = "OBJD";
inline constexpr uint8_t kMajor = 1;
inline constexpr uint16_t kMinor = 0;
// The manifest of a built database folder.
inline constexpr const char* kManifestFormat = "strata.objectdb";
inline constexpr int kManifestVersion = 1;
inline constexpr const char* kFileName = "objects.odb";
// ORB descriptors are 256 bits.
inline constexpr int kDescriptorBytes = 32;
// Limits a reader enforces before allocating.
inline constexpr uint32_t kMaxImageSide = 1 << 15;
inline constexpr uint32_t kMaxNameLength = 256;

// One synthetic image of the reference the features were computed on: the reference rotated
// by angle_deg, compressed by `tilt` along the rotated x axis (affine simulation of an oblique
// view, as ASIFT does) and resized by `scale`.
struct Level {
  double scale = 1.0;
  double tilt = 1.0;
  double angle_deg = 0.0;
  bool operator==(const Level&) const = default;
};

// How the features were computed (recorded so a detector can use matching settings).
struct FeatureSettings {
  std::string detector = "ORB";    // feature type; v1 knows only "ORB"
  std::vector<Level> levels;       // the synthetic images of each reference image
  int32_t features_per_level = 0;  // ORB nfeatures on each level
  int32_t fast_threshold = 0;      // ORB FAST threshold
};

// One reference image of an object.
struct View {
  std::string source;  // image file name inside the object's folder
  int32_t width = 0;   // reference image size, pixels
  int32_t height = 0;
  std::array<cv::Point2f, 4> outline;  // object corners in the image, clockwise from top-left
  // Keypoints in reference-image pixels (pixel centres at integers); `octave` holds the index
  // into FeatureSettings::levels of the level the keypoint was found on; `pt` is mapped back
  // into the reference image and `size` divided by the level's scale.
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // keypoints.size() x kDescriptorBytes, CV_8UC1
};

struct Object {
  std::string name;                  // the object's folder name: what the user says
  std::vector<std::string> aliases;  // other names for voice commands
  // Physical size of the imaged face in metres (0 = unknown): width along the reference
  // image's x axis, height along its y axis; depth is the extent perpendicular to it.
  double width_m = 0.0;
  double height_m = 0.0;
  double depth_m = 0.0;
  std::vector<View> views;
};

struct Database {
  FeatureSettings settings;
  std::vector<Object> objects;  // sorted by name, names unique
};

// Serialises the payload (without the binary header).
std::vector<uint8_t> EncodePayload(const Database& database);
// Writes the feature file atomically.
void WriteDatabase(const std::filesystem::path& path, const Database& database);
// Reads and checks a feature file; every error names the file and the byte offset.
Database ReadDatabase(const std::filesystem::path& path);
// Same checks on bytes already in memory (tests, fuzzing).
Database DecodeDatabase(std::vector<uint8_t> bytes, const std::filesystem::path& name);

}  // namespace strata::objectdb
