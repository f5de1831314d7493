#include "stages/sim/sim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <numbers>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/log/log.h"
#include "formats/markers/markers.h"
#include "stages/sim/motion.h"
#include "stages/sim/png.h"
#include "stages/sim/scene.h"
#include "stages/sim/sensors.h"
#include "stages/sim/truth.h"
#include "stages/sim/world.h"
#include "tests/support/testing.h"

namespace strata::sim {
namespace {
namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

using testing::ErrorMessage;

// A closed rectangular room [x0, x1] x [y0, y1] (inner faces), walls 0.2 m thick, with an
// optional table and a short route; cameras are small so that tests stay fast.
Json BoxWorld(double x0, double y0, double x1, double y1) {
  const double h = 0.1;  // half thickness: the polyline runs through the wall's centre
  Json w = {
      {"format", "strata.world"},
      {"version", 1},
      {"name", "box"},
      {"ceiling_height_m", 2.5},
      {"floor_texture", "floor"},
      {"ceiling_texture", "plain"},
      {"textures",
       {{"floor", {{"pattern", "tiles"}, {"repeat_m", 2.0}}},
        {"plain", {{"pattern", "plain"}, {"repeat_m", 2.0}, {"texels_per_m", 50}}},
        {"wall", {{"pattern", "wallpaper"}, {"repeat_m", 4.0}, {"texels_per_m", 100}}}}},
      {"walls",
       Json::array({{{"points",
                      Json::array({Json::array({x0 - h, y0 - h}), Json::array({x1 + h, y0 - h}),
                                   Json::array({x1 + h, y1 + h}), Json::array({x0 - h, y1 + h})})},
                     {"closed", true},
                     {"thickness_m", 0.2},
                     {"texture", "wall"}}})},
      {"route",
       {{"start", {{"x", 0.0}, {"y", 0.0}, {"yaw_deg", 0}}},
        {"waypoints", Json::array({{{"x", 1.0}, {"y", 0.0}}})}}},
      {"sensors", {{"camera", {{"width", 160}, {"height", 120}, {"fx", 131.25}, {"fy", 131.25}}}}}};
  return w;
}

World Parse(const Json& j) { return ParseWorld(j, "test.json"); }

// ---- World description ------------------------------------------------------------------------

TEST(World, ExampleWardHasTheFiveObjectsAndAFullTurn) {
  const World w = LoadWorld(testing::SourceDir() / "examples/ward.json");
  ASSERT_EQ(w.objects.size(), 5u);
  const std::vector<std::string> names = {"Baxter", "Robot dog", "Fly robot", "Fox robot",
                                          "Robot fish"};
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(w.objects[i].name, names[i]);
  int full_turns = 0;
  for (const Waypoint& p : w.route) full_turns += std::abs(p.turn_rad) >= 2 * kPi - 1e-9;
  EXPECT_GE(full_turns, 1);
  bool has_table = false;
  for (const Furniture& f : w.furniture) has_table |= f.type == "table" && f.size_m.z() > 0.5;
  EXPECT_TRUE(has_table);
}

TEST(World, RefusesUnknownKeysWrongVersionsAndBadValuesNamingTheField) {
  Json j = BoxWorld(-2, -2, 2, 2);
  j["walls"][0]["thicknes_m"] = 0.1;
  EXPECT_EQ(ErrorMessage([&] { Parse(j); }), "test.json: /walls/0/thicknes_m: unknown key");
  j = BoxWorld(-2, -2, 2, 2);
  j["version"] = 2;
  EXPECT_NE(
      ErrorMessage([&] { Parse(j); }).find("/version: version 2 of strata.world is not supported"),
      std::string::npos);
  j = BoxWorld(-2, -2, 2, 2);
  j["sensors"]["camera"]["depth_scale"] = 50000;
  EXPECT_NE(
      ErrorMessage([&] { Parse(j); }).find("/sensors/camera/depth_scale: expected a number in"),
      std::string::npos);
  j = BoxWorld(-2, -2, 2, 2);
  j["walls"][0]["texture"] = "nope";
  EXPECT_EQ(ErrorMessage([&] { Parse(j); }),
            "test.json: /walls/0/texture: no texture named \"nope\" in /textures");
  j = BoxWorld(-2, -2, 2, 2);
  j.erase("route");
  EXPECT_EQ(ErrorMessage([&] { Parse(j); }), "test.json: /route: required field missing");
  // Broken JSON: the byte offset.
  const fs::path bad = testing::ScratchDir() / "bad.json";
  WriteFileAtomic(bad, std::string("{\"format\": \"strata.world\",\n \"version\": 1,,}"));
  EXPECT_NE(ErrorMessage([&] { LoadWorld(bad); }).find("bad.json: offset"), std::string::npos);
}

// ---- Laser -------------------------------------------------------------------------------------

TEST(Laser, BeamCountAndAnglesAreTheUrg04lx) {
  const World w = Parse(BoxWorld(-2, -2, 2, 2));
  EXPECT_EQ(w.laser.beam_count, 682);
  EXPECT_NEAR(w.laser.angle_increment_rad, 2 * kPi / 1024, 1e-15);  // 0.3515625 deg
  EXPECT_NEAR(w.laser.angle_min_rad, -2.0862138, 1e-6);             // -119.53 deg
  const double last = w.laser.angle_min_rad + 681 * w.laser.angle_increment_rad;
  EXPECT_NEAR(last, 2.0923497, 1e-6);  // field of view 239.6 deg
  EXPECT_DOUBLE_EQ(w.laser.range_max_m, 5.6);
  EXPECT_DOUBLE_EQ(w.laser.range_min_m, 0.02);
}

TEST(Laser, TrueRangesMatchTheWallsExactlyAndNothingBeyondRangeReturns) {
  // Room: the wall ahead at x = 2, the sides at y = +-8 (beyond 5.6 m).
  const World w = Parse(BoxWorld(-8, -8, 2, 8));
  const Scene scene(w);
  const Pose2 laser{0.0, 0.0, 0.0};
  const std::vector<double> r = TrueLaserRanges(scene, w.laser, laser);
  ASSERT_EQ(r.size(), 682u);
  int checked = 0, inf = 0;
  for (int i = 0; i < 682; ++i) {
    const double a = w.laser.angle_min_rad + i * w.laser.angle_increment_rad;
    double expect = std::numeric_limits<double>::infinity();
    const double c = std::cos(a), s = std::sin(a);
    double t = std::numeric_limits<double>::infinity();
    if (c > 1e-9) t = std::min(t, 2.0 / c);
    if (c < -1e-9) t = std::min(t, -8.0 / c);
    if (s > 1e-9) t = std::min(t, 8.0 / s);
    if (s < -1e-9) t = std::min(t, -8.0 / s);
    if (t < 5.6) expect = t;
    if (std::isinf(expect)) {
      EXPECT_TRUE(std::isinf(r[i])) << "beam " << i;
      ++inf;
    } else {
      EXPECT_NEAR(r[i], expect, 1e-9) << "beam " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
  EXPECT_GT(inf, 20);  // the beams towards the far wall
}

TEST(Laser, RangeNoiseMatchesTheConfiguredSigma) {
  for (double fraction : {0.01, 0.03}) {
    Json j = BoxWorld(-8, -3, 3, 3);
    j["sensors"]["laser"] = {{"range_sigma_fraction", fraction}, {"mount", {{"x", 0.0}}}};
    const World w = Parse(j);
    const Scene scene(w);
    const int center = 340;  // beam 340 points straight ahead, at the wall 3 m away
    const double truth = TrueLaserRanges(scene, w.laser, Pose2{})[center];
    ASSERT_NEAR(truth, 3.0, 1e-9);
    const double sigma = std::max(0.01, fraction * truth);
    double sum = 0, sum2 = 0;
    const int n = 3000;
    for (int k = 0; k < n; ++k) {
      Rng rng(MixSeed(7, kStreamLaser, k));
      const double e = SimulateScan(scene, w.laser, Pose2{}, rng)[center] - truth;
      sum += e, sum2 += e * e;
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_LT(std::abs(mean), 4 * sigma / std::sqrt(n)) << fraction;
    std::cout << "laser at 3 m, fraction " << fraction << ": sd " << sd * 1000 << " mm (sigma "
              << sigma * 1000 << " mm), mean " << mean * 1000 << " mm\n";
    EXPECT_NEAR(sd / sigma, 1.0, 0.06) << "fraction " << fraction << " sd " << sd;
  }
}

TEST(Laser, TableTopIsAboveTheScanPlaneButInTheObstacleGrid) {
  Json j = BoxWorld(-3, -3, 3, 3);
  j["textures"]["wood"] = {{"pattern", "wood"}, {"repeat_m", 1.0}};
  j["furniture"] = Json::array({{{"type", "table"},
                                 {"center", Json::array({1.5, 0.0})},
                                 {"size_m", Json::array({1.0, 1.0, 0.75})},
                                 {"texture", "wood"}}});
  const World w = Parse(j);
  const Scene scene(w);
  // The beam straight ahead passes between the legs to the wall at x = 3.
  const auto r = TrueLaserRanges(scene, w.laser, Pose2{});
  EXPECT_NEAR(r[340], 3.0, 1e-9);
  const grid::OccupancyGrid plane = RasterizeGrid(scene, 0.05, 0.3, 0.3, {0, 0});
  const grid::OccupancyGrid band = RasterizeGrid(scene, 0.05, 0.02, 1.5, {0, 0});
  int x, y;
  ASSERT_TRUE(CellOf(plane, {1.5, 0.0}, &x, &y));
  EXPECT_EQ(plane.at(x, y), 0);   // free under the top in the laser plane
  EXPECT_EQ(band.at(x, y), 100);  // an obstacle for the wheelchair
  ASSERT_TRUE(CellOf(plane, {1.0 + 0.025, -0.5 + 0.025}, &x, &y));
  EXPECT_EQ(plane.at(x, y), 100);  // a leg
  ASSERT_TRUE(CellOf(plane, {-2.9, 2.9}, &x, &y));
  EXPECT_EQ(plane.at(x, y), 0);
  ASSERT_TRUE(CellOf(plane, {-3.05, 0.0}, &x, &y));
  EXPECT_EQ(plane.at(x, y), 100);  // the wall
  ASSERT_TRUE(CellOf(plane, {-3.3, 0.0}, &x, &y));
  EXPECT_EQ(plane.at(x, y), -1);  // outside: unknown
}

TEST(Laser, WardScanEndpointsLieOnTheTrueGridsObstacles) {
  const World w = LoadWorld(testing::SourceDir() / "examples/ward.json");
  const Scene scene(w);
  const Trajectory t(w, 1e9);
  const auto g =
      RasterizeGrid(scene, 0.05, w.laser.height_m, w.laser.height_m, w.start.translation());
  int endpoints = 0, on_obstacle = 0;
  for (int k = 0; k < 40; ++k) {
    const Pose2 laser = t.PoseAt(t.duration() * k / 40) * w.laser.base_from_laser;
    const auto r = TrueLaserRanges(scene, w.laser, laser);
    for (int i = 0; i < w.laser.beam_count; i += 3) {
      if (!std::isfinite(r[i])) continue;
      const double a = laser.yaw + w.laser.angle_min_rad + i * w.laser.angle_increment_rad;
      const Eigen::Vector2d p =
          laser.translation() + r[i] * Eigen::Vector2d(std::cos(a), std::sin(a));
      int x, y;
      ASSERT_TRUE(CellOf(g, p, &x, &y));
      bool hit = false;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) hit |= g.at(x + dx, y + dy) == 100;
      }
      ++endpoints;
      on_obstacle += hit;
    }
  }
  EXPECT_GT(endpoints, 5000);
  EXPECT_EQ(on_obstacle, endpoints);
}

// ---- RGB-D -------------------------------------------------------------------------------------

// Depth error statistics over the central pixels of a camera facing a wall `z` metres ahead.
struct DepthStats {
  double mean_m = 0, sd_m = 0, valid_fraction = 0;
};
DepthStats FacingWall(double z, int frames) {
  Json j = BoxWorld(-3, -6, z + 0.3, 6);
  j["sensors"]["camera"]["mount"] = {{"x", 0.3}, {"z", 1.2}, {"pitch_deg", 0}};
  const World w = Parse(j);
  const Scene scene(w);
  double sum = 0, sum2 = 0;
  int n = 0, total = 0;
  for (int f = 0; f < frames; ++f) {
    Rng rng(MixSeed(3, kStreamCamera, f));
    const RgbdImages img = SimulateRgbd(scene, w.camera, Pose2{}, rng);
    for (int v = 40; v < 80; ++v) {
      for (int u = 40; u < 120; ++u) {
        ++total;
        const uint16_t d = img.depth.at<uint16_t>(v, u);
        if (d == 0) continue;
        const double e = d / w.camera.depth_scale - z;
        sum += e, sum2 += e * e, ++n;
      }
    }
  }
  DepthStats s;
  if (n == 0) return s;
  s.mean_m = sum / n;
  s.sd_m = std::sqrt(std::max(0.0, sum2 / n - s.mean_m * s.mean_m));
  s.valid_fraction = n / static_cast<double>(total);
  return s;
}

TEST(Rgbd, DepthNoiseGrowsWithTheSquareOfTheDistance) {
  const CameraSpec spec;
  double previous = 0;
  for (double z : {1.0, 2.0, 3.0, 3.9}) {
    const DepthStats s = FacingWall(z, 2);
    // Expected: Gaussian sigma = c z^2, then disparity quantisation (step z^2 / (f b sub)) and
    // millimetre rounding, both uniform.
    const double sigma = spec.depth_sigma_coeff * z * z;
    const double step =
        z * z / (spec.disparity_focal_px * spec.disparity_baseline_m * spec.disparity_subpixel);
    const double expect = std::sqrt(sigma * sigma + step * step / 12 + 1e-6 / 12);
    std::cout << "depth at " << z << " m: sd " << s.sd_m * 1000 << " mm (model " << expect * 1000
              << " mm), mean error " << s.mean_m * 1000 << " mm, valid " << s.valid_fraction
              << "\n";
    EXPECT_NEAR(s.sd_m / expect, 1.0, 0.15) << "z " << z << " sd " << s.sd_m;
    EXPECT_LT(std::abs(s.mean_m), 0.2 * expect + 0.001) << "z " << z;
    EXPECT_GT(s.valid_fraction, 0.99);
    EXPECT_GT(s.sd_m, previous * 1.5);
    previous = s.sd_m;
  }
}

TEST(Rgbd, HolesBeyondRangeBelowMinimumAndAtGrazingIncidence) {
  EXPECT_EQ(FacingWall(4.8, 1).valid_fraction, 0.0);   // beyond depth_max 4.5 m
  EXPECT_EQ(FacingWall(0.4, 1).valid_fraction, 0.0);   // closer than depth_min 0.5 m
  EXPECT_LT(FacingWall(4.4, 1).valid_fraction, 0.35);  // the dropout ramp from 4 m
  // A camera looking along a wall 0.3 m to its left sees it at grazing incidence: no depth
  // there, while the wall ahead has depth.
  Json j = BoxWorld(-3, -3, 3.0, 0.3);
  j["sensors"]["camera"]["mount"] = {{"x", 0.0}, {"z", 1.2}, {"pitch_deg", 0}};
  const World w = Parse(j);
  const Scene scene(w);
  Rng rng(1);
  const RgbdImages img = SimulateRgbd(scene, w.camera, Pose2{}, rng);
  const cv::Mat truth = TrueDepth(scene, w.camera, Pose2{});
  int grazing = 0, grazing_holes = 0, steep = 0, steep_valid = 0;
  for (int v = 0; v < img.depth.rows; ++v) {
    for (int u = 0; u < 80; ++u) {  // left half: the side wall y = 0.3, nearer than the floor
      const double x = (u - w.camera.cx) / w.camera.fx, y = (v - w.camera.cy) / w.camera.fy;
      const double z = truth.at<double>(v, u);
      if (std::abs(z - 0.3 / std::abs(x)) > 1e-6 || z < 0.6 || z > 2.8) continue;
      const double cos_inc = std::abs(x) / std::sqrt(x * x + y * y + 1);
      if (cos_inc < std::cos(75 * kPi / 180) - 0.01) {
        ++grazing;
        grazing_holes += img.depth.at<uint16_t>(v, u) == 0;
      } else if (cos_inc > std::cos(75 * kPi / 180) + 0.01) {
        ++steep;
        steep_valid += img.depth.at<uint16_t>(v, u) != 0;
      }
    }
  }
  EXPECT_GT(steep, 100);
  EXPECT_EQ(steep_valid, steep);
  EXPECT_GT(grazing, 100);
  EXPECT_EQ(grazing_holes, grazing);
}

TEST(Rgbd, ColourShowsTheObjectTextureWhereTheObjectIs) {
  Json j = BoxWorld(-3, -3, 4, 3);
  j["sensors"]["camera"]["mount"] = {{"x", 0.0}, {"z", 0.5}, {"pitch_deg", 0}};
  j["sensors"]["camera"]["color_noise_sigma"] = 0;
  j["objects"] = Json::array({{{"name", "Fox robot"},
                               {"center", Json::array({2.0, 0.0})},
                               {"size_m", Json::array({0.2, 1.0, 1.0})}}});
  const World w = Parse(j);
  const Scene scene(w);
  Rng rng(1);
  const RgbdImages img = SimulateRgbd(scene, w.camera, Pose2{}, rng);
  // The face is 1.9 m away and 1 m wide: 131.25 / 1.9 = 69 px around the image centre.
  const uint16_t d = img.depth.at<uint16_t>(60, 80);
  EXPECT_NEAR(d / 1000.0, 1.9, 0.02);
  // The rendered face correlates with the texture as printed, not with its mirror image (ORB
  // descriptors are not mirror invariant).
  const cv::Mat& face = scene.textures()[scene.object_texture(0)].image();
  cv::Mat small, gray_face, gray_view, flipped;
  cv::resize(face, small, cv::Size(69, 69), 0, 0, cv::INTER_AREA);
  cv::cvtColor(small(cv::Rect(4, 4, 61, 61)), gray_face, cv::COLOR_BGR2GRAY);
  cv::flip(small, flipped, 1);
  cv::cvtColor(flipped(cv::Rect(4, 4, 61, 61)), flipped, cv::COLOR_BGR2GRAY);
  cv::cvtColor(img.color(cv::Rect(80 - 34 + 4, 60 - 34 + 4, 61, 61)), gray_view,
               cv::COLOR_BGR2GRAY);
  auto corr = [](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat r;
    cv::matchTemplate(a, b, r, cv::TM_CCOEFF_NORMED);
    return r.at<float>(0, 0);
  };
  EXPECT_GT(corr(gray_view, gray_face), 0.6);
  EXPECT_GT(corr(gray_view, gray_face), corr(gray_view, flipped) + 0.3);
}

// ---- Odometry ----------------------------------------------------------------------------------

TEST(Rgbd, DepthPngDecodesWithLibpngToTheSameSamples) {
  // Every byte pattern the SUB filter meets: 0, 65535, carries between the bytes, noise.
  cv::Mat depth(37, 53, CV_16UC1);
  Rng rng(7);
  for (int r = 0; r < depth.rows; ++r) {
    for (int c = 0; c < depth.cols; ++c) {
      const int pick = rng.Int(0, 3);
      depth.at<uint16_t>(r, c) = pick == 0   ? 0
                                 : pick == 1 ? 65535
                                 : pick == 2 ? static_cast<uint16_t>(255 + r + c)
                                             : static_cast<uint16_t>(rng.Int(0, 65535));
    }
  }
  const std::vector<uint8_t> png = EncodeDepthPng(depth, "depth.png");
  // OpenCV decodes through libpng, which checks every chunk's CRC and the zlib stream's Adler-32.
  const cv::Mat back = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_16UC1);
  ASSERT_EQ(back.size(), depth.size());
  EXPECT_EQ(cv::countNonZero(back != depth), 0);
  EXPECT_THROW(EncodeDepthPng(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)), "x.png"), Error);
}

