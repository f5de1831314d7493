// strata-import cut: a strata log cut to a time window, its odometry re-based (import.h).
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/log/log.h"
#include "formats/trajectory/tum.h"
#include "stages/import/import.h"

namespace strata::import {
namespace fs = std::filesystem;

namespace {

// The pose the window's first odometry sample is moved to.
Pose2 RebasePose(const CutOptions& o) {
  if (!o.rebase.empty()) return {o.rebase[0], o.rebase[1], NormalizeAngle(o.rebase[2])};
  // Drawn from the seed alone (mt19937_64, three uniform draws), so the same seed gives the same
  // pose on every machine: the draws are made from the raw integers, not by a distribution
  // whose algorithm the standard leaves to the library.
  std::mt19937_64 rng(o.rebase_seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };  // [0, 1)
  const double x = (2.0 * uniform() - 1.0) * o.rebase_extent_m;
  const double y = (2.0 * uniform() - 1.0) * o.rebase_extent_m;
  const double yaw = (2.0 * uniform() - 1.0) * std::numbers::pi;
  return {x, y, NormalizeAngle(yaw)};
}

}  // namespace

void CutLog(const Options& options, const std::string& tool) {
  const CutOptions& o = options.cut;
  if (!(o.from_s < o.to_s)) throw UsageError("cut: --from must be before --to");
  if (!o.rebase.empty() && o.rebase.size() != 3) {
    throw UsageError("cut: --rebase takes three numbers: x y yaw");
  }
  if (!o.rebase.empty() && o.rebase_seed != 0) {
    throw UsageError("cut: give --rebase or --rebase-seed, not both");
  }
  if (!(o.rebase_extent_m >= 0)) throw UsageError("cut: --rebase-extent must not be negative");
  const log::LogReader reader(options.input);
  const auto in_window = [&](double t) { return t >= o.from_s && t <= o.to_s; };
  log::LogInfo info = reader.info();
  const std::vector<log::OdometrySample> odometry =
      info.has_odometry ? reader.ReadOdometry() : std::vector<log::OdometrySample>{};
  const std::vector<log::LaserScan> scans =
      info.laser ? reader.ReadScans() : std::vector<log::LaserScan>{};
  const std::vector<log::RgbdFrame> frames =
      info.camera ? reader.ReadRgbdIndex() : std::vector<log::RgbdFrame>{};
  size_t kept_scans = 0, kept_frames = 0;
  for (const auto& s : scans) kept_scans += in_window(s.stamp);
  for (const auto& f : frames) kept_frames += in_window(f.stamp);
  if (kept_scans + kept_frames == 0) {
    throw Error(reader.manifest_path().string() + ": no scan or RGB-D frame between " +
                std::to_string(o.from_s) + " and " + std::to_string(o.to_s) + " s");
  }
  const bool rebase = !o.rebase.empty() || o.rebase_seed != 0;
  const Pose2 target = rebase ? RebasePose(o) : Pose2{};

  EnsureWritableDirectory(options.out);
  info.has_ground_truth = false;  // set again below when rows fall in the window
  log::LogWriter writer(options.out, info);
  bool first = true;
  Pose2 new_from_old;
  size_t kept_odometry = 0;
  for (const auto& s : odometry) {
    if (!in_window(s.stamp)) continue;
    if (first) {
      new_from_old = rebase ? target * s.odom_from_base.Inverse() : Pose2{};
      first = false;
    }
    writer.AddOdometry({s.stamp, new_from_old * s.odom_from_base});
    ++kept_odometry;
  }
  for (const auto& s : scans) {
    if (in_window(s.stamp)) writer.AddScan(s);
  }
  for (const auto& f : frames) {
    if (!in_window(f.stamp)) continue;
    for (const std::string* p : {&f.color_path, &f.depth_path}) {
      const fs::path to = options.out / *p;
      fs::create_directories(to.parent_path());
      fs::copy_file(reader.dir() / *p, to, fs::copy_options::overwrite_existing);
    }
    writer.AddRgbdFrameFiles(f);
  }
  size_t kept_truth = 0;
  if (reader.info().has_ground_truth) {
    trajectory::Trajectory truth;
    for (const auto& p : reader.ReadGroundTruth()) {
      if (in_window(p.stamp)) truth.push_back(p);
    }
    kept_truth = truth.size();
    if (!truth.empty()) writer.SetGroundTruth(truth);
  }
  if (!info.object_database.empty()) {
    const fs::path db = fs::path(info.object_database).begin()->string();  // its top folder
    fs::copy(reader.dir() / db, options.out / db,
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  }
  Json options_json = CutWindowTable().ToJson(o);
  if (!o.rebase.empty()) options_json["rebase"] = o.rebase;
  if (o.rebase_seed != 0) options_json.update(CutRandomRebaseTable().ToJson(o));
  writer.SetProvenance(tool, {{"source", "cut"}, {"cut", options_json}});
  writer.AddInput(reader.manifest_path(), "log");
  writer.SetReport({{"cut",
                     {{"odometry", kept_odometry},
                      {"scans", kept_scans},
                      {"rgbd_frames", kept_frames},
                      {"ground_truth", kept_truth},
                      {"odometry_rebased", rebase}}}});
  writer.Finish();
}

}  // namespace strata::import
