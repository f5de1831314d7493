// The viewer page with a real map (TUM fr3_cabinet RGB-D keyframes, every layer) in Debian's
// headless Chromium: capture.mjs serves the page and map.glb on 127.0.0.1, clicks the layer
// checkboxes and takes screenshots; this test checks from the pixels that each layer is drawn in
// its colour, that toggling a layer changes the picture, that the marker labels sit on their
// markers, and that nothing was fetched from anywhere else.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/file_io.h"
#include "formats/gltf/gltf.h"
#include "tests/gltf/real_scene.h"
#include "tests/support/testing.h"

namespace strata::gltf {
namespace {
namespace fs = std::filesystem;

constexpr const char* kChromium = "/usr/bin/chromium";
const char* const kViewerFiles[] = {"index.html", "viewer.css", "viewer.js"};

#define VIEWER_TOOLS_OR_SKIP()                                                                    \
  do {                                                                                            \
    std::string why;                                                                              \
    if (!testing::NodeToolsPresent(::strata::testing::SourceDir(), &why)) {                       \
    } else if (!fs::exists(kChromium)) {                                                          \
      why = std::string(kChromium) + " is missing (make deps installs Debian's chromium)";        \
    } else if (!fs::exists(fs::path(STRATA_VIEWER_OUT) / "viewer.js")) {                          \
      why = "the viewer page is not built (" STRATA_VIEWER_OUT "): re-run cmake after make deps"; \
    }                                                                                             \
    if (!why.empty()) {                                                                           \
      if (testing::ToolsRequired()) FAIL() << why << " (required on CI)";                         \
      GTEST_SKIP() << why;                                                                        \
    }                                                                                             \
  } while (0)

bool Near(const cv::Vec3b& bgr, Rgb8 c, int tolerance) {
  return std::abs(bgr[2] - c.r) <= tolerance && std::abs(bgr[1] - c.g) <= tolerance &&
         std::abs(bgr[0] - c.b) <= tolerance;
}

// Pixels of `image` within `tolerance` of colour `c`, optionally only inside `roi`.
int Count(const cv::Mat& image, Rgb8 c, int tolerance = 8, cv::Rect roi = {}) {
  if (roi.area() == 0) roi = cv::Rect(0, 0, image.cols, image.rows);
  roi &= cv::Rect(0, 0, image.cols, image.rows);
  int n = 0;
  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    for (int x = roi.x; x < roi.x + roi.width; ++x)
      n += Near(image.at<cv::Vec3b>(y, x), c, tolerance);
  }
  return n;
}

int Differing(const cv::Mat& a, const cv::Mat& b, cv::Rect* where = nullptr) {
  int n = 0;
  cv::Rect box;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      if (a.at<cv::Vec3b>(y, x) == b.at<cv::Vec3b>(y, x)) continue;
      box = n++ == 0 ? cv::Rect(x, y, 1, 1) : (box | cv::Rect(x, y, 1, 1));
    }
  }
  if (where != nullptr) *where = box;
  return n;
}

// The viewer's panel (8 + 236 px wide, src/viewer.css) covers the top-left corner; pictures are
// compared right of it.
constexpr int kPanelRight = 250;
cv::Mat View(const cv::Mat& shot) {
  return shot(cv::Rect(kPanelRight, 0, shot.cols - kPanelRight, shot.rows));
}

