#include "formats/gltf/gltf.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <unordered_map>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/file_io.h"

namespace strata::gltf {
namespace {

using Json = nlohmann::ordered_json;

// glTF enumerations used here.
constexpr int kFloat = 5126;
constexpr int kArrayBuffer = 34962;
constexpr int kModePoints = 0;
constexpr int kModeLines = 1;
constexpr int kModeLineStrip = 3;
constexpr int kModeTriangles = 4;
constexpr int kNearest = 9728;
constexpr int kLinear = 9729;
constexpr int kClampToEdge = 33071;
constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;
constexpr uint32_t kChunkBin = 0x004E4942;
// Largest texture side every WebGL 2 implementation we target accepts.
constexpr int kMaxTextureSide = 16384;
// Bisection steps of the decimation voxel size (ratio of the final bracket: 2^(1/2^12)).
constexpr int kBisections = 12;

// sRGB 8-bit -> linear [0, 1] (glTF colours and COLOR_0 are linear).
double LinearFromSrgb(uint8_t v) {
  const double c = v / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

const std::array<float, 256>& LinearTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i)
      t[i] = static_cast<float>(LinearFromSrgb(static_cast<uint8_t>(i)));
    return t;
  }();
  return table;
}

Json LinearColour(Rgb8 c) {
  const auto& lin = LinearTable();
  return Json::array({lin[c.r], lin[c.g], lin[c.b], 1.0});
}

// Builds the JSON and the binary chunk together.
class GlbBuilder {
 public:
  explicit GlbBuilder(std::filesystem::path name) : name_(std::move(name)) {}

  // Appends raw bytes as a new bufferView (4-byte aligned); returns its index.
  int AddView(const void* data, size_t size, bool vertex_data) {
    while (bin_.size() % 4 != 0) bin_.push_back(0);
    Json view = Json::object();
    view["buffer"] = 0;
    view["byteOffset"] = bin_.size();
    view["byteLength"] = size;
    if (vertex_data) view["target"] = kArrayBuffer;
    const auto* bytes = static_cast<const uint8_t*>(data);
    bin_.insert(bin_.end(), bytes, bytes + size);
    views_.push_back(std::move(view));
    return static_cast<int>(views_.size()) - 1;
  }

  // A float VECn accessor over `values` (n floats per element), optionally with min/max.
  int AddFloatAccessor(const std::vector<float>& values, int n, bool with_bounds,
                       const char* name) {
    const size_t count = values.size() / n;
    const int view = AddView(values.data(), values.size() * sizeof(float), true);
    Json accessor = Json::object();
    accessor["bufferView"] = view;
    accessor["componentType"] = kFloat;
    accessor["count"] = count;
    accessor["type"] = n == 2 ? "VEC2" : "VEC3";
    if (with_bounds) {
      std::vector<float> lo(n, std::numeric_limits<float>::infinity());
      std::vector<float> hi(n, -std::numeric_limits<float>::infinity());
      for (size_t i = 0; i < count; ++i) {
        for (int k = 0; k < n; ++k) {
          lo[k] = std::min(lo[k], values[i * n + k]);
          hi[k] = std::max(hi[k], values[i * n + k]);
        }
      }
      accessor["max"] = Json::array();
      accessor["min"] = Json::array();
      for (int k = 0; k < n; ++k) {
        accessor["max"].push_back(static_cast<double>(hi[k]));
        accessor["min"].push_back(static_cast<double>(lo[k]));
      }
    }
    accessor["name"] = name;
    accessors_.push_back(std::move(accessor));
    return static_cast<int>(accessors_.size()) - 1;
  }

  // An unlit material with a constant colour or a texture.
  int AddMaterial(const char* name, Json base_colour_factor, int texture = -1) {
    Json material = Json::object();
    material["name"] = name;
    Json pbr = Json::object();
    pbr["baseColorFactor"] = std::move(base_colour_factor);
    if (texture >= 0) pbr["baseColorTexture"] = Json{{"index", texture}};
    pbr["metallicFactor"] = 0.0;
    pbr["roughnessFactor"] = 1.0;
    material["pbrMetallicRoughness"] = std::move(pbr);
    material["doubleSided"] = true;
    material["extensions"] = Json{{"KHR_materials_unlit", Json::object()}};
    materials_.push_back(std::move(material));
    return static_cast<int>(materials_.size()) - 1;
  }

