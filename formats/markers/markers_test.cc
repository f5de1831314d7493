#include "formats/markers/markers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::markers {
namespace {
namespace fs = std::filesystem;

MarkerSet Sample() {
  MarkerSet set;
  Marker kitchen;
  kitchen.name = "kitchen";
  kitchen.position = {1.5, -2.25, 0.1};
  kitchen.spread_m = 0.125;
  kitchen.observations = 4;
  kitchen.keyframes = {12, 40};
  kitchen.aliases = {"cooker"};
  kitchen.grid_pixel = Eigen::Vector2i(230, 118);
  Marker door;
  door.name = "front door";
  door.position = {-0.3, 7.0, 0.0};
  set.markers = {kitchen, door};
  return set;
}

constexpr const char* kSampleText = R"({
  "format": "strata.markers",
  "version": 1,
  "frame": "map",
  "units": {
    "length": "m"
  },
  "markers": [
    {
      "name": "kitchen",
      "position": [
        1.5,
        -2.25,
        0.1
      ],
      "spread_m": 0.125,
      "observations": 4,
      "keyframes": [
        12,
        40
      ],
      "aliases": [
        "cooker"
      ],
      "grid_pixel": [
        230,
        118
      ]
    },
    {
      "name": "front door",
      "position": [
        -0.3,
        7.0,
        0.0
      ],
      "spread_m": 0.0,
      "observations": 0,
      "keyframes": [],
      "aliases": []
    }
  ]
}
)";

TEST(Markers, WritesTheDocumentedBytesAndReadsThemBack) {
  const fs::path file = testing::ScratchDir() / "markers.json";
  WriteMarkers(file, Sample());
  EXPECT_EQ(ReadFileText(file), kSampleText);
  const MarkerSet back = ReadMarkers(file);
  EXPECT_EQ(back.frame, "map");
  ASSERT_EQ(back.markers.size(), 2u);
  const Marker& k = back.markers[0];
  EXPECT_EQ(k.name, "kitchen");
  EXPECT_EQ(k.position, Eigen::Vector3d(1.5, -2.25, 0.1));
  EXPECT_EQ(k.spread_m, 0.125);
  EXPECT_EQ(k.observations, 4);
  EXPECT_EQ(k.keyframes, (std::vector<int64_t>{12, 40}));
  EXPECT_EQ(k.aliases, (std::vector<std::string>{"cooker"}));
  ASSERT_TRUE(k.grid_pixel);
  EXPECT_EQ(*k.grid_pixel, Eigen::Vector2i(230, 118));
  EXPECT_FALSE(back.markers[1].grid_pixel);
}

TEST(Markers, PositionsRoundTripExactly) {
  MarkerSet set;
  Marker m;
  m.name = "x";
  m.position = {std::nextafter(1.0, 2.0), -1.0 / 3.0, 123456.789012345678};
  set.markers = {m};
  const fs::path file = testing::ScratchDir() / "m.json";
  WriteMarkers(file, set);
  EXPECT_EQ(ReadMarkers(file).markers[0].position, m.position);
}

TEST(Markers, OptionalFieldsMayBeOmittedAndUnknownFieldsAreIgnored) {
  const fs::path file = testing::ScratchDir() / "m.json";
  WriteFileAtomic(file, R"({"format": "strata.markers", "version": 1, "frame": "map",
    "comment": "later minor additions are skipped",
    "markers": [{"name": "bed", "position": [1, 2, 3], "spread_m": 0.5, "observations": 2,
                 "colour": "blue"}]})");
  const MarkerSet set = ReadMarkers(file);
  ASSERT_EQ(set.markers.size(), 1u);
  EXPECT_TRUE(set.markers[0].keyframes.empty());
  EXPECT_EQ(set.markers[0].position, Eigen::Vector3d(1, 2, 3));
}

TEST(Markers, RefusesBadInputNamingTheField) {
  const fs::path file = testing::ScratchDir() / "m.json";
  auto error = [&](const std::string& markers,
                   const std::string& head = R"("format": "strata.markers", "version": 1)") {
    WriteFileAtomic(file, "{" + head + R"(, "frame": "map", "markers": [)" + markers + "]}");
    return testing::ErrorMessage([&] { ReadMarkers(file); });
  };
  const std::string f = file.string();
  const std::string ok =
      R"({"name": "a", "position": [0, 0, 0], "spread_m": 0, "observations": 1})";
  EXPECT_EQ(error(ok), "");
  EXPECT_EQ(error(ok, R"("format": "strata.markers", "version": 2)"),
            f + ": strata.markers version 2 is not supported (this build reads version 1)");
  EXPECT_EQ(error(ok, R"("format": "strata.log", "version": 1)"),
            f + ": format is 'strata.log', expected 'strata.markers'");
  EXPECT_EQ(error(ok, R"("format": "strata.markers", "version": "1")"),
            f + ": /version must be an integer");
  EXPECT_EQ(error(R"({"position": [0, 0, 0], "spread_m": 0, "observations": 1})"),
            f + ": missing field /markers/0/name");
  EXPECT_EQ(
      error(ok + ", " + R"({"name": "b", "position": [0, 0], "spread_m": 0, "observations": 1})"),
      f + ": /markers/1/position must hold 3 finite numbers");
  EXPECT_EQ(error(R"({"name": "a", "position": [0, 0, 0], "spread_m": -1, "observations": 1})"),
            f + ": /markers/0/spread_m must be >= 0");
  EXPECT_EQ(error(ok + ", " +
                  R"({"name": "A", "position": [0, 0, 0], "spread_m": 0, "observations": 1})"),
            f + ": /markers/1/name name 'A' is already used at /markers/0/name");
  EXPECT_EQ(error(R"({"name": "a", "position": [0, 0, 0], "spread_m": 0, "observations": 1,
                      "aliases": ["b", "a"]})"),
            f + ": /markers/0/aliases/1 name 'a' is already used at /markers/0/name");
  EXPECT_EQ(error(R"({"name": "a", "position": [0, 0, 0], "spread_m": 0, "observations": 1,
                      "grid_pixel": [1.5, 2]})"),
            f + ": /markers/0/grid_pixel must be two integers [column, row]");
  EXPECT_EQ(error(R"({"name": " a", "position": [0, 0, 0], "spread_m": 0, "observations": 1})"),
            f + ": /markers/0/name must be non-empty, without leading or trailing spaces");
  WriteFileAtomic(file, R"({"format": "strata.markers", "version": 1, "markers": [{"name": )");
  EXPECT_NE(testing::ErrorMessage([&] { ReadMarkers(file); }).find(f + ": offset "),
            std::string::npos);
  EXPECT_NE(testing::ErrorMessage([&] {
              ReadMarkers(file.parent_path() / "missing.json");
            }).find("missing.json"),
            std::string::npos);
}

TEST(Markers, WriterRefusesWhatTheReaderWouldRefuse) {
  const fs::path file = testing::ScratchDir() / "m.json";
  MarkerSet set = Sample();
  set.markers[1].position.y() = NAN;
  EXPECT_NE(
      testing::ErrorMessage([&] { WriteMarkers(file, set); }).find("/markers/1/position must hold"),
      std::string::npos);
  set = Sample();
  set.markers[1].aliases = {"Kitchen"};
  EXPECT_NE(testing::ErrorMessage([&] { WriteMarkers(file, set); }).find("already used"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(file));
}

}  // namespace
}  // namespace strata::markers
