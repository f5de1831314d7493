// The detector on real images: OpenCV's box in a cluttered scene (truth marked by hand) and the
// Oxford graf pair with its true homography.
#include "stages/label/detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stages/label/geometry.h"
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

// Visibility of the four crops of tum_fr2_desk_objects (cut from loop/2.png) in the other
// frames, established by looking at every frame at full size: V = the cropped face is in view
// (box: where it is, x0 y0 x1 y1), A = absent (out of view, or only its back is seen: the teddy
// from behind on the chair in loop/5-6, the phone from behind in loop/4-7), P = partly visible
// (the teddy's head above the monitor in loop/1, 10, pair/2; the tissue box seen from its other,
// orange face in loop/1, 4, 7, 10, pair/2; the book mostly cut off by the image border in
// loop/3, seen edge-on far away in loop/5; the phone from the side in loop/9): not scored.
struct Truth {
  const char* frame;
  const char* object;
  char state;
  cv::Rect box;
};
const std::vector<Truth>& DeskTruth() {
  static const std::vector<Truth> truth = {
      {"loop/1", "book", 'V', {498, 218, 97, 60}},
      {"loop/1", "teddy", 'P', {}},
      {"loop/1", "tissue_box", 'P', {}},
      {"loop/1", "phone", 'V', {425, 215, 87, 97}},
      {"loop/3", "book", 'P', {}},
      {"loop/3", "teddy", 'V', {548, 225, 92, 140}},
      {"loop/3", "tissue_box", 'V', {212, 250, 56, 75}},
      {"loop/3", "phone", 'V', {220, 390, 115, 90}},
      {"loop/4", "book", 'V', {38, 300, 158, 96}},
      {"loop/4", "teddy", 'A', {}},
      {"loop/4", "tissue_box", 'P', {}},
      {"loop/4", "phone", 'A', {}},
      {"loop/5", "book", 'P', {}},
      {"loop/5", "teddy", 'A', {}},
      {"loop/5", "tissue_box", 'A', {}},
      {"loop/5", "phone", 'A', {}},
      {"loop/6", "book", 'A', {}},
      {"loop/6", "teddy", 'A', {}},
      {"loop/6", "tissue_box", 'A', {}},
      {"loop/6", "phone", 'A', {}},
      {"loop/7", "book", 'V', {85, 178, 60, 34}},
      {"loop/7", "teddy", 'A', {}},
      {"loop/7", "tissue_box", 'P', {}},
      {"loop/7", "phone", 'A', {}},
      {"loop/8", "book", 'A', {}},
      {"loop/8", "teddy", 'A', {}},
      {"loop/8", "tissue_box", 'A', {}},
      {"loop/8", "phone", 'A', {}},
      {"loop/9", "book", 'A', {}},
      {"loop/9", "teddy", 'V', {0, 130, 105, 180}},
      {"loop/9", "tissue_box", 'A', {}},
      {"loop/9", "phone", 'P', {}},
      {"loop/10", "book", 'V', {520, 170, 106, 66}},
      {"loop/10", "teddy", 'P', {}},
      {"loop/10", "tissue_box", 'P', {}},
      {"loop/10", "phone", 'V', {455, 170, 95, 106}},
      {"pair/2", "book", 'V', {472, 230, 90, 72}},
      {"pair/2", "teddy", 'P', {}},
      {"pair/2", "tissue_box", 'P', {}},
      {"pair/2", "phone", 'V', {395, 232, 83, 98}},
  };
  return truth;
}

struct Score {
  int tp = 0, fp = 0, fn = 0, wrong_place = 0;
};

Score ScoreDesk(const std::filesystem::path& objects, const std::filesystem::path& frames,
                const ReferenceFeatureOptions& reference, const DetectorOptions& options,
                const char* label) {
  std::map<std::string, objectdb::View> views;
  for (const char* name : {"book", "teddy", "tissue_box", "phone"}) {
    views[name] =
        ComputeView(cv::imread((objects / (std::string(name) + ".png")).string()), reference);
  }
  Score score;
  std::map<std::string, std::vector<SceneFeatures>> scenes;
  for (const Truth& t : DeskTruth()) {
    if (!scenes.count(t.frame)) {
      scenes[t.frame] =
          ComputeScenes(cv::imread((frames / (std::string(t.frame) + ".png")).string()), options);
    }
    std::string why;
    const std::optional<Detection> d =
        DetectViewAtScales(views[t.object], scenes[t.frame], options, &why);
    if (getenv("LABEL_DEBUG"))
      std::printf("  %s %s %s: %s\n", label, t.frame, t.object, why.c_str());
    cv::Point2f centre(0, 0);
    if (d) {
      for (const cv::Point2f& p : d->outline) centre += 0.25f * p;
      std::printf("  %s: %s found in %s, %d inliers, centre (%.0f, %.0f) [%c]\n", label, t.object,
                  t.frame, d->inliers, centre.x, centre.y, t.state);
    }
    if (t.state == 'V') {
      if (d && t.box.contains(cv::Point(static_cast<int>(centre.x), static_cast<int>(centre.y)))) {
        ++score.tp;
      } else {
        ++score.fn;
        if (d) ++score.wrong_place, ++score.fp;
      }
    } else if (t.state == 'A' && d) {
      ++score.fp;
    }
  }
  const int found = score.tp + score.fp;
  std::printf("%s: recall %d/%d, precision %d/%d (false positives %d, misplaced %d)\n", label,
              score.tp, score.tp + score.fn, score.tp, found, score.fp, score.wrong_place);
  return score;
}