  int AddMesh(const char* name, Json attributes, int mode, int material) {
    Json primitive = Json::object();
    primitive["attributes"] = std::move(attributes);
    primitive["material"] = material;
    primitive["mode"] = mode;
    Json mesh = Json::object();
    mesh["name"] = name;
    mesh["primitives"] = Json::array({std::move(primitive)});
    meshes_.push_back(std::move(mesh));
    return static_cast<int>(meshes_.size()) - 1;
  }

  int AddNode(Json node) {
    nodes_.push_back(std::move(node));
    return static_cast<int>(nodes_.size()) - 1;
  }
  Json& node(int index) { return nodes_[static_cast<size_t>(index)]; }

  Json& images() { return images_; }
  Json& samplers() { return samplers_; }
  Json& textures() { return textures_; }

  std::vector<uint8_t> Finish(Json asset, int root) {
    Json doc = Json::object();
    doc["asset"] = std::move(asset);
    if (!materials_.empty()) doc["extensionsUsed"] = Json::array({"KHR_materials_unlit"});
    doc["scene"] = 0;
    doc["scenes"] = Json::array({Json{{"name", "map"}, {"nodes", Json::array({root})}}});
    doc["nodes"] = nodes_;
    if (!meshes_.empty()) doc["meshes"] = meshes_;
    if (!materials_.empty()) doc["materials"] = materials_;
    if (!textures_.empty()) doc["textures"] = textures_;
    if (!images_.empty()) doc["images"] = images_;
    if (!samplers_.empty()) doc["samplers"] = samplers_;
    if (!accessors_.empty()) doc["accessors"] = accessors_;
    if (!views_.empty()) doc["bufferViews"] = views_;
    while (bin_.size() % 4 != 0) bin_.push_back(0);
    if (!bin_.empty()) doc["buffers"] = Json::array({Json{{"byteLength", bin_.size()}}});

    std::string json = doc.dump();
    while (json.size() % 4 != 0) json.push_back(' ');
    const uint64_t total =
        12 + 8 + json.size() + (bin_.empty() ? 0 : 8 + static_cast<uint64_t>(bin_.size()));
    if (total > std::numeric_limits<uint32_t>::max()) {
      throw ErrorInFile(name_, "scene is " + std::to_string(total) +
                                   " bytes, more than a GLB file can hold (4 GiB); lower "
                                   "max_scene_points");
    }
    std::vector<uint8_t> out;
    out.reserve(total);
    auto u32 = [&out](uint32_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
    };
    u32(kGlbMagic);
    u32(2);
    u32(static_cast<uint32_t>(total));
    u32(static_cast<uint32_t>(json.size()));
    u32(kChunkJson);
    out.insert(out.end(), json.begin(), json.end());
    if (!bin_.empty()) {
      u32(static_cast<uint32_t>(bin_.size()));
      u32(kChunkBin);
      out.insert(out.end(), bin_.begin(), bin_.end());
    }
    return out;
  }

 private:
  std::filesystem::path name_;
  std::vector<uint8_t> bin_;
  Json views_ = Json::array();
  Json accessors_ = Json::array();
  Json materials_ = Json::array();
  Json meshes_ = Json::array();
  Json nodes_ = Json::array();
  Json images_ = Json::array();
  Json samplers_ = Json::array();
  Json textures_ = Json::array();
};

bool Finite(const Eigen::Vector3d& p) { return p.allFinite(); }

