#pragma once
// Standard point-cloud outputs (spec: formats/cloud/README.md), behind a small header so PCL and
// OctoMap stay in two translation units:
//   PCD (PCL): written binary_compressed with fields x y z rgba label; read in any of PCL's
//              encodings (ascii, binary, binary_compressed), organised or not, NaNs kept.
//   OctoMap:   .bt (OcTree, occupancy, binary) and .ot (ColorOcTree, full, with colours).
// Every file carries our format name and version (PCD: a header comment; OctoMap files have no
// room for one, the stage manifest lists them).
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace strata::cloud {

inline constexpr const char* kPcdFormat = "strata.cloud";
inline constexpr int kPcdVersion = 1;
// Labels of fused points.
inline constexpr uint32_t kLabelUnknown = 0;
inline constexpr uint32_t kLabelGround = 1;
inline constexpr uint32_t kLabelObstacle = 2;
// Readers refuse declared point counts above this before allocating.
inline constexpr uint64_t kMaxPoints = uint64_t{1} << 28;

struct Point {
  float x = 0, y = 0, z = 0;  // metres; NaN in organised clouds where there is no point
  uint8_t r = 0, g = 0, b = 0;
  uint32_t label = kLabelUnknown;
};

struct Cloud {
  std::vector<Point> points;
  uint32_t width = 0;      // points per row (organised) or the point count
  uint32_t height = 1;     // rows; 1 when unorganised
  bool has_rgb = false;    // read: the file had rgb or rgba
  bool has_label = false;  // read: the file had a label field
};

// Writes binary_compressed PCD (VERSION 0.7, FIELDS x y z rgba label: PCL's PointXYZRGBL, colour
// packed in a U32 as PCL does, alpha 255)
// atomically, with "# strata.cloud 1" and `comment` lines after the first header line.
void WritePcd(const std::filesystem::path& path, const Cloud& cloud, const std::string& comment);
// Reads any PCD PCL reads. x y z are required; rgb/rgba (packed U or F) and label optional.
// Errors name the file: unreadable header, missing fields, sizes that disagree with the file.
Cloud ReadPcd(const std::filesystem::path& path);

// The cells one scan changes, cast by OctoMapBuilder::Cast and applied by its Apply* calls.
class OctoMapScan {
 public:
  OctoMapScan();
  ~OctoMapScan();
  OctoMapScan(OctoMapScan&&) noexcept;
  OctoMapScan& operator=(OctoMapScan&&) noexcept;
  size_t free_cells() const;
  size_t occupied_cells() const;

 private:
  friend class OctoMapBuilder;
  struct Cells;
  std::unique_ptr<Cells> cells_;
};

// An occupancy map built by ray casting scans into a ColorOcTree; the OcTree of octomap.bt is
// an occupancy copy of it (octomap.cc says why that is the same bytes as an OcTree of its own).
class OctoMapBuilder {
 public:
  explicit OctoMapBuilder(double resolution_m, double max_range_m = -1.0);
  ~OctoMapBuilder();
  OctoMapBuilder(const OctoMapBuilder&) = delete;
  OctoMapBuilder& operator=(const OctoMapBuilder&) = delete;
  // Inserts one scan (map frame) seen from `origin`: free space along each ray, occupied at the
  // end; colours (r, g, b per point, or empty) are averaged into the colour tree. The same as
  // Cast, then ApplyColor.
  void InsertScan(const std::vector<Eigen::Vector3f>& points,
                  const std::vector<std::array<uint8_t, 3>>& colors, const Eigen::Vector3f& origin);
  // The ray casting of InsertScan (OctoMap's insertPointCloud with discretize: one ray per end
  // cell). Reads only the tree's geometry, never its nodes: calls may run in parallel with each
  // other and with ApplyColor. The colours are kept in the result for ApplyColor.
  OctoMapScan Cast(const std::vector<Eigen::Vector3f>& points,
                   const std::vector<std::array<uint8_t, 3>>& colors,
                   const Eigen::Vector3f& origin) const;
  // A cast scan into the tree (its cells, then the colour of every point), in the order
  // insertPointCloud updates them, so scans applied in their order give InsertScan's tree,
  // byte for byte. One call at a time.
  void ApplyColor(const OctoMapScan& scan);
  // Writes the occupancy tree (.bt, pruned, maximum likelihood) and the colour tree (.ot); the
  // leaf counts are the occupancy tree's (an occupancy copy of the colour tree, made when first
  // asked for after the last ApplyColor).
  void WriteBt(const std::filesystem::path& path);
  void WriteOt(const std::filesystem::path& path);
  size_t leaf_count() const;
  size_t occupied_leaf_count() const;

 private:
  struct Trees;
  std::unique_ptr<Trees> trees_;
  double max_range_m_;
};

// Reads a .bt file back: centres of the occupied leaves (for tests and evaluation).
std::vector<Eigen::Vector3d> ReadBtOccupied(const std::filesystem::path& path, double* resolution);

}  // namespace strata::cloud