class ViewerTest : public ::testing::Test {
 protected:
  // Writes map.glb beside a copy of the built page (as the bundle ships it) and captures with
  // `script` (tests/viewer/); `scene`, when given, replaces the cabinet's.
  nlohmann::json Capture(const fs::path& cabinet, int expected_exit = 0,
                         const Scene* scene_given = nullptr, const char* script = "capture.mjs") {
    dir_ = ::strata::testing::ScratchDir();
    if (scene_given != nullptr) {
      WriteGlb(dir_ / "map.glb", *scene_given, GlbOptions{});
    } else if (!cabinet.empty()) {
      const Scene scene = testing::CabinetScene(cabinet);
      GlbOptions options;
      options.max_scene_points = 100000;
      WriteGlb(dir_ / "map.glb", scene, options);
    } else {
      // A valid glTF that is not a Strata scene (no asset.extras.format).
      std::string json = R"({"asset":{"version":"2.0"}})";
      while (json.size() % 4 != 0) json.push_back(' ');
      std::string glb = "glTF";
      auto u32 = [&glb](uint32_t v) {
        for (int i = 0; i < 4; ++i) glb.push_back(static_cast<char>(v >> (8 * i)));
      };
      u32(2);
      u32(static_cast<uint32_t>(20 + json.size()));
      u32(static_cast<uint32_t>(json.size()));
      u32(0x4E4F534A);
      WriteFileAtomic(dir_ / "map.glb", glb + json);
    }
    for (const char* f : kViewerFiles) fs::copy_file(fs::path(STRATA_VIEWER_OUT) / f, dir_ / f);
    fs::create_directories(dir_ / "shots");
    const std::string command =
        "node '" + (::strata::testing::SourceDir() / "tests/viewer" / script).string() +
        "' --root '" + dir_.string() + "' --out '" + (dir_ / "shots").string() + "' --chromium " +
        kChromium;
    const auto result = ::strata::testing::RunCommand(command);
    EXPECT_EQ(result.exit_code, expected_exit) << result.output;
    return nlohmann::json::parse(ReadFileText(dir_ / "shots/report.json"));
  }
  cv::Mat Shot(const std::string& name) {
    cv::Mat image = cv::imread((dir_ / "shots" / (name + ".png")).string(), cv::IMREAD_COLOR);
    EXPECT_FALSE(image.empty()) << name;
    return image;
  }
  fs::path dir_;
};

