#include "formats/grid/grid.h"

#include <gtest/gtest.h>

#include <functional>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::grid {
namespace {
namespace fs = std::filesystem;

using testing::ErrorMessage;

OccupancyGrid SmallGrid() {
  OccupancyGrid g;
  g.resolution_m = 0.05;
  g.origin_m = {-1.25, 2.5};
  g.width = 3;
  g.height = 2;
  // Row 0 (lowest y): unknown, free, occupied; row 1: 25 (free), 26 (unknown), 65 (occupied).
  g.cells = {-1, 0, 100, 25, 26, 65};
  return g;
}

// nav2 map_server (map_io.cpp, loadMapFromFile), trinary mode, reimplemented from its rules:
// shade = v / 255; occ = negate ? shade : 1 - shade; occ > occupied_thresh -> 100,
// occ < free_thresh -> 0, otherwise -1. Image row 0 is the top of the map.
std::vector<int8_t> Nav2Load(const PgmImage& image, double occupied, double free_t, int negate) {
  std::vector<int8_t> cells(image.pixels.size());
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const double shade = image.pixels[static_cast<size_t>(y) * image.width + x] / 255.0;
      const double occ = negate ? shade : 1.0 - shade;
      int8_t v = -1;
      if (occupied < occ) {
        v = 100;
      } else if (occ < free_t) {
        v = 0;
      }
      // map_server fills the message bottom row first: index = width * (height - y - 1) + x.
      cells[static_cast<size_t>(image.width) * (image.height - y - 1) + x] = v;
    }
  }
  return cells;
}

TEST(GridPgm, ExactBytesAndNav2Decoding) {
  const auto dir = testing::ScratchDir();
  WriteMap(SmallGrid(), dir, "grid");
  const std::string pgm = ReadFileText(dir / "grid.pgm");
  const std::string header = "P5\n# strata.grid 1\n# resolution_m 0.05\n3 2\n255\n";
  ASSERT_EQ(pgm.substr(0, header.size()), header);
  // Top image row = grid row 1 (25 -> free, 26 -> unknown, 65 -> occupied); then row 0.
  const std::string pixels = pgm.substr(header.size());
  EXPECT_EQ(pixels, std::string({char(254), char(205), char(0), char(205), char(254), char(0)}));

  const std::string yaml = ReadFileText(dir / "grid.yaml");
  EXPECT_EQ(yaml,
            "# strata.grid 1\nimage: grid.pgm\nmode: trinary\nresolution: 0.05\n"
            "origin: [-1.25, 2.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");

  // map_server's rules on the bytes we wrote give back the intended trinary occupancy.
  const MapYaml parsed = DecodeMapYaml(yaml, "grid.yaml");
  const PgmImage image = DecodePgm(pgm, "grid.pgm");
  const std::vector<int8_t> nav2 =
      Nav2Load(image, parsed.occupied_thresh, parsed.free_thresh, parsed.negate);
  EXPECT_EQ(nav2, (std::vector<int8_t>{-1, 0, 100, 0, -1, 100}));
  EXPECT_EQ(ReadMap(dir / "grid.yaml").cells, nav2);
  const OccupancyGrid back = ReadMap(dir / "grid.yaml");
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  EXPECT_EQ(back.origin_m, Eigen::Vector2d(-1.25, 2.5));
  EXPECT_DOUBLE_EQ(back.resolution_m, 0.05);
}

TEST(GridPgm, WhyFreeThreshIsNot025) {
  // With nav2's default free_thresh 0.25, the unknown pixel 205 (occ = 0.196) loads as free: a
  // planner would drive into unmapped space. Our YAML writes 0.196 so it stays unknown.
  PgmImage image{1, 1, {}, {kPixelUnknown}};
  EXPECT_EQ(Nav2Load(image, 0.65, 0.25, 0)[0], 0);
  EXPECT_EQ(Nav2Load(image, kOccupiedThresh, kFreeThresh, 0)[0], -1);
  MapYaml y;
  for (int v = 0; v < 256; ++v) {
    PgmImage one{1, 1, {}, {static_cast<uint8_t>(v)}};
    EXPECT_EQ(LoadPixel(static_cast<uint8_t>(v), y),
              Nav2Load(one, y.occupied_thresh, y.free_thresh, 0)[0])
        << v;
  }
}