void CheckFinite(const std::vector<Eigen::Vector3d>& points, const std::filesystem::path& name,
                 const std::string& layer) {
  for (size_t i = 0; i < points.size(); ++i) {
    if (!Finite(points[i])) {
      throw ErrorInFile(name,
                        layer + " point " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
}

void AppendGltf(std::vector<float>& out, const Eigen::Vector3d& map_point) {
  const Eigen::Vector3d g = GltfFromMap(map_point);
  out.push_back(static_cast<float>(g.x()));
  out.push_back(static_cast<float>(g.y()));
  out.push_back(static_cast<float>(g.z()));
}

// The grid as PNG bytes (top row = highest y) and the number of channels.
std::vector<uint8_t> GridPng(const SceneGrid& grid, const std::filesystem::path& name) {
  if (grid.width <= 0 || grid.height <= 0) {
    throw ErrorInFile(name, "scene grid is " + std::to_string(grid.width) + "x" +
                                std::to_string(grid.height) +
                                " cells; expected both sides >= 1 (or 0x0 with no pixels)");
  }
  if (grid.width > kMaxTextureSide || grid.height > kMaxTextureSide) {
    throw ErrorInFile(
        name, "scene grid is " + std::to_string(grid.width) + "x" + std::to_string(grid.height) +
                  " cells; a texture side must be <= " + std::to_string(kMaxTextureSide));
  }
  if (!(grid.resolution_m > 0.0) || !std::isfinite(grid.resolution_m) ||
      !grid.origin_m.allFinite()) {
    throw ErrorInFile(name, "scene grid needs a finite resolution > 0 and a finite origin");
  }
  const size_t cells = static_cast<size_t>(grid.width) * static_cast<size_t>(grid.height);
  const size_t bytes = grid.rgba_or_gray.size();
  const int channels = bytes == cells ? 1 : bytes == 3 * cells ? 3 : bytes == 4 * cells ? 4 : 0;
  if (channels == 0) {
    throw ErrorInFile(name, "scene grid has " + std::to_string(bytes) + " pixel bytes; expected " +
                                std::to_string(cells) + " (gray), " + std::to_string(3 * cells) +
                                " (RGB) or " + std::to_string(4 * cells) + " (RGBA) for " +
                                std::to_string(grid.width) + "x" + std::to_string(grid.height));
  }
  cv::Mat image(grid.height, grid.width, CV_8UC(channels));
  for (int row = 0; row < grid.height; ++row) {
    const uint8_t* src =
        grid.rgba_or_gray.data() + static_cast<size_t>(row) * grid.width * channels;
    std::memcpy(image.ptr(grid.height - 1 - row), src, static_cast<size_t>(grid.width) * channels);
  }
  if (channels == 3) cv::cvtColor(image, image, cv::COLOR_RGB2BGR);
  if (channels == 4) cv::cvtColor(image, image, cv::COLOR_RGBA2BGRA);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 6})) {
    throw ErrorInFile(name, "PNG encoding of the grid texture failed");
  }
  return png;
}

void AddGrid(GlbBuilder& b, const SceneGrid& grid, const GlbOptions& options,
             const std::filesystem::path& name, int root) {
  const std::vector<uint8_t> png = GridPng(grid, name);
  const int image_view = b.AddView(png.data(), png.size(), false);
  b.images().push_back(
      Json{{"bufferView", image_view}, {"mimeType", "image/png"}, {"name", "grid"}});
  b.samplers().push_back(Json{{"magFilter", kNearest},
                              {"minFilter", kLinear},
                              {"wrapS", kClampToEdge},
                              {"wrapT", kClampToEdge}});
  b.textures().push_back(Json{{"sampler", 0}, {"source", 0}, {"name", "grid"}});

  const double x0 = grid.origin_m.x();
  const double y0 = grid.origin_m.y();
  const double x1 = x0 + grid.width * grid.resolution_m;
  const double y1 = y0 + grid.height * grid.resolution_m;
  const double z = options.grid_z_m;
  // Two triangles, counter-clockwise seen from above (+z map, +y glTF). The image's top row is
  // the highest y, and glTF's uv (0, 0) is the image's top-left corner.
  const std::array<Eigen::Vector3d, 6> corners = {
      Eigen::Vector3d(x0, y0, z), Eigen::Vector3d(x1, y0, z), Eigen::Vector3d(x1, y1, z),
      Eigen::Vector3d(x0, y0, z), Eigen::Vector3d(x1, y1, z), Eigen::Vector3d(x0, y1, z)};
  std::vector<float> positions;
  std::vector<float> uvs;
  for (const Eigen::Vector3d& c : corners) {
    AppendGltf(positions, c);
    uvs.push_back(c.x() == x0 ? 0.0f : 1.0f);
    uvs.push_back(c.y() == y0 ? 1.0f : 0.0f);
  }
  const int position = b.AddFloatAccessor(positions, 3, true, "grid_positions");
  const int uv = b.AddFloatAccessor(uvs, 2, false, "grid_uvs");
  const int material = b.AddMaterial("grid", Json::array({1.0, 1.0, 1.0, 1.0}), 0);
  const int mesh =
      b.AddMesh("grid", Json{{"POSITION", position}, {"TEXCOORD_0", uv}}, kModeTriangles, material);
  Json extras = Json::object();
  extras["layer"] = "grid";
  extras["width"] = grid.width;
  extras["height"] = grid.height;
  extras["resolution_m"] = grid.resolution_m;
  extras["origin_m"] = Json::array({grid.origin_m.x(), grid.origin_m.y()});
  extras["z_m"] = z;
  const int node = b.AddNode(Json{{"name", kGridNode}, {"mesh", mesh}, {"extras", extras}});
  b.node(root)["children"].push_back(node);
}

