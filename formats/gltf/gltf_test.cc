// Unit tests of the glTF scene writer. The files are read back with tinygltf (an independent
// reader), so the checks do not trust our own layout code.
#include "formats/gltf/gltf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <tuple>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

namespace strata::gltf {
namespace {

// Decodes embedded images with OpenCV (Debian's tinygltf ships without stb_image).
bool LoadImage(tinygltf::Image* image, const int, std::string* err, std::string*, int, int,
               const unsigned char* bytes, int size, void*) {
  const cv::Mat raw(1, size, CV_8UC1, const_cast<unsigned char*>(bytes));
  cv::Mat decoded = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (decoded.empty()) {
    *err = "imdecode failed";
    return false;
  }
  image->width = decoded.cols;
  image->height = decoded.rows;
  image->component = decoded.channels();
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(decoded.datastart, decoded.dataend);
  return true;
}

tinygltf::Model Load(const std::vector<uint8_t>& glb) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(LoadImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromMemory(&model, &err, &warn, glb.data(),
                                              static_cast<unsigned int>(glb.size()));
  EXPECT_TRUE(ok) << err;
  EXPECT_EQ(warn, "");
  return model;
}

const tinygltf::Node& NodeNamed(const tinygltf::Model& model, const std::string& name) {
  for (const tinygltf::Node& node : model.nodes) {
    if (node.name == name) return node;
  }
  throw std::runtime_error("no node " + name);
}

// The float VECn elements of an accessor.
std::vector<std::vector<float>> Floats(const tinygltf::Model& model, int accessor_index) {
  const tinygltf::Accessor& accessor = model.accessors[accessor_index];
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  const int n = tinygltf::GetNumComponentsInType(accessor.type);
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  const uint8_t* base =
      model.buffers[view.buffer].data.data() + view.byteOffset + accessor.byteOffset;
  const size_t stride = view.byteStride != 0 ? view.byteStride : n * sizeof(float);
  std::vector<std::vector<float>> out(accessor.count, std::vector<float>(n));
  for (size_t i = 0; i < accessor.count; ++i) std::memcpy(out[i].data(), base + i * stride, n * 4);
  return out;
}

int PositionOf(const tinygltf::Model& model, const std::string& node) {
  return model.meshes[NodeNamed(model, node).mesh].primitives[0].attributes.at("POSITION");
}

Scene SmallScene() {
  Scene scene;
  scene.grid.width = 4;
  scene.grid.height = 3;
  scene.grid.resolution_m = 0.5;
  scene.grid.origin_m = {-1.0, 2.0};
  for (int i = 0; i < 12; ++i) scene.grid.rgba_or_gray.push_back(static_cast<uint8_t>(20 * i));
  scene.points = {{{1.0f, 2.0f, 3.0f}, 255, 128, 0, 1}, {{0.5f, -1.0f, 0.0f}, 10, 20, 30, 0}};
  scene.markers = {{"kitchen", {1.0, 2.0, 3.0}}, {"door", {-4.0, 0.5, 0.0}}};
  scene.trajectory = {{0, 0, 0}, {1, 0, 0}, {1, 2, 0}};
  scene.loop_closures = {{{0, 0, 0}, {1, 2, 0}}};
  scene.path = {{0, 0, 0}, {0, 5, 0}};
  scene.asset_extras["producer"] = "gltf_test";
  return scene;
}

TEST(Gltf, MapZUpPointLandsAtXZMinusYInGltf) {
  const Eigen::Vector3d g = GltfFromMap(Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(g, Eigen::Vector3d(1.0, 3.0, -2.0));
  // A rotation: +x stays, map +z (up) is glTF +y (up), map +y (left of +x) is glTF -z.
  const tinygltf::Model model = Load(EncodeGlb(SmallScene(), GlbOptions{}));

  // Marker "kitchen" at map (1, 2, 3): node translation (1, 3, -2); extras keep the map frame.
  const tinygltf::Node& kitchen = NodeNamed(model, "kitchen");
  ASSERT_EQ(kitchen.translation.size(), 3u);
  EXPECT_EQ(kitchen.translation[0], 1.0);
  EXPECT_EQ(kitchen.translation[1], 3.0);
  EXPECT_EQ(kitchen.translation[2], -2.0);
  EXPECT_EQ(kitchen.extras.Get("name").Get<std::string>(), "kitchen");
  EXPECT_EQ(kitchen.extras.Get("position_m").Get(1).GetNumberAsDouble(), 2.0);

  // Cloud point 0 at map (1, 2, 3) is glTF (1, 3, -2); its true colour is linear sRGB.
  const auto cloud = Floats(model, PositionOf(model, kCloudRgbNode));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud[0], (std::vector<float>{1.0f, 3.0f, -2.0f}));
  EXPECT_EQ(cloud[1], (std::vector<float>{0.5f, 0.0f, 1.0f}));
  const auto& prim = model.meshes[NodeNamed(model, kCloudRgbNode).mesh].primitives[0];
  EXPECT_EQ(prim.mode, TINYGLTF_MODE_POINTS);
  const auto colours = Floats(model, prim.attributes.at("COLOR_0"));
  EXPECT_FLOAT_EQ(colours[0][0], 1.0f);
  EXPECT_NEAR(colours[0][1], 0.2158605, 1e-6);  // sRGB 128 -> linear
  EXPECT_FLOAT_EQ(colours[0][2], 0.0f);
  // The label node shares the positions and colours obstacle red / ground green.
  const auto& labels = model.meshes[NodeNamed(model, kCloudLabelsNode).mesh].primitives[0];
  EXPECT_EQ(labels.attributes.at("POSITION"), prim.attributes.at("POSITION"));
  const auto label_colours = Floats(model, labels.attributes.at("COLOR_0"));
  EXPECT_NEAR(label_colours[0][0], std::pow((229 / 255.0 + 0.055) / 1.055, 2.4), 1e-6);
  EXPECT_NEAR(label_colours[1][1], std::pow((204 / 255.0 + 0.055) / 1.055, 2.4), 1e-6);

  // Trajectory: map (1, 2, 0) -> glTF (1, 0, -2), as a LINE_STRIP.
  const auto trajectory = Floats(model, PositionOf(model, kTrajectoryNode));
  ASSERT_EQ(trajectory.size(), 3u);
  EXPECT_EQ(trajectory[2], (std::vector<float>{1.0f, 0.0f, -2.0f}));
  EXPECT_EQ(model.meshes[NodeNamed(model, kTrajectoryNode).mesh].primitives[0].mode,
            TINYGLTF_MODE_LINE_STRIP);
  EXPECT_EQ(model.meshes[NodeNamed(model, kLoopClosuresNode).mesh].primitives[0].mode,
            TINYGLTF_MODE_LINE);
  EXPECT_EQ(Floats(model, PositionOf(model, kPathNode))[1], (std::vector<float>{0, 0, -5}));
}

TEST(Gltf, GridQuadCornersUvsAndTextureRowsMatchTheGrid) {
  const Scene scene = SmallScene();
  const tinygltf::Model model = Load(EncodeGlb(scene, GlbOptions{}));
  const auto& prim = model.meshes[NodeNamed(model, kGridNode).mesh].primitives[0];
  const auto positions = Floats(model, prim.attributes.at("POSITION"));
  const auto uvs = Floats(model, prim.attributes.at("TEXCOORD_0"));
  ASSERT_EQ(positions.size(), 6u);
  // Vertex 0: the grid's lower-left corner, map (-1, 2, -0.01) -> glTF (-1, -0.01, -2), which is
  // the image's bottom-left pixel: uv (0, 1). Vertex 2: map (1, 3.5) -> glTF (1, z, -3.5), uv (1,
  // 0).
  EXPECT_EQ(positions[0], (std::vector<float>{-1.0f, -0.01f, -2.0f}));
  EXPECT_EQ(uvs[0], (std::vector<float>{0.0f, 1.0f}));
  EXPECT_EQ(positions[2], (std::vector<float>{1.0f, -0.01f, -3.5f}));
  EXPECT_EQ(uvs[2], (std::vector<float>{1.0f, 0.0f}));
  // The triangles face up (+y in glTF): cross product of the edges.
  const Eigen::Vector3f a(positions[0].data()), b(positions[1].data()), c(positions[2].data());
  EXPECT_GT((b - a).cross(c - a).y(), 0.0f);

  ASSERT_EQ(model.images.size(), 1u);
  const tinygltf::Image& image = model.images[0];
  EXPECT_EQ(image.mimeType, "image/png");
  ASSERT_EQ(image.width, 4);
  ASSERT_EQ(image.height, 3);
  ASSERT_EQ(image.component, 1);
  // Image row 0 (top) is grid row 2 (highest y).
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 4; ++col) {
      EXPECT_EQ(image.image[row * 4 + col], scene.grid.rgba_or_gray[(2 - row) * 4 + col]);
    }
  }
  const tinygltf::Material& material = model.materials[model.textures[0].source >= 0 ? 0 : 0];
  EXPECT_EQ(material.name, "grid");
  EXPECT_TRUE(material.extensions.count("KHR_materials_unlit"));
}