TEST(Odometry, DriftStatisticsMatchTheConfiguredNoise) {
  OdometrySpec spec;  // defaults: 0.02 m/sqrt(m), 0.01 rad/sqrt(m), 0.03 rad/sqrt(rad), biases
  // 10 m straight in 500 increments; then a full turn in place in 500 increments.
  std::vector<Pose2> straight, turn;
  for (int k = 0; k <= 500; ++k) straight.push_back({10.0 * k / 500, 0.0, 0.0});
  for (int k = 0; k <= 500; ++k) turn.push_back({0.0, 0.0, NormalizeAngle(2 * kPi * k / 500)});
  const int n = 400;
  double sx = 0, sx2 = 0, syaw = 0, syaw2 = 0, tyaw = 0, tyaw2 = 0;
  for (int seed = 0; seed < n; ++seed) {
    const auto a = SimulateOdometry(straight, spec, seed);
    const double ex = a.back().x - 10.0, eyaw = a.back().yaw;
    sx += ex, sx2 += ex * ex, syaw += eyaw, syaw2 += eyaw * eyaw;
    const auto b = SimulateOdometry(turn, spec, 1000 + seed);
    const double et = NormalizeAngle(b.back().yaw);
    tyaw += et, tyaw2 += et * et;
  }
  auto sd = [&](double s, double s2) { return std::sqrt(s2 / n - (s / n) * (s / n)); };
  std::cout << "odometry over 10 m: x error mean " << sx / n << " sd " << sd(sx, sx2)
            << " m; yaw mean " << syaw / n << " sd " << sd(syaw, syaw2)
            << " rad; full turn yaw mean " << tyaw / n << " sd " << sd(tyaw, tyaw2) << " rad\n";
  // Longitudinal: bias 1 % of 10 m, sigma 0.02 * sqrt(10).
  EXPECT_NEAR(sx / n, 0.1, 3 * 0.0632 / std::sqrt(n));
  EXPECT_NEAR(sd(sx, sx2) / (0.02 * std::sqrt(10.0)), 1.0, 0.12);
  // Yaw while driving: bias 0.004 rad/m, sigma 0.01 * sqrt(10).
  EXPECT_NEAR(syaw / n, 0.04, 3 * 0.0316 / std::sqrt(n));
  EXPECT_NEAR(sd(syaw, syaw2) / (0.01 * std::sqrt(10.0)), 1.0, 0.12);
  // A full turn: no bias, sigma 0.03 * sqrt(2 pi).
  EXPECT_NEAR(tyaw / n, 0.0, 3 * 0.075 / std::sqrt(n));
  EXPECT_NEAR(sd(tyaw, tyaw2) / (0.03 * std::sqrt(2 * kPi)), 1.0, 0.12);
}