void AddCloud(GlbBuilder& b, const std::vector<ScenePoint>& points, const GlbOptions& options,
              const std::filesystem::path& name, int root) {
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].p.allFinite()) {
      throw ErrorInFile(name, "cloud point " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
  double voxel_m = 0.0;
  const std::vector<size_t> kept = DecimatePoints(points, options.max_scene_points, &voxel_m);
  const auto& lin = LinearTable();
  std::vector<float> positions, rgb, labels;
  positions.reserve(3 * kept.size());
  rgb.reserve(3 * kept.size());
  labels.reserve(3 * kept.size());
  for (size_t i : kept) {
    const ScenePoint& q = points[i];
    const Eigen::Vector3f g = GltfFromMap(q.p);
    positions.insert(positions.end(), {g.x(), g.y(), g.z()});
    rgb.insert(rgb.end(), {lin[q.r], lin[q.g], lin[q.b]});
    const Rgb8 c = q.label == 0   ? kGroundColour
                   : q.label == 1 ? kObstacleColour
                                  : kOtherLabelColour;
    labels.insert(labels.end(), {lin[c.r], lin[c.g], lin[c.b]});
  }
  const int position = b.AddFloatAccessor(positions, 3, true, "cloud_positions");
  const int colour_rgb = b.AddFloatAccessor(rgb, 3, false, "cloud_rgb_colours");
  const int colour_labels = b.AddFloatAccessor(labels, 3, false, "cloud_label_colours");
  const int material = b.AddMaterial("points", Json::array({1.0, 1.0, 1.0, 1.0}));
  const int mesh_rgb = b.AddMesh(
      kCloudRgbNode, Json{{"POSITION", position}, {"COLOR_0", colour_rgb}}, kModePoints, material);
  const int mesh_labels =
      b.AddMesh(kCloudLabelsNode, Json{{"POSITION", position}, {"COLOR_0", colour_labels}},
                kModePoints, material);
  Json extras = Json::object();
  extras["layer"] = kCloudRgbNode;
  extras["points_total"] = points.size();
  extras["points_in_scene"] = kept.size();
  extras["decimation"] =
      Json{{"method", voxel_m > 0.0 ? "voxel_first_point" : "none"}, {"voxel_m", voxel_m}};
  const int node_rgb =
      b.AddNode(Json{{"name", kCloudRgbNode}, {"mesh", mesh_rgb}, {"extras", extras}});
  extras["layer"] = kCloudLabelsNode;
  auto colour = [](Rgb8 c) { return Json::array({c.r, c.g, c.b}); };
  extras["label_colours_srgb"] = Json{{"0_ground", colour(kGroundColour)},
                                      {"1_obstacle", colour(kObstacleColour)},
                                      {"other", colour(kOtherLabelColour)}};
  const int node_labels =
      b.AddNode(Json{{"name", kCloudLabelsNode}, {"mesh", mesh_labels}, {"extras", extras}});
  b.node(root)["children"].push_back(node_rgb);
  b.node(root)["children"].push_back(node_labels);
}

void AddMarkers(GlbBuilder& b, const std::vector<SceneMarker>& markers, const GlbOptions& options,
                const std::filesystem::path& name, int root) {
  for (size_t i = 0; i < markers.size(); ++i) {
    if (!Finite(markers[i].position_m)) {
      throw ErrorInFile(name, "marker " + std::to_string(i) + " ('" + markers[i].name +
                                  "') has a non-finite position");
    }
    if (markers[i].name.empty()) {
      throw ErrorInFile(name, "marker " + std::to_string(i) + " has an empty name");
    }
  }
  if (!(options.marker_size_m > 0.0) || !std::isfinite(options.marker_size_m)) {
    throw ErrorInFile(name, "marker size must be a finite number > 0");
  }
  // An octahedron centred on the marker, non-indexed triangles, in glTF axes (Y up).
  const float h = static_cast<float>(options.marker_size_m / 2);
  const std::array<Eigen::Vector3f, 6> v = {Eigen::Vector3f(h, 0, 0), Eigen::Vector3f(-h, 0, 0),
                                            Eigen::Vector3f(0, h, 0), Eigen::Vector3f(0, -h, 0),
                                            Eigen::Vector3f(0, 0, h), Eigen::Vector3f(0, 0, -h)};
  // Faces, counter-clockwise seen from outside.
  const int faces[8][3] = {{0, 2, 4}, {4, 2, 1}, {1, 2, 5}, {5, 2, 0},
                           {4, 3, 0}, {1, 3, 4}, {5, 3, 1}, {0, 3, 5}};
  std::vector<float> positions;
  for (const auto& f : faces) {
    for (int k : f) positions.insert(positions.end(), {v[k].x(), v[k].y(), v[k].z()});
  }
  const int position = b.AddFloatAccessor(positions, 3, true, "marker_positions");
  const int material = b.AddMaterial("marker", LinearColour(kMarkerColour));
  const int mesh = b.AddMesh("marker", Json{{"POSITION", position}}, kModeTriangles, material);
  const int group = b.AddNode(Json{{"name", kMarkersNode},
                                   {"children", Json::array()},
                                   {"extras", Json{{"layer", kMarkersNode}}}});
  for (const SceneMarker& marker : markers) {
    const Eigen::Vector3d g = GltfFromMap(marker.position_m);
    Json extras = Json::object();
    extras["name"] = marker.name;
    extras["position_m"] =
        Json::array({marker.position_m.x(), marker.position_m.y(), marker.position_m.z()});
    const int node = b.AddNode(Json{{"name", marker.name},
                                    {"mesh", mesh},
                                    {"translation", Json::array({g.x(), g.y(), g.z()})},
                                    {"extras", extras}});
    b.node(group)["children"].push_back(node);
  }
  b.node(root)["children"].push_back(group);
}

int AddPolyline(GlbBuilder& b, const std::vector<Eigen::Vector3d>& points, int mode,
                const char* node_name, Rgb8 colour, int root) {
  std::vector<float> positions;
  positions.reserve(3 * points.size());
  for (const Eigen::Vector3d& p : points) AppendGltf(positions, p);
  const std::string accessor_name = std::string(node_name) + "_positions";
  const int position = b.AddFloatAccessor(positions, 3, true, accessor_name.c_str());
  const int material = b.AddMaterial(node_name, LinearColour(colour));
  const int mesh = b.AddMesh(node_name, Json{{"POSITION", position}}, mode, material);
  Json extras = Json::object();
  extras["layer"] = node_name;
  extras["vertices"] = points.size();
  const int node = b.AddNode(Json{{"name", node_name}, {"mesh", mesh}, {"extras", extras}});
  b.node(root)["children"].push_back(node);
  return node;
}

// Later sessions' trajectories as children of the trajectory node (a group node of that name
// when session 0 has no strip), each in its session's colour.
void AddSessionTrajectories(GlbBuilder& b, const std::vector<SceneTrajectory>& trajectories,
                            int trajectory_node, int root) {
  int parent = trajectory_node;
  for (const SceneTrajectory& t : trajectories) {
    if (t.points.size() < 2) continue;  // a strip needs two vertices
    if (parent < 0) {
      parent = b.AddNode(Json{{"name", kTrajectoryNode},
                              {"children", Json::array()},
                              {"extras", Json{{"layer", kTrajectoryNode}}}});
      b.node(root)["children"].push_back(parent);
    }
    if (!b.node(parent).contains("children")) b.node(parent)["children"] = Json::array();
    const std::string name = std::string(kTrajectoryNode) + "_session" + std::to_string(t.session);
    const int node = AddPolyline(b, t.points, kModeLineStrip, name.c_str(),
                                 SessionTrajectoryColour(t.session), parent);
    b.node(node)["extras"]["layer"] = kTrajectoryNode;
    b.node(node)["extras"]["session"] = t.session;
  }
}

// The change regions: a group node with one child per region, its cells as flat quads
// (TRIANGLES, two per rectangle) in the colour of its kind.
void AddChanges(GlbBuilder& b, const std::vector<SceneChange>& changes, const GlbOptions& options,
                const std::filesystem::path& name, int root) {
  if (!std::isfinite(options.changes_z_m)) {
    throw ErrorInFile(name, "changes height must be a finite number");
  }
  for (size_t i = 0; i < changes.size(); ++i) {
    const SceneChange& c = changes[i];
    bool finite = std::isfinite(c.area_m2);
    for (const auto& [lo, hi] : c.rectangles) finite = finite && lo.allFinite() && hi.allFinite();
    if (!finite || c.rectangles.empty()) {
      throw ErrorInFile(
          name, "change region " + std::to_string(i) + " needs at least one rectangle, all finite");
    }
  }
  const int appeared = b.AddMaterial("changes_appeared", LinearColour(kAppearedColour));
  const int disappeared = b.AddMaterial("changes_disappeared", LinearColour(kDisappearedColour));
  int appeared_count = 0;
  for (const SceneChange& c : changes) appeared_count += c.appeared;
  Json group_extras = Json::object();
  group_extras["layer"] = kChangesNode;
  group_extras["regions"] = changes.size();
  group_extras["appeared"] = appeared_count;
  group_extras["disappeared"] = static_cast<int>(changes.size()) - appeared_count;
  group_extras["z_m"] = options.changes_z_m;
  auto colour = [](Rgb8 c) { return Json::array({c.r, c.g, c.b}); };
  group_extras["colours_srgb"] =
      Json{{"appeared", colour(kAppearedColour)}, {"disappeared", colour(kDisappearedColour)}};
  const int group = b.AddNode(
      Json{{"name", kChangesNode}, {"children", Json::array()}, {"extras", group_extras}});
  const double z = options.changes_z_m;
  for (const SceneChange& c : changes) {
    std::vector<float> positions;
    positions.reserve(18 * c.rectangles.size());
    for (const auto& [lo, hi] : c.rectangles) {
      // Counter-clockwise seen from above, as the grid's quad.
      for (const Eigen::Vector2d& p :
           {lo, Eigen::Vector2d(hi.x(), lo.y()), hi, lo, hi, Eigen::Vector2d(lo.x(), hi.y())}) {
        AppendGltf(positions, Eigen::Vector3d(p.x(), p.y(), z));
      }
    }
    const std::string node_name = "change_" + std::to_string(c.id);
    const int position = b.AddFloatAccessor(positions, 3, true, (node_name + "_positions").c_str());
    const int mesh = b.AddMesh(node_name.c_str(), Json{{"POSITION", position}}, kModeTriangles,
                               c.appeared ? appeared : disappeared);
    Json extras = Json::object();
    extras["id"] = c.id;
    extras["kind"] = c.appeared ? "appeared" : "disappeared";
    extras["from_session"] = c.from_session;
    extras["to_session"] = c.to_session;
    extras["area_m2"] = c.area_m2;
    const int node = b.AddNode(Json{{"name", node_name}, {"mesh", mesh}, {"extras", extras}});
    b.node(group)["children"].push_back(node);
  }
  b.node(root)["children"].push_back(group);
}

}  // namespace