TEST(Gltf, ChangeRegionsAreFlatQuadsNamedByIdInTheirKindsColour) {
  Scene scene;
  SceneChange gone{7, false, 0, 2, 0.75, {}};
  gone.rectangles = {{{1.0, 2.0}, {1.5, 3.0}}, {{1.0, 3.0}, {2.0, 3.5}}};
  SceneChange appeared{8, true, 1, 2, 0.25, {{{-1.0, 0.0}, {-0.5, 0.5}}}};
  scene.changes = {gone, appeared};
  GlbOptions options;
  const tinygltf::Model model = Load(EncodeGlb(scene, options));
  const tinygltf::Node& group = NodeNamed(model, kChangesNode);
  ASSERT_EQ(group.children.size(), 2u);
  EXPECT_EQ(model.nodes[group.children[0]].name, "change_7");
  EXPECT_EQ(model.nodes[group.children[1]].name, "change_8");
  EXPECT_EQ(group.extras.Get("regions").GetNumberAsInt(), 2);
  EXPECT_EQ(group.extras.Get("appeared").GetNumberAsInt(), 1);
  const tinygltf::Node& node = NodeNamed(model, "change_7");
  EXPECT_EQ(node.extras.Get("kind").Get<std::string>(), "disappeared");
  EXPECT_EQ(node.extras.Get("from_session").GetNumberAsInt(), 0);
  EXPECT_EQ(node.extras.Get("to_session").GetNumberAsInt(), 2);
  EXPECT_EQ(node.extras.Get("area_m2").GetNumberAsDouble(), 0.75);
  // Two triangles per rectangle at map z 0.02: map (1, 2) -> glTF (1, 0.02, -2); facing up.
  const auto& prim = model.meshes[node.mesh].primitives[0];
  EXPECT_EQ(prim.mode, TINYGLTF_MODE_TRIANGLES);
  const auto positions = Floats(model, prim.attributes.at("POSITION"));
  ASSERT_EQ(positions.size(), 12u);
  EXPECT_EQ(positions[0], (std::vector<float>{1.0f, 0.02f, -2.0f}));
  EXPECT_EQ(positions[2], (std::vector<float>{1.5f, 0.02f, -3.0f}));
  EXPECT_EQ(positions[8], (std::vector<float>{2.0f, 0.02f, -3.5f}));
  for (size_t t = 0; t < positions.size(); t += 3) {
    const Eigen::Vector3f a(positions[t].data()), b(positions[t + 1].data()),
        c(positions[t + 2].data());
    EXPECT_GT((b - a).cross(c - a).y(), 0.0f) << "triangle " << t / 3;
  }
  // The two kinds' materials: unlit, in the sRGB colours of gltf.h (stored linear).
  const tinygltf::Material& violet = model.materials[prim.material];
  EXPECT_EQ(violet.name, "changes_disappeared");
  EXPECT_NEAR(violet.pbrMetallicRoughness.baseColorFactor[0],
              std::pow((150 / 255.0 + 0.055) / 1.055, 2.4), 1e-6);
  const auto& orange =
      model.materials[model.meshes[NodeNamed(model, "change_8").mesh].primitives[0].material];
  EXPECT_EQ(orange.name, "changes_appeared");
  EXPECT_FLOAT_EQ(static_cast<float>(orange.pbrMetallicRoughness.baseColorFactor[0]), 1.0f);
  EXPECT_TRUE(orange.extensions.count("KHR_materials_unlit"));
  // No region without a rectangle.
  scene.changes[1].rectangles.clear();
  EXPECT_CONTAINS(testing::ErrorMessage([&] { EncodeGlb(scene, options, "m.glb"); }),
                  "m.glb: change region 1 needs at least one rectangle, all finite");
}