// ---- Motion ------------------------------------------------------------------------------------

TEST(Motion, WardRouteRespectsTheLimitsTurnsFullyAndStaysClearOfObstacles) {
  const World w = LoadWorld(testing::SourceDir() / "examples/ward.json");
  const Trajectory t(w, 1e9);
  EXPECT_GT(t.duration(), 100.0);  // the default log lasts about two minutes
  EXPECT_LT(t.duration(), 150.0);
  const auto& s = t.samples();
  double max_v = 0, max_w = 0, max_a = 0, max_alpha = 0, turned = 0, max_turned = 0;
  for (size_t i = 1; i < s.size(); ++i) {
    max_v = std::max(max_v, std::abs(s[i].speed_mps));
    max_w = std::max(max_w, std::abs(s[i].yaw_rate_radps));
    max_a = std::max(max_a, std::abs(s[i].speed_mps - s[i - 1].speed_mps) / 0.01);
    max_alpha = std::max(max_alpha, std::abs(s[i].yaw_rate_radps - s[i - 1].yaw_rate_radps) / 0.01);
    // Rotation accumulated while standing (turns in place).
    if (std::abs(s[i].speed_mps) < 1e-3) {
      turned += NormalizeAngle(s[i].map_from_base.yaw - s[i - 1].map_from_base.yaw);
    } else {
      turned = 0;
    }
    max_turned = std::max(max_turned, std::abs(turned));
  }
  EXPECT_LE(max_v, 1.0);
  EXPECT_LE(max_v, w.motion.max_speed_mps + 1e-9);
  EXPECT_LE(max_w, 1.0);
  EXPECT_LE(max_a, w.motion.max_accel_mps2 + 1e-6);
  EXPECT_LE(max_alpha, w.motion.max_yaw_accel_radps2 + 1e-6);
  EXPECT_GT(max_turned, 2 * kPi - 0.01);
  // The last waypoint is reached.
  EXPECT_LT((s.back().map_from_base.translation() - w.route.back().position).norm(), 0.05);
  // The wheelchair (radius 0.35 m) never touches an obstacle of its height band.
  const Scene scene(w);
  const grid::OccupancyGrid band = RasterizeGrid(scene, 0.05, 0.02, 1.5, w.start.translation());
  double clearance = 1e9;
  Eigen::Vector2d where(0, 0);
  for (size_t i = 0; i < s.size(); i += 10) {
    const Eigen::Vector2d p = s[i].map_from_base.translation();
    for (int y = 0; y < band.height; ++y) {
      for (int x = 0; x < band.width; ++x) {
        if (band.at(x, y) != 100) continue;
        const Eigen::Vector2d c = band.origin_m + Eigen::Vector2d(x + 0.5, y + 0.5) * 0.05;
        if (std::abs(c.x() - p.x()) > 1 || std::abs(c.y() - p.y()) > 1) continue;
        if ((c - p).norm() < clearance) {
          clearance = (c - p).norm();
          where = p;
        }
      }
    }
  }
  EXPECT_GT(clearance, 0.35 + 0.035) << "at " << where.transpose();
}