std::vector<size_t> DecimatePoints(const std::vector<ScenePoint>& points, size_t max_points,
                                   double* voxel_m) {
  if (voxel_m != nullptr) *voxel_m = 0.0;
  std::vector<size_t> kept;
  if (max_points == 0 || points.size() <= max_points) {
    kept.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) kept[i] = i;
    return kept;
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const ScenePoint& q : points) {
    lo = lo.cwiseMin(q.p.cast<double>());
    hi = hi.cwiseMax(q.p.cast<double>());
  }
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-6);
  // Never so small a voxel that an index needs more than 20 bits per axis.
  const double smallest = extent.maxCoeff() / double(1 << 20);
  std::unordered_map<uint64_t, size_t> first;
  // Fills `first` with the first point of each voxel of size `voxel`; false as soon as more
  // than max_points voxels are occupied.
  auto fits = [&](double voxel) {
    first.clear();
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d rel = (points[i].p.cast<double>() - lo) / voxel;
      const uint64_t ix = static_cast<uint64_t>(std::floor(rel.x()));
      const uint64_t iy = static_cast<uint64_t>(std::floor(rel.y()));
      const uint64_t iz = static_cast<uint64_t>(std::floor(rel.z()));
      first.try_emplace((ix << 42) | (iy << 21) | iz, i);
      if (first.size() > max_points) return false;
    }
    return true;
  };
  // Bracket [small, large] with fits(large) and !fits(small), starting where the bounding box
  // would hold max_points voxels, then bisect the size geometrically.
  double large = std::max(std::cbrt(extent.prod() / static_cast<double>(max_points)), smallest);
  while (!fits(large)) large *= 2.0;
  double small = large / 2.0;
  while (small > smallest && fits(small)) {
    large = small;
    small /= 2.0;
  }
  if (small > smallest) {  // else even the smallest size tried fits (many equal points)
    for (int i = 0; i < kBisections; ++i) {
      const double mid = std::sqrt(small * large);
      (fits(mid) ? large : small) = mid;
    }
  }
  fits(large);  // refill `first` for the chosen size (true by construction)
  const double voxel = large;
  kept.reserve(first.size());
  for (const auto& [key, index] : first) kept.push_back(index);
  std::sort(kept.begin(), kept.end());
  if (voxel_m != nullptr) *voxel_m = voxel;
  return kept;
}