TEST(GridPgm, RefusesBadFiles) {
  EXPECT_NE(ErrorMessage([] {
              DecodePgm("P2\n1 1\n255\n0", "a.pgm");
            }).find("a.pgm: offset 0: expected the PGM magic"),
            std::string::npos);
  // A 10^6 x 10^6 header is refused before any allocation.
  EXPECT_NE(ErrorMessage([] {
              DecodePgm("P5\n1000000 1000000\n255\n\x01", "big.pgm");
            }).find("outside 1..65536"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              DecodePgm("P5\n4 4\n255\n0123456789", "t.pgm");
            }).find("truncated pixels: expected 16 bytes"),
            std::string::npos);
  EXPECT_NE(
      ErrorMessage([] { DecodePgm("P5\n1 1\n65535\n00", "m.pgm"); }).find("expected maxval 255"),
      std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              DecodePgm("P5\n# c\nx 1\n255\n0", "w.pgm");
            }).find("offset 7: expected width"),
            std::string::npos);
  EXPECT_NE(
      ErrorMessage([] { DecodePgm("P5\n1 1\n255\n01", "x.pgm"); }).find("unexpected bytes after"),
      std::string::npos);
}

TEST(GridYaml, ImagePathMustStayInsideTheMapFolder) {
  // Issue 9: paths inside manifests are relative and stay inside their folder.
  const fs::path dir = testing::ScratchDir();
  fs::create_directories(dir / "inner");
  WriteMap(SmallGrid(), dir / "inner", "grid");
  WriteMap(SmallGrid(), dir, "outside");
  const fs::path yaml = dir / "inner/grid.yaml";
  auto with_image = [&](const std::string& image) {
    WriteFileAtomic(
        yaml, "# strata.grid 1\nimage: " + image + "\nresolution: 0.05\norigin: [0, 0, 0.0]\n");
    return ErrorMessage([&] { ReadMap(yaml); });
  };
  EXPECT_EQ(with_image((dir / "outside.pgm").string()),
            yaml.string() + ":2: image path '" + (dir / "outside.pgm").string() +
                "' is absolute; paths must be relative");
  EXPECT_EQ(with_image("../outside.pgm"),
            yaml.string() + ":2: image path '../outside.pgm' leaves its folder ('..' escape)");
  EXPECT_NE(with_image("sub/../../outside.pgm").find(":2: image path"), std::string::npos);
  EXPECT_EQ(with_image("./sub/../grid.pgm"), "");
  EXPECT_EQ(with_image("missing.pgm"), (dir / "inner/missing.pgm").string() + ": no such file");
}

TEST(GridYaml, RefusesBadYaml) {
  EXPECT_NE(ErrorMessage([] {
              DecodeMapYaml("image: a.pgm\nresolution: 0.05\norigin: [0, 0]\n", "m.yaml");
            }).find("m.yaml:3: expected exactly three origin values"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              DecodeMapYaml("image: a.pgm\nresolution: fast\norigin: [0, 0, 0]\n", "m.yaml");
            }).find("m.yaml:2: expected a number for 'resolution'"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] {
              DecodeMapYaml("image: a.pgm\norigin: [0, 0, 0]\n", "m.yaml");
            }).find("missing key 'resolution'"),
            std::string::npos);
  const MapYaml y = DecodeMapYaml(
      "image: \"m.pgm\"  # quoted\nresolution: 0.1\norigin: [1.5, -2, 0]\nnegate: 1\nfoo: bar\n",
      "m.yaml");
  EXPECT_EQ(y.image, "m.pgm");
  EXPECT_EQ(y.negate, 1);
  EXPECT_EQ(y.origin[1], -2.0);
}

TEST(GridCostmap, CostsTranslateAsNav2PublishesThem) {
  // nav2_costmap_2d Costmap2DPublisher's table: the ends, both special values, and the scale.
  EXPECT_EQ(OccupancyOfCost(kCostFree), 0);
  EXPECT_EQ(OccupancyOfCost(1), 1);
  EXPECT_EQ(OccupancyOfCost(128), 1 + 97 * 127 / 251);  // 50
  EXPECT_EQ(OccupancyOfCost(128), 50);
  EXPECT_EQ(OccupancyOfCost(252), 98);
  EXPECT_EQ(OccupancyOfCost(kCostInscribed), 99);
  EXPECT_EQ(OccupancyOfCost(kCostLethal), 100);
  EXPECT_EQ(OccupancyOfCost(kCostUnknown), -1);
  int previous = 0;
  for (int c = 1; c <= 252; ++c) {  // non-decreasing, within 1..98
    const int v = OccupancyOfCost(static_cast<uint8_t>(c));
    EXPECT_GE(v, previous);
    EXPECT_GE(v, 1);
    EXPECT_LE(v, 98);
    previous = v;
  }
}