// ---- The whole run -----------------------------------------------------------------------------

std::map<std::string, std::string> FolderBytes(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = ReadFileText(e.path());
  }
  return out;
}

fs::path SmallWorld(const fs::path& dir) {
  Json j = BoxWorld(-2, -3, 4, 3);
  j["objects"] = Json::array({{{"name", "Robot dog"},
                               {"aliases", Json::array({"dog", "the dog"})},
                               {"center", Json::array({3.0, 0.0})},
                               {"size_m", Json::array({0.5, 0.5, 0.5})}}});
  j["route"]["waypoints"] = Json::array({{{"x", 1.5}, {"y", 0.0}, {"turn_deg", 90}}});
  const fs::path path = dir / "world.json";
  WriteJsonFile(path, j);
  return path;
}

TEST(SimRun, SameSeedSameBytesForAnyThreadsAndADifferentSeedDiffers) {
  const fs::path dir = testing::ScratchDir();
  Options o;
  o.world = SmallWorld(dir);
  o.max_duration_s = 3.0;
  o.seed = 5;
  o.threads = 1, o.out = dir / "a";
  sim::Run(o);
  // "b" first holds a longer log: rerunning into it must leave no stale frame behind.
  o.threads = 2, o.out = dir / "b", o.max_duration_s = 4.0;
  sim::Run(o);
  o.max_duration_s = 3.0;
  sim::Run(o);
  o.seed = 6, o.out = dir / "c";
  sim::Run(o);
  const auto a = FolderBytes(dir / "a"), b = FolderBytes(dir / "b"), c = FolderBytes(dir / "c");
  ASSERT_GT(a.size(), 20u);
  EXPECT_TRUE(a == b);
  EXPECT_NE(a.at("scans.bin"), c.at("scans.bin"));
  EXPECT_NE(a.at("odometry.txt"), c.at("odometry.txt"));
  EXPECT_NE(a.at("rgbd/000003-depth.png"), c.at("rgbd/000003-depth.png"));
  // The truth does not depend on the noise seed.
  EXPECT_EQ(a.at("truth/grid.pgm"), c.at("truth/grid.pgm"));
  EXPECT_EQ(a.at("groundtruth.tum"), c.at("groundtruth.tum"));
  EXPECT_EQ(a.at("objects/robot_dog/reference.png"), c.at("objects/robot_dog/reference.png"));
}