// Later sessions' trajectories: children of the trajectory node, each a strip in its session's
// colour; without session 0's strip the trajectory node is a group holding them.
TEST(Gltf, LaterSessionsTrajectoriesAreChildrenOfTheTrajectoryNode) {
  Scene scene;
  scene.trajectory = {{0, 0, 0}, {1, 0, 0}};
  scene.session_trajectories = {{1, {{2, 0, 0}, {2, 1, 0}, {2, 2, 0}}}, {2, {{5, 5, 0}}}};
  const tinygltf::Model model = Load(EncodeGlb(scene, GlbOptions{}));
  const tinygltf::Node& trajectory = NodeNamed(model, kTrajectoryNode);
  EXPECT_GE(trajectory.mesh, 0);
  ASSERT_EQ(trajectory.children.size(), 1u);  // session 2 has one pose: no strip
  const tinygltf::Node& one = model.nodes[trajectory.children[0]];
  EXPECT_EQ(one.name, "trajectory_session1");
  EXPECT_EQ(one.extras.Get("session").GetNumberAsInt(), 1);
  EXPECT_EQ(one.extras.Get("layer").Get<std::string>(), "trajectory");
  const auto& prim = model.meshes[one.mesh].primitives[0];
  EXPECT_EQ(prim.mode, TINYGLTF_MODE_LINE_STRIP);
  const auto positions = Floats(model, prim.attributes.at("POSITION"));
  ASSERT_EQ(positions.size(), 3u);
  EXPECT_EQ(positions[2], (std::vector<float>{2.0f, 0.0f, -2.0f}));
  EXPECT_NEAR(model.materials[prim.material].pbrMetallicRoughness.baseColorFactor[1],
              std::pow((150 / 255.0 + 0.055) / 1.055, 2.4), 1e-6);  // teal 0, 150, 136
  EXPECT_EQ(SessionTrajectoryColour(5).r, SessionTrajectoryColour(1).r);
  // No strip of session 0: a group node of that name holds the later ones.
  scene.trajectory.clear();
  const tinygltf::Model group = Load(EncodeGlb(scene, GlbOptions{}));
  EXPECT_EQ(NodeNamed(group, kTrajectoryNode).mesh, -1);
  ASSERT_EQ(NodeNamed(group, kTrajectoryNode).children.size(), 1u);
  EXPECT_EQ(group.nodes[NodeNamed(group, kTrajectoryNode).children[0]].name, "trajectory_session1");
  scene.session_trajectories[0].points[1].y() = NAN;
  EXPECT_CONTAINS(testing::ErrorMessage([&] { EncodeGlb(scene, GlbOptions{}, "m.glb"); }),
                  "m.glb: session 1 trajectory point 1 has a non-finite coordinate");
}