TEST(GridCostmap, WritesNav2OccupancyValuesThatRawModeKeeps) {
  const auto dir = testing::ScratchDir();
  Costmap c{{0.1, {0.5, -0.5}, 3, 2},
            {kCostLethal, 10, kCostInscribed, kCostUnknown, kCostFree, 252}};
  WriteCostmap(c, dir, "costmap");
  const std::string yaml = ReadFileText(dir / "costmap.yaml");
  EXPECT_EQ(yaml.rfind("# strata.costmap 2\n", 0), 0u) << yaml;
  EXPECT_NE(yaml.find("mode: raw\n"), std::string::npos);
  const std::string pgm = ReadFileText(dir / "costmap.pgm");
  EXPECT_NE(pgm.find("# strata.costmap 2\n"), std::string::npos);
  // Top row first: row 1 (unknown, free, 252) then row 0 (lethal, 10, inscribed).
  EXPECT_EQ(pgm.substr(pgm.size() - 6),
            std::string({char(255), char(0), char(98), char(100), char(4), char(99)}));
  // Every pixel loads under map_server's raw rule as the published OccupancyGrid value.
  const MapYaml y = DecodeMapYaml(yaml, "costmap.yaml");
  for (size_t i = 0; i < c.costs.size(); ++i) {
    const uint8_t pixel = static_cast<uint8_t>(pgm[pgm.size() - 6 + (i < 3 ? 3 + i : i - 3)]);
    EXPECT_EQ(LoadPixel(pixel, y), OccupancyOfCost(c.costs[i])) << i;
  }
  const OccupancyGrid back = ReadCostmap(dir / "costmap.yaml");
  EXPECT_EQ(back.geometry(), c.geometry);
  EXPECT_EQ(back.cells, (std::vector<int8_t>{100, 4, 99, -1, 0, 98}));
}

TEST(GridCostmap, RefusesVersion1AndPixelsACostmapNeverHolds) {
  const auto dir = testing::ScratchDir();
  WriteCostmap({{0.1, {0, 0}, 2, 1}, {kCostLethal, kCostFree}}, dir, "costmap");
  std::string yaml = ReadFileText(dir / "costmap.yaml");
  WriteFileAtomic(dir / "v1.yaml", "# strata.costmap 1" + yaml.substr(yaml.find('\n')));
  const std::string v1 = ErrorMessage([&] { ReadCostmap(dir / "v1.yaml"); });
  EXPECT_NE(v1.find("v1.yaml:1: strata.costmap version 1 is not read by this build (it reads 2"),
            std::string::npos)
      << v1;
  WriteFileAtomic(dir / "grid.yaml", "# strata.grid 1" + yaml.substr(yaml.find('\n')));
  EXPECT_NE(ErrorMessage([&] { ReadCostmap(dir / "grid.yaml"); })
                .find("grid.yaml:1: expected the format line '# strata.costmap 2', found "
                      "'strata.grid'"),
            std::string::npos);
  // A version-1 pixel (lethal 254) in a version-2 file: refused at its byte offset.
  std::string pgm = ReadFileText(dir / "costmap.pgm");
  const size_t at = pgm.size() - 2;
  pgm[at] = char(254);
  WriteFileAtomic(dir / "costmap.pgm", pgm);
  const std::string bad = ErrorMessage([&] { ReadCostmap(dir / "costmap.yaml"); });
  EXPECT_NE(bad.find("costmap.pgm: offset " + std::to_string(at) + ": costmap pixel 254"),
            std::string::npos)
      << bad;
}

TEST(GridExr, RoundTripWithAttributesAndIsDeterministic) {
  const auto dir = testing::ScratchDir();
  FloatLayer layer{
      {0.05, {-3.0, 4.25}, 3, 2}, "probability", {0.5f, 0.1f, 0.9f, 0.25f, 1.0f, 0.0f}};
  WriteLayerExr(layer, dir / "a.exr");
  WriteLayerExr(layer, dir / "b.exr");
  EXPECT_EQ(Sha256OfFile(dir / "a.exr"), Sha256OfFile(dir / "b.exr"));
  const FloatLayer back = ReadLayerExr(dir / "a.exr");
  EXPECT_EQ(back.values, layer.values);
  EXPECT_EQ(back.geometry, layer.geometry);
  EXPECT_EQ(back.channel, "probability");
  WriteFileAtomic(dir / "bad.exr", std::string("v/1\x01 not exr"));
  EXPECT_NE(ErrorMessage([&] {
              ReadLayerExr(dir / "bad.exr");
            }).find("offset 4: OpenEXR file version 32 is not supported"),
            std::string::npos);
  WriteFileAtomic(dir / "bad.exr", std::string("P5\n1 1\n255\n\0"));
  EXPECT_NE(ErrorMessage([&] {
              ReadLayerExr(dir / "bad.exr");
            }).find("offset 0: not a readable OpenEXR layer: expected the magic"),
            std::string::npos);
}

