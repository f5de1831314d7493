// strata-cloudfuse against its floor in the same run (printed, never asserted): PCL's VoxelGrid,
// StatisticalOutlierRemoval and NormalEstimationOMP and OctoMap's insertPointCloud (one
// OcTree, discretized, the stage's range cut) over the same placed points, against the stage's
// Run on those keyframes at 1 thread and at every core. The stage does more than the floor: a
// second tree (the ColorOcTree, its own updates and the colour of every point), the mean
// viewpoint and colour per voxel, the floor and the labels, the PCD and OctoMap files; its
// ColorOcTree application is timed apart (ApplyColor).
//   cloudfuse_bench [TRAJECTORY.tum EXTRACT_DIR]
// Without arguments: the 29 TUM fr3_cabinet keyframes (STRATA_DATA) through strata-extract,
// placed on their motion-capture trajectory.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>

#include <octomap/OcTree.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>

#include "common/cpu_time.h"
#include "common/manifest.h"
#include "formats/cloud/cloud.h"
#include "formats/features/features.h"
#include "formats/trajectory/tum.h"
#include "stages/cloudfuse/cloudfuse.h"
#include "stages/extract/extract.h"
#include "tests/support/rgbd_testing.h"
#include "tests/support/testing.h"

namespace {
namespace fs = std::filesystem;
using namespace strata;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Timed {
  double wall = 0, cpu = 0;
};
template <typename F>
Timed Time(F&& f) {
  const double w = Now(), c = ProcessCpuSeconds();
  f();
  return {Now() - w, ProcessCpuSeconds() - c};
}

struct Scan {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<uint8_t, 3>> colors;
  Eigen::Vector3f origin;
};

}  // namespace

int main(int argc, char** argv) {
  fs::path trajectory, extract_dir;
  const fs::path scratch =
      fs::temp_directory_path() / ("cloudfuse_bench_" + std::to_string(getpid()));
  if (argc == 3) {
    trajectory = argv[1];
    extract_dir = argv[2];
  } else {
    const fs::path data = strata::testing::DataRoot() / "tum_fr3_cabinet_kf";
    if (!fs::exists(data)) {
      std::fprintf(stderr, "cloudfuse_bench: %s not found (set STRATA_DATA)\n", data.c_str());
      return 1;
    }
    rgbd_testing::MakeTumStyleLog(data, scratch / "log", "groundtruth.txt");
    extract::Options eo;
    eo.log = scratch / "log";
    eo.out = scratch / "extract";
    eo.progress = false;
    extract::Run(eo);
    trajectory = scratch / "log" / "groundtruth.tum";
    extract_dir = scratch / "extract";
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cloudfuse::Options o;
  o.graph = trajectory;
  o.features = extract_dir;
  o.progress = false;
  // The same placed points the stage fuses.
  const trajectory::Trajectory t = trajectory::ReadTum(trajectory);
  const Manifest fm = ReadManifest(extract_dir / "manifest.json", features::kManifestFormat,
                                   {features::kManifestVersion});
  const Eigen::Isometry3d base_from_camera =
      features::BaseFromCamera(fm, extract_dir / "manifest.json");
  std::vector<Scan> scans;
  size_t n_points = 0;
  for (const auto& f : fm.files) {
    if (f.role != "cloud") continue;
    const features::NodeCloud c = features::ReadNodeCloud(extract_dir / f.path);
    Eigen::Isometry3d map_from_base;
    if (!cloudfuse::PoseAt(t, c.stamp, o.max_pose_gap_s, &map_from_base)) continue;
    const Eigen::Isometry3f m = (map_from_base * base_from_camera).cast<float>();
    Scan s;
    s.origin = m.translation();
    for (const auto& p : c.points) s.points.push_back(m * p);
    s.colors = c.colors;
    n_points += s.points.size();
    scans.push_back(std::move(s));
  }
  std::printf("cloudfuse_bench: %zu keyframes, %zu points, %d cores\n", scans.size(), n_points,
              cores);
  // The floor.
  pcl::PointCloud<pcl::PointXYZ>::Ptr all(new pcl::PointCloud<pcl::PointXYZ>);
  for (const Scan& s : scans) {
    for (const auto& p : s.points) all->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr voxels(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr kept(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal> normals;
  const Timed voxel = Time([&] {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(all);
    grid.setLeafSize(o.voxel_m, o.voxel_m, o.voxel_m);
    grid.filter(*voxels);
  });
  const Timed sor = Time([&] {
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> f;
    f.setInputCloud(voxels);
    f.setMeanK(o.outlier_k);
    f.setStddevMulThresh(o.outlier_std);
    f.filter(*kept);
  });
  const Timed ne = Time([&] {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> e(cores);
    e.setInputCloud(kept);
    e.setKSearch(o.normal_k);
    e.compute(normals);
  });
  size_t leaves = 0;
  const Timed octo = Time([&] {
    octomap::OcTree tree(o.octomap_resolution_m);
    for (const Scan& s : scans) {
      octomap::Pointcloud pc;
      for (const auto& p : s.points) pc.push_back(p.x(), p.y(), p.z());
      tree.insertPointCloud(pc, octomap::point3d(s.origin.x(), s.origin.y(), s.origin.z()),
                            o.octomap_max_range_m, false, true);
    }
    leaves = tree.getNumLeafNodes();
  });
  // What the stage does beyond the floor's one tree: the colour tree, timed alone.
  const Timed color = Time([&] {
    cloud::OctoMapBuilder b(o.octomap_resolution_m, o.octomap_max_range_m);
    for (const Scan& s : scans) b.ApplyColor(b.Cast(s.points, s.colors, s.origin));
  });
  const double floor_wall = voxel.wall + sor.wall + ne.wall + octo.wall;
  const double floor_cpu = voxel.cpu + sor.cpu + ne.cpu + octo.cpu;
  std::printf(
      "floor: VoxelGrid %.3f s (%zu voxels), SOR %.3f s (%zu kept), NormalEstimationOMP "
      "%.3f s wall / %.3f CPU, OctoMap insertPointCloud %.3f s (%zu leaves): %.3f s wall, "
      "%.3f CPU s\n",
      voxel.wall, voxels->size(), sor.wall, kept->size(), ne.wall, ne.cpu, octo.wall, leaves,
      floor_wall, floor_cpu);
  std::printf(
      "stage extra, alone: the ColorOcTree (cast + apply + colours) %.3f s wall, %.3f CPU\n",
      color.wall, color.cpu);
  for (const int threads : {1, cores}) {
    o.threads = threads;
    o.out = scratch / ("out" + std::to_string(threads));
    cloudfuse::Summary s;
    const Timed ours = Time([&] { s = cloudfuse::Run(o); });
    std::printf(
        "strata-cloudfuse --threads %d: %.3f s wall, %.3f CPU s (%zu points out); "
        "ratio to the floor %.2fx wall, %.2fx wall without the colour tree\n",
        threads, ours.wall, ours.cpu, s.points, ours.wall / floor_wall,
        (ours.wall - color.wall / threads) / floor_wall);
  }
  fs::remove_all(scratch);
  return 0;
}