TEST(Gltf, RgbaGridIsStoredAsRgbaPng) {
  Scene scene;
  scene.grid.width = 2;
  scene.grid.height = 1;
  scene.grid.rgba_or_gray = {255, 0, 0, 255, 0, 0, 255, 128};
  const tinygltf::Model model = Load(EncodeGlb(scene, GlbOptions{}));
  ASSERT_EQ(model.images[0].component, 4);
  // OpenCV decodes to BGRA.
  EXPECT_EQ(model.images[0].image, (std::vector<unsigned char>{0, 0, 255, 255, 255, 0, 0, 128}));
}

TEST(Gltf, GlbContainerIsWellFormed) {
  const std::vector<uint8_t> glb = EncodeGlb(SmallScene(), GlbOptions{});
  auto u32 = [&](size_t at) {
    return uint32_t(glb[at]) | uint32_t(glb[at + 1]) << 8 | uint32_t(glb[at + 2]) << 16 |
           uint32_t(glb[at + 3]) << 24;
  };
  EXPECT_EQ(std::string(glb.begin(), glb.begin() + 4), "glTF");
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), glb.size());
  const uint32_t json_length = u32(12);
  EXPECT_EQ(json_length % 4, 0u);
  EXPECT_EQ(u32(16), 0x4E4F534Au);
  const size_t bin = 20 + json_length;
  EXPECT_EQ(u32(bin) % 4, 0u);
  EXPECT_EQ(u32(bin + 4), 0x004E4942u);
  EXPECT_EQ(bin + 8 + u32(bin), glb.size());
  const auto json = nlohmann::ordered_json::parse(glb.begin() + 20, glb.begin() + bin);
  EXPECT_EQ(json["asset"]["version"], "2.0");
  EXPECT_EQ(json["asset"]["extras"]["format"], kFormat);
  EXPECT_EQ(json["asset"]["extras"]["version"], kVersion);
  EXPECT_EQ(json["asset"]["extras"]["producer"], "gltf_test");
  EXPECT_EQ(json["scenes"][0]["nodes"], nlohmann::ordered_json::array({0}));
  EXPECT_EQ(json["nodes"][0]["name"], kRootNode);
  EXPECT_EQ(json["buffers"][0]["byteLength"], u32(bin));
}