std::vector<uint8_t> EncodeGlb(const Scene& scene, const GlbOptions& options,
                               const std::filesystem::path& name) {
  CheckFinite(scene.trajectory, name, "trajectory");
  CheckFinite(scene.path, name, "path");
  for (const SceneTrajectory& t : scene.session_trajectories) {
    CheckFinite(t.points, name, "session " + std::to_string(t.session) + " trajectory");
  }
  for (size_t i = 0; i < scene.loop_closures.size(); ++i) {
    if (!Finite(scene.loop_closures[i].first) || !Finite(scene.loop_closures[i].second)) {
      throw ErrorInFile(name, "loop closure " + std::to_string(i) + " has a non-finite end");
    }
  }
  if (!scene.asset_extras.is_object()) {
    throw ErrorInFile(name, "asset extras must be a JSON object");
  }

  GlbBuilder b(name);
  const int root = b.AddNode(Json{{"name", kRootNode}, {"children", Json::array()}});
  const SceneGrid& grid = scene.grid;
  const bool no_grid = grid.width == 0 && grid.height == 0 && grid.rgba_or_gray.empty();
  if (!no_grid) AddGrid(b, grid, options, name, root);
  if (!scene.points.empty()) AddCloud(b, scene.points, options, name, root);
  if (!scene.markers.empty()) AddMarkers(b, scene.markers, options, name, root);
  // A strip needs two vertices to draw anything; a single pose is not drawn.
  int trajectory_node = -1;
  if (scene.trajectory.size() >= 2) {
    trajectory_node =
        AddPolyline(b, scene.trajectory, kModeLineStrip, kTrajectoryNode, kTrajectoryColour, root);
  }
  AddSessionTrajectories(b, scene.session_trajectories, trajectory_node, root);
  if (!scene.loop_closures.empty()) {
    std::vector<Eigen::Vector3d> ends;
    ends.reserve(2 * scene.loop_closures.size());
    for (const auto& [a, c] : scene.loop_closures) {
      ends.push_back(a);
      ends.push_back(c);
    }
    AddPolyline(b, ends, kModeLines, kLoopClosuresNode, kLoopClosureColour, root);
  }
  if (scene.path.size() >= 2) {
    AddPolyline(b, scene.path, kModeLineStrip, kPathNode, kPathColour, root);
  }
  if (!scene.changes.empty()) AddChanges(b, scene.changes, options, name, root);
  if (b.node(root)["children"].empty()) b.node(root).erase("children");

  Json asset = Json::object();
  asset["generator"] = options.generator;
  asset["version"] = "2.0";
  Json extras = Json::object();
  extras["format"] = kFormat;
  extras["version"] = kVersion;
  extras["frame"] = "map frame (right-handed, Z up) stored in glTF axes: gltf = (x, z, -y)";
  extras["units"] = "m";
  for (const auto& [key, value] : scene.asset_extras.items()) {
    if (extras.contains(key)) {
      throw ErrorInFile(name, "asset extras must not set '" + key + "' (the writer sets it)");
    }
    extras[key] = value;
  }
  asset["extras"] = std::move(extras);
  return b.Finish(std::move(asset), root);
}

void WriteGlb(const std::filesystem::path& path, const Scene& scene, const GlbOptions& options) {
  const std::vector<uint8_t> bytes = EncodeGlb(scene, options, path);
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void WriteGlb(const std::filesystem::path& path, const Scene& scene, size_t max_scene_points) {
  GlbOptions options;
  options.max_scene_points = max_scene_points;
  WriteGlb(path, scene, options);
}

}  // namespace strata::gltf