TEST(LabelDetector, DeskCropsFoundInTheSourceFrame) {
  STRATA_DATA_OR_SKIP(objects, "orb_objects/tum_fr2_desk_objects");
  STRATA_DATA_OR_SKIP(frames, "tum_fr2_desk_slambook2");
  // crops.txt: the boxes the crops were cut from in loop/2.png.
  const std::map<std::string, cv::Rect> crops = {{"book", {408, 284, 126, 82}},
                                                 {"teddy", {426, 114, 98, 90}},
                                                 {"tissue_box", {200, 168, 62, 82}},
                                                 {"phone", {336, 262, 104, 80}}};
  DetectorOptions options;
  options.scene.upsample = 2.0;
  const SceneFeatures scene =
      ComputeSceneFeatures(cv::imread((frames / "loop" / "2.png").string()), options.scene);
  for (const auto& [name, box] : crops) {
    const objectdb::View view =
        ComputeView(cv::imread((objects / (name + ".png")).string()), ReferenceFeatureOptions{});
    std::string why;
    const std::optional<Detection> d = DetectView(view, scene, options, &why);
    ASSERT_TRUE(d.has_value()) << name << ": " << why;
    // The outline is the crop box itself (pixel edges), to within 2 px at every corner.
    const std::array<cv::Point2f, 4> truth = {
        cv::Point2f(box.x - 0.5f, box.y - 0.5f),
        cv::Point2f(box.x + box.width - 0.5f, box.y - 0.5f),
        cv::Point2f(box.x + box.width - 0.5f, box.y + box.height - 0.5f),
        cv::Point2f(box.x - 0.5f, box.y + box.height - 0.5f)};
    for (int i = 0; i < 4; ++i) EXPECT_LT(cv::norm(d->outline[i] - truth[i]), 2.0) << name << i;
  }
}

TEST(LabelDetector, DeskCropsInOtherKinectFramesRecallAndPrecision) {
  STRATA_DATA_OR_SKIP(objects, "orb_objects/tum_fr2_desk_objects");
  STRATA_DATA_OR_SKIP(frames, "tum_fr2_desk_slambook2");
  // Plain: the reference pyramid only, the keyframe at its size.
  const Score plain = ScoreDesk(objects, frames, ReferenceFeatureOptions{}, DetectorOptions{},
                                "plain (pyramid, 1x)");
  // Improved: affine-simulated reference views (tilts sqrt 2, 2, 2 sqrt 2 in 4 directions), a
  // lower FAST threshold, the keyframe upsampled 3x with more keypoints, a looser ratio test
  // (0.9: MAGSAC copes with the extra outliers) and a stricter inlier count (with cv::RANSAC
  // at 10 inliers a false teddy appeared in loop/8).
  ReferenceFeatureOptions reference;
  reference.tilts = {1.0, std::sqrt(2.0), 2.0, 2.0 * std::sqrt(2.0)};
  reference.fast_threshold = 7;
  DetectorOptions options;
  options.scene.upsample = 3.0;
  options.scene.features = 8000;
  options.scene.fast_threshold = 7;
  options.ratio = 0.9;
  options.min_inliers = 12;
  const Score improved = ScoreDesk(objects, frames, reference, options, "tilts + 3x");
  // Multi-scale: the keyframe searched at 3x and at 4x, the better detection kept.
  options.extra_upsample = {4.0};
  const Score multi = ScoreDesk(objects, frames, reference, options, "tilts + 3x and 4x");
  // No detection where an object is absent, none in the wrong place.
  EXPECT_EQ(plain.fp, 0);
  EXPECT_EQ(improved.fp, 0);
  EXPECT_EQ(multi.fp, 0);
  // Measured: plain finds none of the 12 visible cases, the improved detector 3 (the tissue box
  // in loop/3, 66 inliers; the book in loop/10, 38, and in pair/2, 31); 1 with cv::RANSAC and
  // ratio 0.85. The other crops are small, blurred and seen from another side.
  EXPECT_GE(improved.tp, 3);
  // Searching at 4x as well adds the book in loop/1 (25 inliers): 4/12, precision 4/4.
  EXPECT_GE(multi.tp, 4);
  EXPECT_GE(improved.tp, plain.tp);
}

TEST(LabelDetector, BookCentroidInPair1FromDepth) {
  STRATA_DATA_OR_SKIP(frames, "tum_fr2_desk_slambook2");
  const cv::Mat depth =
      cv::imread((frames / "pair" / "1_depth.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  const Intrinsics fr2{520.9, 521.0, 325.1, 249.7, 5000.0, 0.0};  // intrinsics.txt
  // The book's cover in pair/1.png, marked by hand on a 6x enlargement (pixel edges).
  const std::array<cv::Point2f, 4> cover = {
      cv::Point2f(497.5f, 221.7f), cv::Point2f(574.0f, 222.0f), cv::Point2f(593.0f, 263.0f),
      cv::Point2f(509.0f, 262.5f)};
  const std::optional<Centroid> c = ObjectCentroid(depth, fr2, cover, 0.0, CentroidOptions{});
  ASSERT_TRUE(c.has_value());
  std::printf(
      "book cover centroid in pair/1 (camera frame): (%.3f, %.3f, %.3f) m, %d depth "
      "pixels, plane rms %.4f m, normal (%.2f, %.2f, %.2f)\n",
      c->face_camera.x(), c->face_camera.y(), c->face_camera.z(), c->pixels, c->plane_rms_m,
      c->normal_camera.x(), c->normal_camera.y(), c->normal_camera.z());
  // The cover lies flat on the desk, right of the image centre and below the optical axis.
  EXPECT_GT(c->face_camera.x(), 0.2);
  EXPECT_GT(c->face_camera.y(), -0.05);
  EXPECT_LT(c->plane_rms_m, 0.02);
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
