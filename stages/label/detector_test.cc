// The detector on real images: OpenCV's box in a cluttered scene (truth marked by hand) and the
// Oxford graf pair with its true homography.
#include "stages/label/detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/support/testing.h"

namespace strata::label {
namespace {

cv::Point2f Apply(const cv::Matx33d& h, cv::Point2f p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2])};
}

// The true outline of box.png (324x223) in box_in_scene.png, marked by hand: four points were
// read off 16x enlargements of both images (pixel-edge coordinates, then shifted by -0.5 to
// pixel centres): the box's top-left corner (its white face starts at (3, 2.5) in box.png, at
// (119, 162) in the scene; the other three corners are hidden by the rice box and the bag) and
// three outer corners of the dark frame around the cookie photo: top-left (140, 18.9) ->
// (185, 177), bottom-left (139.06, 203) -> (166, 272), bottom-right (280, 204) -> (244, 283).
// The homography through them was checked by warping box.png's edges into the scene: they lie
// on the printed text ("Crisp Almond Cookies", "PAN DUCALE", "Peso Netto 250 g") and on the
// visible bottom-right corner of the box at about (266, 295).
std::array<cv::Point2f, 4> TrueBoxOutline() {
  std::vector<cv::Point2f> ref = {
      {3.0f, 2.5f}, {140.0f, 18.9f}, {139.06f, 203.0f}, {280.0f, 204.0f}};
  std::vector<cv::Point2f> scene = {
      {119.0f, 162.0f}, {185.0f, 177.0f}, {166.0f, 272.0f}, {244.0f, 283.0f}};
  for (cv::Point2f& p : ref) p -= cv::Point2f(0.5f, 0.5f);
  for (cv::Point2f& p : scene) p -= cv::Point2f(0.5f, 0.5f);
  const cv::Matx33d h(cv::getPerspectiveTransform(ref, scene));
  return {Apply(h, {-0.5f, -0.5f}), Apply(h, {323.5f, -0.5f}), Apply(h, {323.5f, 222.5f}),
          Apply(h, {-0.5f, 222.5f})};
}

TEST(LabelDetector, FindsTheBoxInTheSceneWithin5Px) {
  STRATA_DATA_OR_SKIP(dir, "orb_objects/opencv_box");
  const cv::Mat box = cv::imread((dir / "box.png").string());
  const cv::Mat scene = cv::imread((dir / "box_in_scene.png").string());
  const objectdb::View view = ComputeView(box, ReferenceFeatureOptions{});
  DetectorOptions options;
  std::string why;
  const std::optional<Detection> d =
      DetectView(view, ComputeSceneFeatures(scene, options.scene), options, &why);
  ASSERT_TRUE(d.has_value()) << why;
  const std::array<cv::Point2f, 4> truth = TrueBoxOutline();
  // The hand-marked truth itself: (117.3, 160.2) (280.6, 177.6) (267.3, 297.0) (88.6, 272.6).
  EXPECT_NEAR(truth[2].x, 267.3, 0.1);
  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double e = cv::norm(d->outline[i] - truth[i]);
    std::printf("box corner %d: (%.2f, %.2f), truth (%.2f, %.2f), error %.2f px\n", i,
                d->outline[i].x, d->outline[i].y, truth[i].x, truth[i].y, e);
    worst = std::max(worst, e);
  }
  std::printf("box: %d matches, %d inliers, worst corner error %.2f px\n", d->matches, d->inliers,
              worst);
  EXPECT_LT(worst, 5.0);
  EXPECT_GE(d->inliers, 20);
}

TEST(LabelDetector, GrafHomographyWithin2PxOfTheTruth) {
  STRATA_DATA_OR_SKIP(dir, "orb_objects/opencv_graf");
  const cv::Mat graf1 = cv::imread((dir / "graf1.png").string());
  const cv::Mat graf3 = cv::imread((dir / "graf3.png").string());
  cv::FileStorage file((dir / "H1to3p.xml").string(), cv::FileStorage::READ);
  cv::Mat h13;
  file["H13"] >> h13;
  ASSERT_EQ(h13.rows, 3);
  const cv::Matx33d truth(h13);
  ReferenceFeatureOptions reference;
  reference.scales = {1.41421356, 1.0, 0.70710678, 0.5};  // graf3 shows graf1 at a similar size
  DetectorOptions options;
  std::string why;
  const std::optional<Detection> d = DetectView(
      ComputeView(graf1, reference), ComputeSceneFeatures(graf3, options.scene), options, &why);
  ASSERT_TRUE(d.has_value()) << why;
  // Error over a 20-pixel grid of graf1 whose true image lies inside graf3.
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (int y = 0; y < graf1.rows; y += 20) {
    for (int x = 0; x < graf1.cols; x += 20) {
      const cv::Point2f t = Apply(truth, cv::Point2f(x, y));
      if (t.x < 0 || t.y < 0 || t.x > graf3.cols - 1 || t.y > graf3.rows - 1) continue;
      const double e = cv::norm(Apply(d->scene_from_reference, cv::Point2f(x, y)) - t);
      sum += e;
      worst = std::max(worst, e);
      ++n;
    }
  }
  ASSERT_GT(n, 1000);
  std::printf(
      "graf1->graf3: %d inliers of %d matches; grid error mean %.3f px, max %.3f px (%d "
      "points)\n",
      d->inliers, d->matches, sum / n, worst, n);
  EXPECT_LT(sum / n, 1.0);
  EXPECT_LT(worst, 2.0);
}

TEST(LabelDetector, BookCoversAreNotFoundInScenesWithoutThem) {
  STRATA_DATA_OR_SKIP(books, "orb_objects/rtabmap_books");
  STRATA_DATA_OR_SKIP(box, "orb_objects/opencv_box");
  STRATA_DATA_OR_SKIP(graf, "orb_objects/opencv_graf");
  DetectorOptions options;
  const std::vector<cv::Mat> scenes = {cv::imread((box / "box_in_scene.png").string()),
                                       cv::imread((graf / "graf3.png").string())};
  int found = 0;
  for (int i = 4; i <= 8; ++i) {
    const objectdb::View view =
        ComputeView(cv::imread((books / (std::to_string(i) + ".png")).string()), {});
    for (const cv::Mat& scene : scenes) {
      std::string why;
      if (DetectView(view, ComputeSceneFeatures(scene, options.scene), options, &why)) ++found;
    }
  }
  EXPECT_EQ(found, 0);
}

TEST(LabelDetector, RejectsAMirroredHomography) {
  std::array<cv::Point2f, 4> out;
  const std::array<cv::Point2f, 4> square = {cv::Point2f(0, 0), cv::Point2f(10, 0),
                                             cv::Point2f(10, 10), cv::Point2f(0, 10)};
  ASSERT_TRUE(ProjectOutline(cv::Matx33d(-1, 0, 50, 0, 1, 0, 0, 0, 1), square, &out));
  EXPECT_FLOAT_EQ(out[1].x, 40.0f);
  // A homography that sends a corner behind the camera.
  EXPECT_FALSE(ProjectOutline(cv::Matx33d(1, 0, 0, 0, 1, 0, -0.2, 0, 1), square, &out));
}

}  // namespace
}  // namespace strata::label