TEST(SimRun, TheLogReadsBackWithTheLogReader) {
  const fs::path dir = testing::ScratchDir();
  Options o;
  o.world = SmallWorld(dir);
  o.max_duration_s = 3.0;
  o.out = dir / "log";
  sim::Run(o);
  const log::LogReader reader(o.out);
  const log::LogInfo& info = reader.info();
  EXPECT_EQ(info.source, "strata-sim");
  ASSERT_TRUE(info.laser.has_value());
  EXPECT_EQ(info.laser->beam_count, 682);
  EXPECT_NEAR(info.laser->mount_height_m, 0.3, 1e-12);
  ASSERT_TRUE(info.camera.has_value());
  EXPECT_EQ(info.camera->width, 160);
  EXPECT_EQ(info.object_database, "objects");
  const auto odo = reader.ReadOdometry();
  const auto scans = reader.ReadScans();
  const auto frames = reader.ReadRgbdIndex();
  EXPECT_EQ(odo.size(), 151u);    // 50 Hz over 3 s, both ends
  EXPECT_EQ(scans.size(), 30u);   // 10 Hz from 0.005 s
  EXPECT_EQ(frames.size(), 15u);  // 5 Hz from 0.013 s
  ASSERT_FALSE(scans.empty());
  EXPECT_EQ(scans[0].ranges.size(), 682u);
  const cv::Mat depth = reader.LoadDepth(frames.back());
  EXPECT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(depth.cols, 160);
  ASSERT_TRUE(reader.GroundTruthPath().has_value());
  // The truth folder: objects at their true centroids.
  const Json objects = ReadJsonFile(o.out / "truth/objects.json");
  EXPECT_EQ(objects["format"], "strata.sim_objects");
  EXPECT_EQ(objects["objects"][0]["name"], "Robot dog");
  EXPECT_DOUBLE_EQ(objects["objects"][0]["centroid_m"][2].get<double>(), 0.25);
  const markers::MarkerSet truth = markers::ReadMarkers(o.out / "truth/markers.json");
  ASSERT_EQ(truth.markers.size(), 1u);
  EXPECT_EQ(truth.markers[0].name, "Robot dog");
  EXPECT_NEAR((truth.markers[0].position - Eigen::Vector3d(3.0, 0.0, 0.25)).norm(), 0.0, 1e-12);
  const grid::OccupancyGrid g = grid::ReadMap(o.out / "truth/grid.yaml");
  int x, y;
  ASSERT_TRUE(CellOf(g, {3.0, 0.0}, &x, &y));
  EXPECT_EQ(g.at(x, y), 100);  // the dog stands in the laser plane
  ASSERT_TRUE(truth.markers[0].grid_pixel.has_value());
  EXPECT_EQ(*truth.markers[0].grid_pixel, Eigen::Vector2i(x, g.height - 1 - y));
  EXPECT_TRUE(fs::exists(o.out / "truth/manifest.json"));

  // The keyframe rate option, and a laser-only log.
  o.camera_rate_hz = 10, o.out = dir / "fast";
  sim::Run(o);
  EXPECT_EQ(log::LogReader(o.out).ReadRgbdIndex().size(), 30u);
  o.no_rgbd = true, o.out = dir / "laser";
  sim::Run(o);
  const log::LogReader laser_only(o.out);
  EXPECT_FALSE(laser_only.info().camera.has_value());
  EXPECT_EQ(laser_only.ReadScans().size(), 30u);
}

