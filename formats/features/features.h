#pragma once
// The RGB-D keyframe files written by strata-extract (spec: formats/features/README.md):
//
//   features.feat   kind "FEAT" major 1: the camera intrinsics, then per keyframe its node id,
//                   stamp, ORB keypoints with 32-byte descriptors and the 3D point of each
//                   keypoint in the camera frame (from depth; invalid ones flagged).
//   clouds/<id>.ncl kind "NCLD" major 1: one voxel-subsampled coloured cloud of one node, in the
//                   camera frame (one file per node so fusion streams them one at a time).
//
// Camera frame: optical (z forward, x right, y down), metres. Little-endian, field by field.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <istream>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/manifest.h"

#include "types/descriptor.h"

namespace strata::features {

inline constexpr const char* kKind = "FEAT";
inline constexpr const char* kCloudKind = "NCLD";
inline constexpr uint8_t kMajor = 1;
inline constexpr uint16_t kMinor = 0;
// Manifest of an extract output folder.
inline constexpr const char* kManifestFormat = "strata.features";
inline constexpr int kManifestVersion = 1;
inline constexpr const char* kFileName = "features.feat";
inline constexpr const char* kCloudFolder = "clouds";
// Limits a reader enforces before allocating.
inline constexpr uint32_t kMaxImageSide = 1 << 15;
inline constexpr uint64_t kMaxKeypoints = 1 << 20;

struct Intrinsics {
  int32_t width = 0;  // image size, pixels
  int32_t height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pinhole, pixels
};

struct Keypoint {
  float x = 0, y = 0;  // pixel position (pixel centres at integers), level-0 coordinates
  float size = 0;      // diameter of the meaningful neighbourhood, pixels
  float angle = 0;     // orientation, degrees in [0, 360)
  float response = 0;  // detector response (Harris score for ORB)
  int32_t octave = 0;  // pyramid level it was detected at
};

struct Keyframe {
  int64_t node_id = 0;      // pose-graph node id; strictly increasing within a file
  double stamp = 0.0;       // seconds, log time base
  int64_t frame_index = 0;  // index of the frame in the log's rgbd index
  std::vector<Keypoint> keypoints;
  std::vector<visual::Descriptor> descriptors;  // one per keypoint
  std::vector<uint8_t> valid;                   // 1 when the keypoint has a depth within range
  std::vector<Eigen::Vector3f> points;          // camera frame, metres; (0,0,0) when invalid
};

struct FeatureFile {
  Intrinsics intrinsics;
  std::vector<Keyframe> keyframes;
};

struct NodeCloud {
  int64_t node_id = 0;
  double stamp = 0.0;
  float voxel_m = 0.0f;                        // voxel edge the cloud was subsampled with
  std::vector<Eigen::Vector3f> points;         // camera frame, metres, finite
  std::vector<std::array<uint8_t, 3>> colors;  // r, g, b per point
};

std::vector<uint8_t> EncodeFeatures(const FeatureFile& file);
void WriteFeatures(const std::filesystem::path& path, const FeatureFile& file);
FeatureFile ReadFeatures(const std::filesystem::path& path);
FeatureFile DecodeFeatures(std::vector<uint8_t> bytes, const std::filesystem::path& name);

// features.feat written one keyframe at a time, byte for byte what WriteFeatures writes for the
// same keyframes: the header and the camera record first, each keyframe record as it is added,
// the header's payload size patched in Finish (the stream must be seekable). Memory: one record.
class FeatureWriter {
 public:
  FeatureWriter(std::ostream& out, const Intrinsics& intrinsics, uint64_t keyframe_count);
  // Node ids strictly increasing; Error past keyframe_count or on a malformed keyframe.
  void Add(const Keyframe& keyframe);
  // Error unless exactly keyframe_count keyframes were added.
  void Finish();
  uint64_t added() const { return added_; }

 private:
  std::ostream& out_;
  uint64_t count_;
  uint64_t added_ = 0;
  uint64_t payload_bytes_ = 0;
  int64_t last_node_id_ = -1;
};

// Writes `path` atomically through a FeatureWriter that `produce` fills (then Finish).
void WriteFeaturesStreamed(const std::filesystem::path& path, const Intrinsics& intrinsics,
                           uint64_t keyframe_count,
                           const std::function<void(FeatureWriter&)>& produce);

// features.feat read one keyframe at a time, with every check of DecodeFeatures and the same
// errors (file, byte offset, what was expected); memory: one keyframe record. With `sha256`
// (lower-case hex) the file's digest is computed as it is read and compared after the last
// keyframe: Next returns false only when the whole file was read, its end and digest checked.
class FeatureStream {
 public:
  // Reads the header, the camera record and the keyframe count.
  explicit FeatureStream(const std::filesystem::path& path, std::string sha256 = {});
  // Same on a stream of `size` bytes; `name` in error messages (tests, fuzzing).
  FeatureStream(std::unique_ptr<std::istream> in, uint64_t size, std::filesystem::path name,
                std::string sha256 = {});
  ~FeatureStream();
  FeatureStream(FeatureStream&&) noexcept;
  FeatureStream& operator=(FeatureStream&&) noexcept;

  const Intrinsics& intrinsics() const;
  uint64_t keyframe_count() const;  // as declared by the file
  uint64_t keyframes_read() const;
  const std::filesystem::path& name() const;
  // The next keyframe into *keyframe; false after the last one (see above).
  bool Next(Keyframe* keyframe);

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// ReadExtractFolder as a stream: the manifest read and checked (into *manifest), the features
// file opened; its SHA-256 is checked against the manifest as it is read.
FeatureStream OpenExtractFolder(const std::filesystem::path& dir, Manifest* manifest = nullptr);

std::vector<uint8_t> EncodeNodeCloud(const NodeCloud& cloud);
void WriteNodeCloud(const std::filesystem::path& path, const NodeCloud& cloud);
NodeCloud ReadNodeCloud(const std::filesystem::path& path);
NodeCloud DecodeNodeCloud(std::vector<uint8_t> bytes, const std::filesystem::path& name);
// The extract manifest's "base_from_camera" ({"translation": [3], "rotation_xyzw": [4]}), or
// identity when absent; Error naming `manifest_path` when malformed.
Eigen::Isometry3d BaseFromCamera(const Manifest& manifest,
                                 const std::filesystem::path& manifest_path);
Json IsometryToJson(const Eigen::Isometry3d& t);

// The features file of an extract folder, its SHA-256 checked against the manifest.
FeatureFile ReadExtractFolder(const std::filesystem::path& dir, Manifest* manifest = nullptr);

// clouds/<node id, 6 digits>.ncl
std::string NodeCloudPath(int64_t node_id);

}  // namespace strata::features