TEST_F(ViewerTest, LayersAreDrawnTogglesChangeThePictureAndLabelsSitOnMarkers) {
  STRATA_DATA_OR_SKIP(cabinet, "tum_fr3_cabinet_kf");
  VIEWER_TOOLS_OR_SKIP();
  const nlohmann::json report = Capture(cabinet);
  ASSERT_FALSE(report.contains("failure")) << report.dump(1);
  std::cout << "WebGL renderer: " << report["webgl"] << "\nstatus: " << report["status"] << "\n";

  // Nothing but the page's own files and map.glb; no error in the page.
  EXPECT_TRUE(report["blocked"].empty()) << report["blocked"].dump();
  EXPECT_TRUE(report["page_errors"].empty()) << report["page_errors"].dump();
  for (const auto& line : report["console"]) {
    EXPECT_NE(line.get<std::string>().rfind("error", 0), 0u) << line;
  }
  for (const auto& path : report["served"]) {
    const std::string p = path.get<std::string>();
    EXPECT_TRUE(p == "/index.html" || p == "/viewer.js" || p == "/viewer.css" || p == "/map.glb" ||
                p == "/favicon.ico")
        << p;
  }
  EXPECT_EQ(report["layers"],
            nlohmann::json::array({"grid", "cloud_rgb", "cloud_labels", "markers", "trajectory",
                                   "loop_closures", "path", "labels"}));
  EXPECT_EQ(report["toggles"].size(), 8u);
  EXPECT_EQ(report["toggles"], report["toggles_after"]);  // every click was undone

  const cv::Mat all = View(Shot("all"));
  const cv::Mat no_grid = View(Shot("no_grid"));
  const cv::Mat no_cloud = View(Shot("no_cloud"));
  const cv::Mat labels = View(Shot("labels"));
  const cv::Mat no_markers = View(Shot("no_markers"));
  const cv::Mat all_again = View(Shot("all_again"));
  const Rgb8 background{16, 19, 26}, free{254, 254, 254}, unknown{205, 205, 205}, occupied{0, 0, 0};
  const int pixels = all.rows * all.cols;

  // Grid: with the cloud hidden its three cell values show; hiding it leaves the background.
  const int free_px = Count(no_cloud, free, 3), unknown_px = Count(no_cloud, unknown, 3);
  const int occupied_px = Count(no_cloud, occupied, 3);
  std::cout << "grid pixels (cloud hidden): free " << free_px << ", unknown " << unknown_px
            << ", occupied " << occupied_px << " of " << pixels << "\n";
  EXPECT_GT(free_px, 20000);
  EXPECT_GT(unknown_px, 20000);
  EXPECT_GT(occupied_px, 2000);
  const int grid_changed = Differing(all, no_grid);
  const int background_all = Count(all, background, 2),
            background_no_grid = Count(no_grid, background, 2);
  std::cout << "grid toggle: " << grid_changed << " pixels changed; background " << background_all
            << " -> " << background_no_grid << "\n";
  EXPECT_GT(grid_changed, 20000);
  EXPECT_GT(background_no_grid, background_all + 20000);
  EXPECT_LT(Count(no_grid, unknown, 3), unknown_px / 20);

  // Points: hiding the true-colour cloud changes most of the map; the label colouring shows
  // ground green and obstacles red, colours the true-colour view hardly has.
  const int cloud_changed = Differing(all, no_cloud);
  const int green = Count(labels, kGroundColour), red = Count(labels, kObstacleColour);
  std::cout << "cloud toggle: " << cloud_changed << " pixels changed; label view: ground " << green
            << ", obstacle " << red << " (true colour view: " << Count(all, kGroundColour) << ", "
            << Count(all, kObstacleColour) << ")\n";
  EXPECT_GT(cloud_changed, 50000);
  EXPECT_GT(green, 20000);
  EXPECT_GT(red, 20000);
  EXPECT_LT(Count(all, kGroundColour) + Count(all, kObstacleColour), (green + red) / 20);

  // Markers: magenta octahedra at the projected marker centres; gone when toggled off.
  const int magenta = Count(all, kMarkerColour), magenta_off = Count(no_markers, kMarkerColour);
  std::cout << "marker pixels: " << magenta << " (markers off: " << magenta_off << ")\n";
  EXPECT_GT(magenta, 60);
  EXPECT_LT(magenta_off, magenta / 10);
  ASSERT_EQ(report["markers"].size(), 3u);
  std::vector<std::string> names;
  for (const auto& m : report["markers"]) {
    names.push_back(m["name"]);
    const double sx = m["screen"][0].get<double>() - kPanelRight, sy = m["screen"][1].get<double>();
    const cv::Rect around(int(sx) - 12, int(sy) - 12, 25, 25);
    const int here = Count(all, kMarkerColour, 8, around);
    EXPECT_GT(here, 15) << m.dump();
    EXPECT_EQ(Count(no_markers, kMarkerColour, 8, around), 0) << m.dump();
    // The label is visible, centred over its marker and just above it.
    EXPECT_TRUE(m["label"]["visible"].get<bool>()) << m.dump();
    EXPECT_NEAR(m["label"]["x"].get<double>(), m["screen"][0].get<double>(), 3.0) << m.dump();
    const double above = m["screen"][1].get<double>() - m["label"]["y"].get<double>();
    EXPECT_GT(above, 5.0) << m.dump();
    EXPECT_LT(above, 60.0) << m.dump();
    std::cout << "marker " << m["name"] << " at (" << sx + kPanelRight << ", " << sy
              << "): " << here << " magenta pixels around, label " << above << " px above\n";
  }
  EXPECT_EQ(names, (std::vector<std::string>{"start", "end", "cabinet"}));
  // The map reads as a map: +x to the right and +y up on the screen. "end" lies 1.98 m east and
  // 1.69 m south of "start" (the Z-up -> Y-up conversion and the camera, end to end).
  const auto& start = report["markers"][0]["screen"];
  const auto& end = report["markers"][1]["screen"];
  EXPECT_GT(end[0].get<double>() - start[0].get<double>(), 50.0);
  EXPECT_GT(end[1].get<double>() - start[1].get<double>(), 50.0);

  // Lines: the trajectory (above the floor) and loop closures show in their colours; the path
  // lies on the floor, so it shows with the cloud hidden.
  const int blue = Count(all, kTrajectoryColour), yellow = Count(all, kLoopClosureColour);
  const int cyan = Count(no_cloud, kPathColour);
  std::cout << "line pixels: trajectory " << blue << ", loop closures " << yellow << ", path "
            << cyan << "\n";
  EXPECT_GT(blue, 100);
  EXPECT_GT(yellow, 50);
  EXPECT_GT(cyan, 50);

  // Toggling back restores the picture: rendering is deterministic.
  cv::Rect where;
  EXPECT_EQ(Differing(all, all_again, &where), 0)
      << "at x " << where.x + kPanelRight << ".." << where.x + kPanelRight + where.width << ", y "
      << where.y << ".." << where.y + where.height;
}