TEST(Gltf, EmptySceneIsAValidSceneWithOneNode) {
  const std::vector<uint8_t> glb = EncodeGlb(Scene{}, GlbOptions{});
  const tinygltf::Model model = Load(glb);
  ASSERT_EQ(model.scenes.size(), 1u);
  EXPECT_EQ(model.scenes[0].nodes, std::vector<int>{0});
  EXPECT_EQ(model.nodes.size(), 1u);
  EXPECT_TRUE(model.buffers.empty());
}

TEST(Gltf, SameSceneGivesSameBytes) {
  const std::vector<uint8_t> a = EncodeGlb(SmallScene(), GlbOptions{});
  const std::vector<uint8_t> b = EncodeGlb(SmallScene(), GlbOptions{});
  EXPECT_EQ(a, b);
  // Golden hash of a scene without the PNG (whose bytes belong to libpng/zlib): any change of
  // layout, key order or number formatting shows here. Update only on purpose, with the
  // format's version.
  Scene no_grid = SmallScene();
  no_grid.grid = SceneGrid{};
  const std::vector<uint8_t> c = EncodeGlb(no_grid, GlbOptions{});
  EXPECT_EQ(Sha256Hex(std::string_view(reinterpret_cast<const char*>(c.data()), c.size())),
            "ba4c58d522deaa48256da804fd00a3c11edab4c82cf8ac71b5dd06e56d78ed5a");
}

std::vector<ScenePoint> RandomCloud(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(-10.0f, 10.0f), z(0.0f, 2.0f);
  std::vector<ScenePoint> points(n);
  for (ScenePoint& p : points) p.p = {x(rng), x(rng), z(rng)};
  return points;
}