TEST(SimRun, WardTableTopsAreInvisibleToTheLaserButObstacles) {
  const World w = LoadWorld(testing::SourceDir() / "examples/ward.json");
  const Scene scene(w);
  const auto plane =
      RasterizeGrid(scene, 0.05, w.laser.height_m, w.laser.height_m, w.start.translation());
  const auto band = RasterizeGrid(scene, 0.05, 0.02, 1.5, w.start.translation());
  int tables = 0;
  for (const Furniture& f : w.furniture) {
    if (f.type != "table") continue;
    ++tables;
    int x, y;
    ASSERT_TRUE(CellOf(plane, f.center, &x, &y));
    EXPECT_EQ(plane.at(x, y), 0) << f.name;   // the laser sees between the legs
    EXPECT_EQ(band.at(x, y), 100) << f.name;  // the top blocks the wheelchair
  }
  EXPECT_GE(tables, 2);
  // Free space is the reachable inside: the closed store room stays unknown.
  int x, y;
  ASSERT_TRUE(CellOf(plane, {9.0, 6.5}, &x, &y));
  EXPECT_EQ(plane.at(x, y), -1);
  ASSERT_TRUE(CellOf(plane, {15.0, 2.0}, &x, &y));
  EXPECT_EQ(plane.at(x, y), 0);
}