// The header of a valid layer, to be broken by the tests below.
class GridExrHeader : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::ScratchDir();
    FloatLayer layer{{0.05, {0.0, 0.0}, 4, 3}, "probability", std::vector<float>(12, 0.5f)};
    WriteLayerExr(layer, dir_ / "valid.exr");
    bytes_ = ReadFileText(dir_ / "valid.exr");
  }
  // Offset of the 4-byte size of attribute `name` (name NUL type NUL size).
  size_t SizeOffset(const std::string& name) const {
    const size_t at = bytes_.find(name + '\0');
    EXPECT_NE(at, std::string::npos) << name;
    return bytes_.find('\0', at + name.size() + 1) + 1;
  }
  void PutI32(std::string& b, size_t at, int32_t v) const {
    for (int i = 0; i < 4; ++i)
      b[at + i] = static_cast<char>((static_cast<uint32_t>(v) >> (8 * i)) & 0xff);
  }
  std::string ReadError(const std::string& bytes) const {
    WriteFileAtomic(dir_ / "bad.exr", bytes);
    return ErrorMessage([&] { ReadLayerExr(dir_ / "bad.exr"); });
  }
  fs::path dir_;
  std::string bytes_;
};

TEST_F(GridExrHeader, AttributeDeclaringMoreBytesThanTheFileIsRefusedWithItsOffset) {
  // The fuzz finding (tests/fuzz/corpus/grid/bad-oom-exr-attribute-declares-1.6GB): OpenEXR 3.1
  // allocated the declared 1.6 GB before checking anything.
  std::string b = bytes_;
  const size_t at = SizeOffset("strata.format");
  PutI32(b, at, 1650000000);
  EXPECT_EQ(ReadError(b), (dir_ / "bad.exr").string() + ": offset " + std::to_string(at) +
                              ": attribute 'strata.format' declares 1650000000 bytes; " +
                              std::to_string(b.size() - at - 4) +
                              " bytes are left in the file (at most 1048576 accepted)");
  PutI32(b, at, -5);
  EXPECT_NE(ReadError(b).find("declares -5 bytes"), std::string::npos);
}

TEST_F(GridExrHeader, KnownTypeWithAnotherSizeIsRefused) {
  // Fuzz finding: OpenEXR reads a float as 4 bytes whatever size is declared, then takes the
  // middle of the value for the next attribute's header (a 1.9 GB size).
  std::string b = bytes_;
  const size_t at = SizeOffset("pixelAspectRatio");
  PutI32(b, at, 68);
  EXPECT_EQ(ReadError(b), (dir_ / "bad.exr").string() + ": offset " + std::to_string(at) +
                              ": attribute 'pixelAspectRatio' of type float declares 68 bytes; "
                              "the type has 4");
}

TEST_F(GridExrHeader, HugeDataWindowInASmallFileIsRefusedBeforeAllocating) {
  std::string b = bytes_;
  const size_t at = SizeOffset("dataWindow") + 4;
  PutI32(b, at + 8, 65535);   // x max: 65536 columns
  PutI32(b, at + 12, 16383);  // y max: 2^30 cells, within the limits, 4 GiB of floats
  const std::string e = ReadError(b);
  EXPECT_NE(e.find(": offset "), std::string::npos) << e;
  EXPECT_NE(e.find("truncated: the offset table of 1024 chunks"), std::string::npos) << e;
  PutI32(b, at + 12, 1 << 20);  // 2^20 rows: outside the limits
  EXPECT_NE(ReadError(b).find("offset " + std::to_string(at) +
                              ": data window 65536 x 1048577 is outside"),
            std::string::npos);
}

TEST_F(GridExrHeader, TruncatedTiledAndDuplicatedAreRefused) {
  EXPECT_NE(ReadError(bytes_.substr(0, 200)).find("truncated"), std::string::npos);
  EXPECT_NE(ReadError(bytes_.substr(0, bytes_.size() - 20)).find("cannot hold 4 x 3 FLOAT pixels"),
            std::string::npos);
  std::string tiled = bytes_;
  tiled[5] = 0x02;
  EXPECT_NE(ReadError(tiled).find("offset 4: expected a single-part scanline OpenEXR image"),
            std::string::npos);
  std::string twice = bytes_;
  const size_t at = twice.find("strata.origin_y_m");
  twice.replace(at, 17, "strata.origin_x_m");
  EXPECT_NE(ReadError(twice).find("offset " + std::to_string(at) +
                                  ": attribute 'strata.origin_x_m' appears twice"),
            std::string::npos);
}

}  // namespace
}  // namespace strata::grid
