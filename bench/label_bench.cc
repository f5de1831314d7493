// Figures for strata-label's detector (printed, never asserted):
//   BM_Keyframe/N/U   one keyframe searched for N objects: ORB on the keyframe (upsampled U
//                     times), matching, MAGSAC and the checks; items/s = keyframes per second
//                     (CPU time). N = 0, 5, 15, 50: the keyframes/s against the database size.
//   BM_BareOrb/U      the floor: OpenCV's ORB detect + compute alone, with the stage's ORB
//                     parameters, on the same keyframes already grey and resized U times.
// CPU figures are the process's (OpenCV's own threads included).
// With STRATA_LABEL_LOG="LOG TRAJECTORY DB" (a `make map` work folder's log, rasterize/
// trajectory.tum and objectdb): BM_LogStage, strata-label's Run at one thread over that log as
// make map runs it, and BM_LogBareOrb, the floor on every frame of the same log (decoding, grey
// and the 2x resize not timed); both in process CPU time.
// Keyframes: the 10 real Kinect views of tum_fr2_desk_slambook2/loop, in turn. Objects (up to
// 50, in this order): the 5 strata-sim objects of examples/objects, OpenCV's box, the 5
// rtabmap book covers, the 4 fr2_desk crops, then 35 crops (the central 320 x 240 pixels) of
// other real views (ICL living room, Open3D's, rtabmap's and TUM fr3_cabinet's colour frames),
// objects that are not in the keyframes; each with the default reference pyramid.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "formats/log/log.h"
#include "stages/label/detector.h"
#include "stages/label/label.h"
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

// Every image file of `dir`, sorted by name.
std::vector<fs::path> ImagesIn(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".png" || ext == ".jpg") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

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
    // 35 more: the central crops of frames of other recordings, spread over each folder.
    const std::pair<const char*, size_t> others[] = {{"icl_livingroom1_micro/image", 14},
                                                     {"open3d_testdata_rgbd/color", 5},
                                                     {"rtabmap_robot_rgbd/rgb", 2},
                                                     {"tum_fr3_cabinet_kf/rgb", 14}};
    const size_t named = images.size();
    for (const auto& [folder, count] : others) {
      const std::vector<fs::path> all = ImagesIn(root / folder);
      for (size_t k = 0; k < count && !all.empty(); ++k) {
        images.push_back(all[k * all.size() / count]);
      }
    }
    for (size_t i = 0; i < images.size(); ++i) {
      const fs::path& p = images[i];
      cv::Mat image = cv::imread(p.string());
      if (image.empty()) {
        std::fprintf(stderr, "label_bench: %s not found (set STRATA_DATA)\n", p.c_str());
        return d;
      }
      if (i >= named) {
        const cv::Rect centre((image.cols - 320) / 2, (image.rows - 240) / 2, 320, 240);
        image = image(centre & cv::Rect(0, 0, image.cols, image.rows)).clone();
      }
      objectdb::Object object;
      object.name = p.parent_path().filename().string() + "/" + p.stem().string();
      object.views.push_back(ComputeView(image, ReferenceFeatureOptions{}));
      d.db.objects.push_back(std::move(object));
    }
    if (d.db.objects.size() != 50) {
      std::fprintf(stderr, "label_bench: %zu objects, expected 50 (set STRATA_DATA)\n",
                   d.db.objects.size());
      return d;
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

// OpenCV's ORB with the stage's parameters (features.cc MakeOrb).
cv::Ptr<cv::ORB> StageOrb() {
  const SceneFeatureOptions o;
  return cv::ORB::create(o.features, static_cast<float>(o.level_scale), o.levels, 31, 0, 2,
                         cv::ORB::HARRIS_SCORE, 31, o.fast_threshold);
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
    ->ArgsProduct({{0, 5, 15, 50}, {1, 2}})
    ->ArgNames({"objects", "upsample"})
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

void BM_BareOrb(benchmark::State& state) {
  const Data& data = Load();
  if (!data.ok) {
    state.SkipWithError("data missing");
    return;
  }
  const double u = static_cast<double>(state.range(0));
  std::vector<cv::Mat> inputs;
  for (const cv::Mat& frame : data.frames) {
    cv::Mat gray, input;
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    cv::resize(gray, input, cv::Size(), u, u, cv::INTER_LINEAR);
    inputs.push_back(input);
  }
  const cv::Ptr<cv::ORB> orb = StageOrb();
  size_t i = 0, keypoints = 0;
  for (auto _ : state) {
    std::vector<cv::KeyPoint> k;
    cv::Mat descriptors;
    orb->detectAndCompute(inputs[i++ % inputs.size()], cv::noArray(), k, descriptors);
    keypoints += k.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["keypoints_per_kf"] =
      static_cast<double>(keypoints) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BareOrb)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("upsample")
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

// STRATA_LABEL_LOG's three paths.
struct LogInputs {
  fs::path log, trajectory, db;
};

void BM_LogStage(benchmark::State& state, const LogInputs& in) {
  label::Summary s;
  for (auto _ : state) {
    label::Options o;
    o.log = in.log;
    o.trajectory = in.trajectory;
    o.db = in.db;
    o.out = fs::temp_directory_path() / "label_bench_log";
    o.threads = 1;
    o.progress = false;
    s = label::Run(o);
  }
  fs::remove_all(fs::temp_directory_path() / "label_bench_log");
  state.counters["frames_searched"] = s.frames;
  state.counters["markers"] = s.markers;
}

void BM_LogBareOrb(benchmark::State& state, const LogInputs& in) {
  const log::LogReader reader(in.log);
  const std::vector<log::RgbdFrame> frames = reader.ReadRgbdIndex();
  const cv::Ptr<cv::ORB> orb = StageOrb();
  const double u = label::Options{}.detector.scene.upsample;
  size_t keypoints = 0;
  for (auto _ : state) {
    for (const log::RgbdFrame& f : frames) {
      state.PauseTiming();
      cv::Mat gray, input;
      cv::cvtColor(reader.LoadColor(f), gray, cv::COLOR_BGR2GRAY);
      cv::resize(gray, input, cv::Size(), u, u, cv::INTER_LINEAR);
      state.ResumeTiming();
      std::vector<cv::KeyPoint> k;
      cv::Mat descriptors;
      orb->detectAndCompute(input, cv::noArray(), k, descriptors);
      keypoints += k.size();
    }
  }
  state.counters["frames"] = static_cast<double>(frames.size());
  state.counters["keypoints_per_frame"] =
      static_cast<double>(keypoints) / static_cast<double>(frames.size() * state.iterations());
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (const char* spec = std::getenv("STRATA_LABEL_LOG")) {
    static LogInputs in;
    std::istringstream words(spec);
    std::string log, trajectory, db;
    words >> log >> trajectory >> db;
    in = {log, trajectory, db};
    for (auto* b : {benchmark::RegisterBenchmark("BM_LogStage", BM_LogStage, in),
                    benchmark::RegisterBenchmark("BM_LogBareOrb", BM_LogBareOrb, in)}) {
      b->Iterations(1)->MeasureProcessCPUTime()->Unit(benchmark::kSecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