// A crate ahead of the start and a dog to its left; the moves file puts the crate at (1.5, 1.5)
// and the dog at (1.0, -2.0). The camera looks level from 0.4 m, so its centre ray meets the
// crate's face (or the far wall).
struct MovedWorld {
  fs::path world, moves;
};
MovedWorld MoveWorld(const fs::path& dir) {
  Json j = BoxWorld(-2, -3, 3.5, 3);
  j["sensors"]["camera"]["mount"] = {{"x", 0.0}, {"z", 0.4}, {"pitch_deg", 0}};
  j["furniture"] = Json::array({{{"name", "crate"},
                                 {"center", Json::array({2.5, 0.0})},
                                 {"size_m", Json::array({0.4, 0.4, 0.6})},
                                 {"texture", "wall"}}});
  j["objects"] = Json::array({{{"name", "Robot dog"},
                               {"center", Json::array({0.0, 2.0})},
                               {"size_m", Json::array({0.5, 0.5, 0.5})}}});
  MovedWorld w{dir / "world.json", dir / "moves.json"};
  WriteJsonFile(w.world, j);
  WriteJsonFile(
      w.moves,
      Json{{"format", "strata.sim_moves"},
           {"version", 1},
           {"world", "box"},
           {"moves",
            Json::array(
                {{{"furniture", "crate"}, {"center", Json::array({1.5, 1.5})}, {"yaw_deg", 45}},
                 {{"object", "Robot dog"}, {"center", Json::array({1.0, -2.0})}}})}});
  return w;
}

TEST(SimRun, MovedFurnitureAndObjectsAreMovedInEverySensorAndInTheTruth) {
  const fs::path dir = testing::ScratchDir();
  const MovedWorld w = MoveWorld(dir);
  Options o;
  o.world = w.world;
  o.max_duration_s = 0.5;
  o.out = dir / "before";
  sim::Run(o);
  o.moves = w.moves;
  o.out = dir / "after";
  sim::Run(o);
  const log::LogReader before(dir / "before"), after(dir / "after");
  const log::LaserScan scan_before = before.ReadScans().at(0), scan_after = after.ReadScans().at(0);
  const log::LaserCalibration& laser = *before.info().laser;
  auto range_at = [&](const log::LaserScan& scan, double angle_rad) {
    const int i = static_cast<int>(
        std::lround((angle_rad - laser.angle_min_rad) / laser.angle_increment_rad));
    return scan.ranges.at(static_cast<size_t>(i));
  };
  // Laser (0.25 m ahead of the base): ahead, the crate's face at 2.3 m, then the far wall at 3.5.
  EXPECT_NEAR(range_at(scan_before, 0), 2.3 - 0.25, 0.05);
  EXPECT_NEAR(range_at(scan_after, 0), 3.5 - 0.25, 0.1);  // sigma 1 % of the range
  // Towards (1.5, 1.5): the crate's face turned 45 degrees, 5 degrees off the beam (its centre
  // 1.95 m away, the face 0.2 m from it).
  const double to_crate = std::atan2(1.5, 1.5 - 0.25);
  EXPECT_NEAR(range_at(scan_after, to_crate), std::hypot(1.25, 1.5) - 0.2, 0.06);
  EXPECT_GT(range_at(scan_before, to_crate), 3.0);
  // RGB-D: the centre pixel's depth, the crate's face then the far wall.
  const cv::Mat depth_before = before.LoadDepth(before.ReadRgbdIndex().at(0));
  const cv::Mat depth_after = after.LoadDepth(after.ReadRgbdIndex().at(0));
  EXPECT_NEAR(depth_before.at<uint16_t>(60, 80) / 1000.0, 2.3, 0.03);
  EXPECT_NEAR(depth_after.at<uint16_t>(60, 80) / 1000.0, 3.5, 0.06);
  // The truth: the grid, the markers and the world file as simulated.
  const grid::OccupancyGrid grid_before = grid::ReadMap(dir / "before/truth/grid.yaml");
  const grid::OccupancyGrid grid_after = grid::ReadMap(dir / "after/truth/grid.yaml");
  int x, y;
  ASSERT_TRUE(CellOf(grid_before, {2.5, 0.0}, &x, &y));
  EXPECT_EQ(grid_before.at(x, y), 100);
  EXPECT_EQ(grid_after.at(x, y), 0);
  ASSERT_TRUE(CellOf(grid_before, {1.5, 1.5}, &x, &y));
  EXPECT_EQ(grid_before.at(x, y), 0);
  EXPECT_EQ(grid_after.at(x, y), 100);
  const markers::MarkerSet markers = markers::ReadMarkers(dir / "after/truth/markers.json");
  EXPECT_NEAR((markers.markers.at(0).position - Eigen::Vector3d(1.0, -2.0, 0.25)).norm(), 0, 1e-12);
  const Json used = ReadJsonFile(dir / "after/truth/world.json");
  EXPECT_EQ(used["furniture"][0]["center"], Json::array({1.5, 1.5}));
  EXPECT_DOUBLE_EQ(used["furniture"][0]["yaw_deg"].get<double>(), 45.0);
  EXPECT_EQ(used["objects"][0]["center"], Json::array({1.0, -2.0}));
  // The world file as written reads back as the moved world; both manifests list the moves.
  EXPECT_NEAR(ParseWorld(used, "world.json").furniture[0].yaw_rad, kPi / 4, 1e-12);
  for (const fs::path& m : {dir / "after/manifest.json", dir / "after/truth/manifest.json"}) {
    EXPECT_CONTAINS(ReadJsonFile(m)["inputs"].dump(), "moves.json");
  }
  // Moving changes no noise stream: the odometry is the same bytes.
  EXPECT_EQ(ReadFileBytes(dir / "before/odometry.txt"), ReadFileBytes(dir / "after/odometry.txt"));
}

