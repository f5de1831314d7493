// Figures for strata-label's detector (printed, never asserted):
//   BM_Keyframe/N/U   one keyframe searched for N objects: ORB on the keyframe (upsampled U
//                     times), matching, MAGSAC and the checks; items/s = keyframes per second
//                     (CPU time).
// Keyframes: the 10 real Kinect views of tum_fr2_desk_slambook2/loop, in turn. Objects (up to
// 15, in this order): the 5 strata-sim objects of examples/objects, OpenCV's box, the 5
// rtabmap book covers, the 4 fr2_desk crops; each with the default reference pyramid.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "stages/label/detector.h"
#include "tests/support/testing.h"

namespace {
namespace fs = std::filesystem;
using namespace strata;
using namespace strata::label;

struct Data {
  objectdb::Database db;
  std::vector<cv::Mat> frames;
  bool ok = false;
};

const Data& Load() {
  static const Data data = [] {
    Data d;
    const fs::path root = strata::testing::DataRoot();
    const fs::path examples = strata::testing::SourceDir() / "examples" / "objects";
    std::vector<fs::path> images;
    for (const char* name : {"baxter", "fly_robot", "fox_robot", "robot_dog", "robot_fish"}) {
      images.push_back(examples / name / "reference.png");
    }
    images.push_back(root / "orb_objects/opencv_box/box.png");
    for (int i = 4; i <= 8; ++i) {
      images.push_back(root / "orb_objects/rtabmap_books" / (std::to_string(i) + ".png"));
    }
    for (const char* name : {"book", "teddy", "tissue_box", "phone"}) {
      images.push_back(root / "orb_objects/tum_fr2_desk_objects" / (std::string(name) + ".png"));
    }
    for (const fs::path& p : images) {
      const cv::Mat image = cv::imread(p.string());
      if (image.empty()) {
        std::fprintf(stderr, "label_bench: %s not found (set STRATA_DATA)\n", p.c_str());
        return d;
      }
      objectdb::Object object;
      object.name = p.parent_path().filename().string() + "/" + p.stem().string();
      object.views.push_back(ComputeView(image, ReferenceFeatureOptions{}));
      d.db.objects.push_back(std::move(object));
    }
    for (int i = 1; i <= 10; ++i) {
      d.frames.push_back(cv::imread(
          (root / "tum_fr2_desk_slambook2/loop" / (std::to_string(i) + ".png")).string()));
      if (d.frames.back().empty()) return d;
    }
    d.ok = true;
    return d;
  }();
  return data;
}

void BM_Keyframe(benchmark::State& state) {
  const Data& data = Load();
  if (!data.ok) {
    state.SkipWithError("data missing");
    return;
  }
  objectdb::Database db;
  db.objects.assign(data.db.objects.begin(), data.db.objects.begin() + state.range(0));
  size_t keypoints = 0;
  for (const objectdb::Object& o : db.objects) keypoints += o.views[0].keypoints.size();
  DetectorOptions options;
  options.scene.upsample = static_cast<double>(state.range(1));
  size_t i = 0, detections = 0;
  for (auto _ : state) {
    detections += DetectObjects(db, data.frames[i++ % data.frames.size()], options).size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["objects"] = static_cast<double>(state.range(0));
  state.counters["ref_keypoints"] = static_cast<double>(keypoints);
  state.counters["detections_per_kf"] =
      static_cast<double>(detections) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Keyframe)
    ->ArgsProduct({{0, 1, 2, 4, 8, 15}, {1, 2}})
    ->ArgNames({"objects", "upsample"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