TEST(Gltf, DecimationKeepsAtMostTheLimitDeterministicallyAndFirstPointPerVoxel) {
  const std::vector<ScenePoint> points = RandomCloud(100000, 7);
  double voxel = 0.0;
  const std::vector<size_t> kept = DecimatePoints(points, 5000, &voxel);
  EXPECT_LE(kept.size(), 5000u);
  // The bisection ends next to the limit, so the scene uses nearly all of its budget.
  EXPECT_GT(kept.size(), 5000u * 0.97);
  EXPECT_GT(voxel, 0.0);
  EXPECT_TRUE(std::is_sorted(kept.begin(), kept.end()));
  EXPECT_EQ(kept.front(), 0u);  // the first point is always the first of its voxel
  EXPECT_EQ(DecimatePoints(points, 5000), kept);
  // Kept points are in distinct voxels of the reported size: no two within one voxel cell.
  Eigen::Vector3f lo = points[0].p;
  for (const auto& p : points) lo = lo.cwiseMin(p.p);
  std::set<std::tuple<int64_t, int64_t, int64_t>> cells;
  for (size_t i : kept) {
    const Eigen::Vector3d r = (points[i].p.cast<double>() - lo.cast<double>()) / voxel;
    cells.insert(
        {int64_t(std::floor(r.x())), int64_t(std::floor(r.y())), int64_t(std::floor(r.z()))});
  }
  EXPECT_EQ(cells.size(), kept.size());
  // Under the limit, or with limit 0, everything is kept.
  EXPECT_EQ(DecimatePoints(points, 0).size(), points.size());
  EXPECT_EQ(DecimatePoints(points, 100000).size(), points.size());

  Scene scene;
  scene.points = points;
  GlbOptions options;
  options.max_scene_points = 5000;
  const tinygltf::Model model = Load(EncodeGlb(scene, options));
  const tinygltf::Node& node = NodeNamed(model, kCloudRgbNode);
  EXPECT_EQ(model.accessors[PositionOf(model, kCloudRgbNode)].count, kept.size());
  EXPECT_EQ(node.extras.Get("points_total").GetNumberAsInt(), 100000);
  EXPECT_EQ(node.extras.Get("points_in_scene").GetNumberAsInt(), static_cast<int>(kept.size()));
}

TEST(Gltf, PlanarCloudDecimatesToo) {
  std::vector<ScenePoint> points = RandomCloud(20000, 3);
  for (ScenePoint& p : points) p.p.z() = 0.0f;
  const std::vector<size_t> kept = DecimatePoints(points, 1000);
  EXPECT_LE(kept.size(), 1000u);
  EXPECT_GT(kept.size(), 970u);
  // Many copies of a few points: fewer distinct positions than the limit, so a tiny voxel
  // keeps one point per distinct position.
  std::vector<ScenePoint> copies(5000);
  for (size_t i = 0; i < copies.size(); ++i) copies[i].p = {float(i % 7), 0.0f, 0.0f};
  EXPECT_EQ(DecimatePoints(copies, 100), (std::vector<size_t>{0, 1, 2, 3, 4, 5, 6}));
}

void ExpectError(const Scene& scene, const std::string& needle) {
  const std::filesystem::path dir = testing::ScratchDir();
  try {
    WriteGlb(dir / "map.glb", scene, 1000);
    ADD_FAILURE() << "no error; expected " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("map.glb"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "partial output left behind";
}

TEST(Gltf, BadInputIsRefusedWithAMessageAndNoFile) {
  Scene scene = SmallScene();
  scene.grid.rgba_or_gray.pop_back();
  ExpectError(scene, "expected 12 (gray), 36 (RGB) or 48 (RGBA) for 4x3");

  scene = SmallScene();
  scene.grid.resolution_m = 0.0;
  ExpectError(scene, "resolution > 0");

  scene = SmallScene();
  scene.points[1].p.y() = std::nanf("");
  ExpectError(scene, "cloud point 1 has a non-finite coordinate");

  scene = SmallScene();
  scene.trajectory[2].x() = INFINITY;
  ExpectError(scene, "trajectory point 2 has a non-finite coordinate");

  scene = SmallScene();
  scene.markers[1].name = "";
  ExpectError(scene, "marker 1 has an empty name");

  scene = SmallScene();
  scene.asset_extras["version"] = 3;
  ExpectError(scene, "must not set 'version'");

  scene = SmallScene();
  scene.grid.width = 20000;
  scene.grid.rgba_or_gray.assign(size_t{20000} * 3, 0);
  ExpectError(scene, "a texture side must be <= 16384");
}

TEST(Gltf, WriteGlbWritesTheEncodedBytes) {
  const std::filesystem::path path = testing::ScratchDir() / "map.glb";
  WriteGlb(path, SmallScene(), 1000);
  EXPECT_EQ(ReadFileBytes(path), EncodeGlb(SmallScene(), GlbOptions{}));
}

}  // namespace
}  // namespace strata::gltf