TEST(SimRun, BadMovesFileFailsNamingTheFieldAndWritesNoLog) {
  const fs::path dir = testing::ScratchDir();
  const MovedWorld w = MoveWorld(dir);
  World world = LoadWorld(w.world);
  auto error = [&](const std::function<void(Json&)>& edit) {
    Json j = ReadJsonFile(w.moves);
    edit(j);
    WriteJsonFile(dir / "bad.json", j);
    World copy = world;
    return ErrorMessage([&] { LoadMoves(dir / "bad.json", &copy); });
  };
  const std::string bad = (dir / "bad.json").string();
  EXPECT_EQ(error([](Json& j) { j["moves"][0]["furniture"] = "box"; }),
            bad + ": /moves/0/furniture: no furniture named \"box\" in the world");
  EXPECT_EQ(error([](Json& j) { j["world"] = "ward"; }),
            bad + ": /world: the moves are for world \"ward\", not \"box\"");
  EXPECT_EQ(error([](Json& j) { j["moves"][1]["furniture"] = "crate"; }),
            bad +
                ": /moves/1: expected exactly one of \"furniture\" and \"object\" (the item's "
                "name)");
  EXPECT_EQ(error([](Json& j) { j["moves"][1] = j["moves"][0]; }),
            bad + ": /moves/1/furniture: \"crate\" is moved twice");
  EXPECT_EQ(error([](Json& j) { j["moves"][0]["centre"] = j["moves"][0]["center"]; }),
            bad + ": /moves/0/centre: unknown key");
  EXPECT_EQ(
      error([](Json& j) { j["version"] = 2; }),
      bad + ": /version: version 2 of strata.sim_moves is not supported (this build reads 1)");
  EXPECT_EQ(error([](Json& j) { j["moves"] = Json::array(); }),
            bad + ": /moves: expected at least one move");
  // Through the tool: exit 1, the message, no log manifest.
  error([](Json& j) { j["moves"][0]["centre"] = j["moves"][0]["center"]; });
  const auto r =
      testing::RunCommand(testing::ToolPath("sim").string() + " " + w.world.string() + " --moves " +
                          bad + " --max-duration 0.5 --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_CONTAINS(r.output, "/moves/0/centre: unknown key");
  EXPECT_FALSE(fs::exists(dir / "out/manifest.json"));
}

TEST(SimRun, BadWorldFailsWithFileAndFieldAndWritesNoManifest) {
  const fs::path dir = testing::ScratchDir();
  Json j = BoxWorld(-2, -2, 2, 2);
  j["sensors"]["laser"]["beam_count"] = 3.5;
  WriteJsonFile(dir / "bad.json", j);
  const auto r =
      testing::RunCommand(testing::ToolPath("sim").string() + " " + (dir / "bad.json").string() +
                          " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("bad.json: /sensors/laser/beam_count: expected an integer"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "out/manifest.json"));
}

TEST(SimRun, ExportObjectsWritesTheRendererTexturesAndMetadata) {
  const fs::path dir = testing::ScratchDir();
  const fs::path world = testing::SourceDir() / "examples/ward.json";
  const World w = LoadWorld(world);
  ExportObjects(w, world, dir / "db");
  const Manifest m = ReadManifest(dir / "db", "strata.object_db", {1});
  EXPECT_EQ(m.files.size(), 10u);
  const Scene scene(w);
  for (size_t i = 0; i < w.objects.size(); ++i) {
    const fs::path folder = dir / "db" / Slug(w.objects[i].name);
    const cv::Mat ref = cv::imread((folder / "reference.png").string(), cv::IMREAD_COLOR);
    const cv::Mat& tex = scene.textures()[scene.object_texture(static_cast<int>(i))].image();
    ASSERT_EQ(ref.size(), tex.size());
    EXPECT_EQ(cv::norm(ref, tex, cv::NORM_INF), 0.0);
    const Json meta = ReadJsonFile(folder / "object.json");
    EXPECT_EQ(meta["name"], w.objects[i].name);
    EXPECT_FALSE(meta["aliases"].empty());
  }
  EXPECT_EQ(Slug("Fox robot"), "fox_robot");
}

}  // namespace
}  // namespace strata::sim
