// RGB-D stage throughput on the real TUM fr3_cabinet keyframes (29 frames, 640x480). Prints
// figures; asserts nothing. Set STRATA_DATA to ../shared/data (default: that path).
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/cpu_time.h"
#include "stages/cloudfuse/cloud_ops.h"
#include "stages/cloudfuse/cloudfuse.h"
#include "stages/extract/extract.h"
#include "stages/loopclose/visual/visual_loopclose.h"
#include "stages/match/visual/visual_match.h"

namespace {
namespace fs = std::filesystem;
using namespace strata;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

double PeakMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

}  // namespace

int main() {
  const char* env = std::getenv("STRATA_DATA");
  const fs::path data = (env ? fs::path(env) : fs::path("../shared/data")) / "tum_fr3_cabinet_kf";
  if (!fs::exists(data / "associations.txt")) {
    std::fprintf(stderr, "rgbd_bench: %s not found (set STRATA_DATA)\n", data.c_str());
    return 1;
  }
  std::vector<cv::Mat> colors, depths;
  std::vector<double> stamps;
  std::ifstream in(data / "associations.txt");
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    double t1, t2;
    std::string rgb, depth;
    if (!(s >> t1 >> rgb >> t2 >> depth)) continue;
    colors.push_back(cv::imread((data / rgb).string(), cv::IMREAD_COLOR));
    depths.push_back(cv::imread((data / depth).string(), cv::IMREAD_UNCHANGED));
    stamps.push_back(t1);
  }
  const size_t n = colors.size();
  const features::Intrinsics k{640, 480, 535.4, 539.2, 320.1, 247.6};
  extract::Options eo;
  cv::setNumThreads(1);
  // Bare OpenCV ORB on the same decoded images, same settings.
  auto start = Clock::now();
  double cpu0 = ProcessCpuSeconds();
  for (size_t i = 0; i < n; ++i) {
    cv::Mat gray;
    cv::cvtColor(colors[i], gray, cv::COLOR_BGR2GRAY);
    auto orb = cv::ORB::create(eo.orb_features, static_cast<float>(eo.orb_scale), eo.orb_levels, 31,
                               0, 2, cv::ORB::HARRIS_SCORE, 31, eo.orb_fast_threshold);
    std::vector<cv::KeyPoint> kp;
    cv::Mat d;
    orb->detectAndCompute(gray, cv::noArray(), kp, d);
  }
  const double orb_s = Seconds(start), orb_cpu = ProcessCpuSeconds() - cpu0;
  features::FeatureFile file;
  file.intrinsics = k;
  std::vector<features::NodeCloud> clouds;
  start = Clock::now();
  cpu0 = ProcessCpuSeconds();
  for (size_t i = 0; i < n; ++i) {
    auto r = extract::ExtractFrame(colors[i], depths[i], k, 5000.0, eo);
    r.keyframe.node_id = static_cast<int64_t>(i);
    r.keyframe.stamp = stamps[i];
    r.cloud.node_id = static_cast<int64_t>(i);
    file.keyframes.push_back(std::move(r.keyframe));
    clouds.push_back(std::move(r.cloud));
  }
  const double extract_s = Seconds(start), extract_cpu = ProcessCpuSeconds() - cpu0;
  std::printf(
      "extract (1 thread, decoded images): %.1f keyframes/s wall, %.1f per CPU-s; bare OpenCV ORB "
      "%.1f keyframes/s wall, %.1f per CPU-s; ratio extract/ORB %.2f wall, %.2f CPU\n",
      n / extract_s, n / extract_cpu, n / orb_s, n / orb_cpu, extract_s / orb_s,
      extract_cpu / orb_cpu);
  // The same frames on every core (strata-extract's --threads): one frame per task.
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  start = Clock::now();
  cpu0 = ProcessCpuSeconds();
  {
    std::atomic<size_t> next{0};
    auto work = [&] {
      for (size_t i; (i = next.fetch_add(1)) < n;) {
        extract::ExtractFrame(colors[i], depths[i], k, 5000.0, eo);
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < cores; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
  }
  const double extract_par_s = Seconds(start), extract_par_cpu = ProcessCpuSeconds() - cpu0;
  std::printf("extract (%d threads, decoded images): %.1f keyframes/s wall (%.2f CPU-s)\n", cores,
              n / extract_par_s, extract_par_cpu);
  // Match: RANSAC only (one thread, then every core), then with ICP.
  match::visual::Options mo;
  mo.progress = false;
  mo.threads = 1;
  start = Clock::now();
  cpu0 = ProcessCpuSeconds();
  const auto ransac = match::visual::MatchKeyframes(file, Eigen::Isometry3d::Identity(), mo);
  const double match_s = Seconds(start), match_cpu = ProcessCpuSeconds() - cpu0;
  std::printf(
      "visual match, window %d, RANSAC only, 1 thread: %.1f keyframes/s wall, %.1f per CPU-s "
      "(%zu pairs)\n",
      mo.window, n / match_s, n / match_cpu, ransac.pairs.size());
  mo.threads = cores;
  start = Clock::now();
  cpu0 = ProcessCpuSeconds();
  match::visual::MatchKeyframes(file, Eigen::Isometry3d::Identity(), mo);
  const double match_par_s = Seconds(start), match_par_cpu = ProcessCpuSeconds() - cpu0;
  std::printf("visual match, RANSAC only, %d threads: %.1f keyframes/s wall (%.2f CPU-s)\n", cores,
              n / match_par_s, match_par_cpu);
  std::printf(
      "extract + match (RANSAC): 1 thread %.1f keyframes/s wall, %.1f per CPU-s; %d threads "
      "%.1f keyframes/s wall (the CPU rate on %d idle cores: %.1f)\n",
      n / (extract_s + match_s), n / (extract_cpu + match_cpu), cores,
      n / (extract_par_s + match_par_s), cores, cores * n / (extract_par_cpu + match_par_cpu));
  // The stage as the pipeline runs it: RANSAC, then GICP with projective association and
  // Gauss-Newton (core/visual/icp.h) on the node clouds (read from an extract folder, each
  // prepared once for its pairs) for pairs up to icp_max_gap apart.
  const fs::path scratch =
      fs::temp_directory_path() / ("strata-rgbd-bench-" + std::to_string(getpid()));
  fs::create_directories(scratch / features::kCloudFolder);
  for (const auto& c : clouds)
    features::WriteNodeCloud(scratch / features::NodeCloudPath(c.node_id), c);
  double icp_s[2], icp_cpu[2];
  int refined = 0;
  for (int pass = 0; pass < 2; ++pass) {
    mo.threads = pass == 0 ? 1 : cores;
    start = Clock::now();
    cpu0 = ProcessCpuSeconds();
    const auto icp =
        match::visual::MatchKeyframes(file, Eigen::Isometry3d::Identity(), mo, scratch);
    icp_s[pass] = Seconds(start);
    icp_cpu[pass] = ProcessCpuSeconds() - cpu0;
    refined = 0;
    for (const auto& p : icp.pairs) refined += p.icp_refined;
  }
  fs::remove_all(scratch);
  std::printf(
      "visual match with ICP (stage defaults: voxel %.2f m, pairs up to %d apart, %d refined): "
      "1 thread %.1f keyframes/s wall, %.1f per CPU-s (%.2f CPU-s); %d threads %.1f keyframes/s "
      "wall (%.2f CPU-s)\n",
      mo.icp_options.voxel_m, mo.icp_max_gap, refined, n / icp_s[0], n / icp_cpu[0], icp_cpu[0],
      cores, n / icp_s[1], icp_cpu[1]);
  std::printf(
      "extract + match with ICP: 1 thread %.1f keyframes/s wall; %d threads %.1f keyframes/s "
      "wall (the CPU rate on %d idle cores: %.1f)\n",
      n / (extract_s + icp_s[0]), cores, n / (extract_par_s + icp_s[1]), cores,
      cores * n / (extract_par_cpu + icp_cpu[1]));
  // Loop closure detection and verification.
  posegraph::Graph chain;
  chain.dimension = posegraph::Dimension::kSE3;
  for (size_t i = 0; i < n; ++i) {
    posegraph::Node node;
    node.id = static_cast<int64_t>(i);
    chain.nodes.push_back(node);
  }
  loopclose::visual::Options lo;
  lo.progress = false;
  start = Clock::now();
  const auto loops = loopclose::visual::DetectLoops(file, chain, Eigen::Isometry3d::Identity(), lo);
  const double loop_s = Seconds(start);
  std::printf("visual loopclose: %.1f keyframes/s (%d accepted", n / loop_s, loops.accepted);
  for (const auto& c : loops.candidates) {
    if (c.accepted) {
      std::printf(", %lld -> %lld", static_cast<long long>(c.match),
                  static_cast<long long>(c.query));
    }
  }
  std::printf("; a chain without the front end's edges, so window pairs count)\n");
  // Cloudfuse voxel map against PCL VoxelGrid on the same points (identity poses).
  std::vector<Eigen::Vector3f> all;
  for (const auto& c : clouds) all.insert(all.end(), c.points.begin(), c.points.end());
  start = Clock::now();
  cloudfuse::VoxelMap map(0.02);
  for (const auto& c : clouds) {
    for (size_t i = 0; i < c.points.size(); ++i) map.Insert(c.points[i], c.colors[i], {0, 0, 0});
  }
  const auto cells = map.Sorted();
  const double fuse_s = Seconds(start);
  start = Clock::now();
  const size_t pcl_count = cloudfuse::PclVoxelGridCount(all, 0.02f);
  const double pcl_s = Seconds(start);
  std::printf(
      "cloudfuse voxel map: %.2f Mpoints/s (%zu voxels); PCL VoxelGrid %.2f Mpoints/s "
      "(%zu voxels); time ratio ours/PCL %.2f\n",
      all.size() / fuse_s / 1e6, cells.size(), all.size() / pcl_s / 1e6, pcl_count, fuse_s / pcl_s);
  std::printf("peak RSS of this process: %.0f MiB\n", PeakMiB());
  return 0;
}