// A 6 x 4 m free grid with two change regions (1.5 x 0.3 m appeared, 0.3 x 1 m disappeared): the
// layer has its checkbox, shows in its two colours, and its checkbox hides and shows it.
TEST_F(ViewerTest, ChangeLayerShowsInItsColoursAndItsToggleHidesIt) {
  VIEWER_TOOLS_OR_SKIP();
  Scene scene;
  scene.grid.width = 120;
  scene.grid.height = 80;
  scene.grid.resolution_m = 0.05;
  scene.grid.rgba_or_gray.assign(120 * 80, 254);
  SceneChange appeared{1, true, 0, 1, 0.45, {{{1.0, 1.0}, {2.5, 1.3}}}};
  SceneChange gone{2, false, 0, 1, 0.3, {{{4.0, 2.0}, {4.3, 3.0}}}};
  scene.changes = {appeared, gone};
  const nlohmann::json report = Capture({}, 0, &scene, "capture_changes.mjs");
  ASSERT_FALSE(report.contains("failure")) << report.dump(1);
  EXPECT_TRUE(report["blocked"].empty()) << report["blocked"].dump();
  EXPECT_TRUE(report["page_errors"].empty()) << report["page_errors"].dump();
  EXPECT_EQ(report["layers"], nlohmann::json::array({"grid", "changes"}));
  EXPECT_EQ(report["toggles"], report["toggles_after"]);
  const cv::Mat all = View(Shot("all")), hidden = View(Shot("no_changes"));
  const cv::Mat again = View(Shot("changes_again"));
  const int orange = Count(all, kAppearedColour), violet = Count(all, kDisappearedColour);
  std::cout << "change pixels: appeared " << orange << ", disappeared " << violet
            << "; hidden: " << Count(hidden, kAppearedColour) << ", "
            << Count(hidden, kDisappearedColour) << "\n";
  // Both drawn; the appeared region covers 1.5 times the disappeared one's area.
  EXPECT_GT(violet, 300);
  EXPECT_GT(orange, violet);
  EXPECT_EQ(Count(hidden, kAppearedColour), 0);
  EXPECT_EQ(Count(hidden, kDisappearedColour), 0);
  EXPECT_GT(Count(hidden, {254, 254, 254}, 3), Count(all, {254, 254, 254}, 3) + orange / 2);
  EXPECT_EQ(Differing(all, again), 0);
}

TEST_F(ViewerTest, AFileThatIsNotAStrataSceneIsReportedOnThePage) {
  VIEWER_TOOLS_OR_SKIP();
  const nlohmann::json report = Capture({}, 1);
  EXPECT_NE(report.value("error", "").find("not a Strata scene"), std::string::npos)
      << report.dump(1);
  EXPECT_TRUE(report["page_errors"].empty()) << report["page_errors"].dump();
}

TEST(ViewerBuild, SameSourcesGiveTheSameBytes) {
  VIEWER_TOOLS_OR_SKIP();
  const fs::path dir = ::strata::testing::ScratchDir();
  const std::string build = "node '" +
                            (::strata::testing::SourceDir() / "viewer/build.mjs").string() +
                            "' --out '" + (dir / "a").string() + "'";
  const auto result = ::strata::testing::RunCommand(build);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* f : kViewerFiles) {
    EXPECT_EQ(ReadFileBytes(dir / "a" / f), ReadFileBytes(fs::path(STRATA_VIEWER_OUT) / f)) << f;
  }
  // three.js is inside viewer.js: no import of a module from anywhere else.
  const std::string js = ReadFileText(dir / "a/viewer.js");
  EXPECT_EQ(js.find("import "), std::string::npos);
  // The only URL in it is the XHTML namespace (three's createElementNS).
  EXPECT_EQ(js.find("http://"), js.find("http://www.w3.org/1999/xhtml"));
  EXPECT_EQ(js.find("https://"), std::string::npos);
  EXPECT_NE(js.find("WebGLRenderer"), std::string::npos);
  const auto usage = ::strata::testing::RunCommand(
      "node '" + (::strata::testing::SourceDir() / "viewer/build.mjs").string() + "'");
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
}

}  // namespace
}  // namespace strata::gltf
