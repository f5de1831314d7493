// strata-cloudfuse against its floor in the same run (printed, never asserted): PCL's VoxelGrid,
// StatisticalOutlierRemoval and NormalEstimationOMP and OctoMap's insertPointCloud (one
// OcTree, discretized, the stage's range cut) over the same placed points, against the stage's
// Run on those keyframes at 1 thread and at every core. The stage does more than the floor: its
// one tree is a ColorOcTree that also averages the colour of every point (timed apart: the
// tree with and without colours), the mean viewpoint and colour per voxel, the node clouds'
// reading and SHA-256 checks, the floor and the labels, the PCD and OctoMap files.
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
#include "common/file_io.h"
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
  // The stage's one tree (a ColorOcTree) with and without the colour of every point: the
  // difference is what its colours cost beyond the floor's OcTree.
  auto our_tree = [&](bool with_colors) {
    return Time([&] {
      cloud::OctoMapBuilder b(o.octomap_resolution_m, o.octomap_max_range_m);
      const std::vector<std::array<uint8_t, 3>> none;
      for (const Scan& s : scans)
        b.ApplyColor(b.Cast(s.points, with_colors ? s.colors : none, s.origin));
    });
  };
  const Timed tree_plain = our_tree(false), tree_color = our_tree(true);
  // What the stage reads and writes that the floor, given the placed points, does not: every
  // node cloud read, checked against the extract manifest's SHA-256 and decoded; the fused
  // cloud's PCD (the stage's output read back and written again) and the two OctoMap files.
  const Timed reading = Time([&] {
    for (const auto& f : fm.files) {
      if (f.role != "cloud") continue;
      std::vector<uint8_t> bytes = ReadFileBytes(extract_dir / f.path);
      if (Sha256Hex(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size())) !=
          f.sha256) {
        std::fprintf(stderr, "cloudfuse_bench: %s changed\n", f.path.c_str());
      }
      features::DecodeNodeCloud(std::move(bytes), extract_dir / f.path);
    }
  });

  const Timed color = {tree_color.wall - tree_plain.wall, tree_color.cpu - tree_plain.cpu};
  const double floor_wall = voxel.wall + sor.wall + ne.wall + octo.wall;
  const double floor_cpu = voxel.cpu + sor.cpu + ne.cpu + octo.cpu;
  std::printf(
      "floor: VoxelGrid %.3f s wall / %.3f CPU (%zu voxels), SOR %.3f / %.3f (%zu kept), "
      "NormalEstimationOMP %.3f / %.3f, OctoMap insertPointCloud %.3f / %.3f (%zu leaves): "
      "%.3f s wall, %.3f CPU s\n",
      voxel.wall, voxel.cpu, voxels->size(), sor.wall, sor.cpu, kept->size(), ne.wall, ne.cpu,
      octo.wall, octo.cpu, leaves, floor_wall, floor_cpu);
  std::printf(
      "the stage's tree, 1 thread: without colours %.3f s wall / %.3f CPU, with %.3f / %.3f: "
      "the colours %.3f / %.3f\n",
      tree_plain.wall, tree_plain.cpu, tree_color.wall, tree_color.cpu, color.wall, color.cpu);
  Timed writing;
  for (const int threads : {1, cores}) {
    o.threads = threads;
    o.out = scratch / ("out" + std::to_string(threads));
    cloudfuse::Summary s;
    const Timed ours = Time([&] { s = cloudfuse::Run(o); });
    if (threads == 1) {
      const cloud::Cloud out = cloud::ReadPcd(o.out / "cloud.pcd");
      cloud::OctoMapBuilder b(o.octomap_resolution_m, o.octomap_max_range_m);
      for (const Scan& sc : scans) b.ApplyColor(b.Cast(sc.points, sc.colors, sc.origin));
      writing = Time([&] {
        cloud::WritePcd(scratch / "again.pcd", out, "cloudfuse_bench");
        b.WriteBt(scratch / "again.bt");
        b.WriteOt(scratch / "again.ot");
      });
      std::printf(
          "the stage's reading (node clouds, SHA-256, decoding) %.3f s wall / %.3f CPU, writing "
          "(cloud.pcd, octomap.bt, octomap.ot) %.3f / %.3f\n",
          reading.wall, reading.cpu, writing.wall, writing.cpu);
    }
    const double extra = color.cpu + reading.cpu + writing.cpu;
    std::printf(
        "strata-cloudfuse --threads %d: %.3f s wall, %.3f CPU s (%zu points out); to the floor: "
        "%.2fx wall, %.2fx CPU, %.2fx CPU without the colours, reading and writing\n",
        threads, ours.wall, ours.cpu, s.points, ours.wall / floor_wall, ours.cpu / floor_cpu,
        (ours.cpu - extra) / floor_cpu);
  }
  fs::remove_all(scratch);
  return 0;
}
