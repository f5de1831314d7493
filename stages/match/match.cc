#include "stages/match/match.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <sstream>

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/progress.h"
#include "common/text.h"
#include "common/version.h"
#include "core/scan_matching/log_geometry.h"
#include "core/scan_matching/scan_matching.h"

namespace strata::match {
namespace fs = std::filesystem;
namespace sm = scan_matching;

LaserResult RunLaserFrontEnd(const log::LaserCalibration& calibration,
                             const std::vector<log::LaserScan>& scans,
                             const std::vector<log::OdometrySample>& odometry,
                             const LaserOptions& o,
                             const std::function<void(size_t)>& on_progress) {
  LaserResult result;
  result.graph.dimension = posegraph::Dimension::kSE2;
  const sm::ScanGeometry geometry = sm::ScanGeometryOf(calibration);
  const size_t n = scans.size();
  result.scan_poses.resize(n);
  result.stats.scans = static_cast<int>(n);
  if (n == 0) return result;

  std::vector<Pose2> odom(n);
  for (size_t i = 0; i < n; ++i) odom[i] = strata::geometry::OdometryAt(odometry, scans[i].stamp);
  const bool have_odometry = !odometry.empty();
  const double window_linear = have_odometry ? o.window_linear_m : o.no_odometry_window_linear_m;
  const double window_angular =
      have_odometry ? o.window_angular_rad : o.no_odometry_window_angular_rad;

  WorkerPool pool(o.threads > 0 ? o.threads : cli::DefaultThreads());
  std::deque<sm::Points> submap;  // keyframe scans in the map frame, beam order
  std::unique_ptr<sm::LikelihoodField> field;
  int since_rebuild = 0;
  auto rebuild_field = [&] {
    std::vector<sm::Points> scans_map(submap.begin(), submap.end());
    field = std::make_unique<sm::LikelihoodField>(scans_map, o.resolution_m, o.sigma_m,
                                                  window_linear + 1.0, o.max_gap_m, &pool);
  };

  size_t last_kf = 0;
  double travelled = 0.0;
  Eigen::Matrix3d last_info = Eigen::Matrix3d::Identity();
  bool last_info_valid = false;
  double score_sum = 0.0;

  auto add_keyframe = [&](size_t i, const sm::Points& beam_points) {
    posegraph::Node node;
    node.id = static_cast<int64_t>(i);
    node.stamp = scans[i].stamp;
    node.pose2 = result.scan_poses[i];
    result.graph.nodes.push_back(node);
    result.keyframes.push_back({node.id, static_cast<int64_t>(i), scans[i].stamp});
    submap.push_back(sm::Transform(result.scan_poses[i], beam_points));
    while (static_cast<int>(submap.size()) > o.submap_keyframes) submap.pop_front();
    // The field gains the new keyframe in place; it is rebuilt from the window (dropping the
    // oldest keyframes) every half window, or when the new scan leaves its rectangle.
    ++since_rebuild;
    if (field == nullptr || since_rebuild >= std::max(1, o.submap_keyframes / 2) ||
        !field->Add(submap.back(), o.max_gap_m)) {
      rebuild_field();
      since_rebuild = 0;
    }
  };

  {
    const sm::Points first = sm::ScanToPoints(scans[0].ranges, geometry, o.max_range_m);
    result.scan_poses[0] = Pose2{};
    add_keyframe(0, first);
  }
  Pose2 last_increment{};  // constant-velocity prediction when there is no odometry
  const bool calibrate = have_odometry && o.calibrate_odometry_scale;
  geometry::OdometryScale odometry_scale;
  // The current run of 2D fits: its first scan (kNoSegment: none).
  constexpr size_t kNoSegment = std::numeric_limits<size_t>::max();
  size_t segment_start = kNoSegment;
  constexpr double kScaleSegmentM = 1.0;
  for (size_t i = 1; i < n; ++i) {
    if (on_progress && i % 50 == 0) on_progress(i);
    const Pose2 odom_step = have_odometry ? Between(odom[i - 1], odom[i]) : Pose2{};
    const Pose2 delta = !have_odometry ? last_increment
                        : calibrate ? geometry::ScaledTranslation(odom_step, odometry_scale.Scale())
                                    : odom_step;
    const Pose2 predicted = result.scan_poses[i - 1] * delta;
    const sm::Points beam_points = sm::ScanToPoints(scans[i].ranges, geometry, o.max_range_m);
    const sm::Points points = sm::VoxelFilter(beam_points, o.voxel_m);
    Pose2 pose = predicted;
    bool accepted = false;
    sm::RefineResult fine;
    sm::Degeneracy degeneracy;
    if (static_cast<int>(points.size()) < o.min_points || field == nullptr) {
      ++result.stats.skipped;
    } else {
      const sm::MatchResult coarse =
          sm::BruteForceMatch(*field, points, predicted,
                              {window_linear, window_angular, o.angular_step_rad}, 0.0, 0.0, &pool);
      fine = sm::Refine(*field, points, coarse.pose, coarse.pose,
                        {o.translation_weight, o.rotation_weight, 20}, &pool);
      const double jump = std::hypot(fine.pose.x - predicted.x, fine.pose.y - predicted.y);
      if (fine.score >= o.min_score && jump <= 2.0 * window_linear + 0.1 &&
          std::abs(NormalizeAngle(fine.pose.yaw - predicted.yaw)) <= 2.0 * window_angular) {
        accepted = true;
        pose = fine.pose;
        degeneracy = sm::DetectDegeneracy(fine.hessian, o.degenerate_ratio);
        if (degeneracy.degenerate) {
          // Along the weak axis the scan says nothing: keep the odometry prediction there.
          const Eigen::Vector2d t = pose.translation();
          const Eigen::Vector2d v = degeneracy.weak_axis;
          const Eigen::Vector2d corrected = t + v * v.dot(predicted.translation() - t);
          pose.x = corrected.x();
          pose.y = corrected.y();
          ++result.stats.degenerate;
        }
        ++result.stats.matched;
        score_sum += fine.score;
      } else {
        ++result.stats.rejected;
      }
    }
    result.scan_poses[i] = pose;
    last_increment = Between(result.scan_poses[i - 1], pose);
    // A run of scans the matches fixed in 2D measures the odometry's scale, segment by segment:
    // over a segment of kScaleSegmentM the odometry's noise is small against its length (on
    // single steps it would bias the least-squares scale low).
    const bool constrained = accepted && !degeneracy.degenerate;
    if (have_odometry) {
      if (!constrained) {
        segment_start = kNoSegment;
      } else if (segment_start == kNoSegment) {
        segment_start = i;
      } else {
        const Pose2 odom_segment = Between(odom[segment_start], odom[i]);
        if (std::hypot(odom_segment.x, odom_segment.y) >= kScaleSegmentM) {
          odometry_scale.Add(Between(result.scan_poses[segment_start], pose), odom_segment);
          segment_start = i;
        }
      }
    }
    travelled += std::hypot(last_increment.x, last_increment.y);

    const Pose2 since_kf = Between(result.scan_poses[last_kf], pose);
    const bool is_keyframe = travelled >= o.keyframe_distance_m ||
                             std::abs(since_kf.yaw) >= o.keyframe_rotation_rad || i + 1 == n;
    if (accepted) {
      Eigen::Matrix3d info = sm::MatchInformation(fine, o.information_scale);
      if (degeneracy.degenerate) info = sm::WithoutWeakAxis(info, degeneracy.weak_axis);
      last_info = info;
      last_info_valid = true;
    }
    if (!is_keyframe) continue;

    const int64_t from = static_cast<int64_t>(last_kf);
    const int64_t to = static_cast<int64_t>(i);
    const Pose2 odom_delta =
        have_odometry ? Between(odom[last_kf], odom[i]) : Between(result.scan_poses[last_kf], pose);
    posegraph::Edge odom_edge;
    odom_edge.from = from;
    odom_edge.to = to;
    odom_edge.kind = posegraph::EdgeKind::kOdometry;
    odom_edge.measurement2 = odom_delta;
    odom_edge.information2 = strata::geometry::OdometryInformation(odom_delta, o.odometry);
    add_keyframe(i, beam_points);
    result.graph.edges.push_back(odom_edge);
    if (last_info_valid && accepted) {
      posegraph::Edge scan_edge;
      scan_edge.from = from;
      scan_edge.to = to;
      scan_edge.kind = posegraph::EdgeKind::kScan;
      scan_edge.measurement2 = Between(result.scan_poses[last_kf], pose);
      scan_edge.information2 = sm::InformationInFrame(last_info, pose.yaw);
      result.graph.edges.push_back(scan_edge);
    }
    last_kf = i;
    travelled = 0.0;
    last_info_valid = false;
  }
  result.stats.keyframes = static_cast<int>(result.graph.nodes.size());
  if (have_odometry) {
    const double scale = odometry_scale.Scale();
    if (calibrate) {
      // The odometry edges in the scale the whole log measured (the predictions above could
      // only use the scale measured so far).
      for (posegraph::Edge& e : result.graph.edges) {
        if (e.kind != posegraph::EdgeKind::kOdometry) continue;
        e.measurement2 = geometry::ScaledTranslation(e.measurement2, scale);
        e.information2 = strata::geometry::OdometryInformation(e.measurement2, o.odometry);
      }
    }
    result.stats.odometry_scale = scale;
    result.stats.odometry_scale_evidence_m = odometry_scale.EvidenceM();
  }
  result.stats.mean_score = result.stats.matched > 0 ? score_sum / result.stats.matched : 0.0;
  return result;
}

namespace {

void RunLaser(const Options& options, const log::LogReader& reader, const std::string& tool) {
  const log::LogInfo& info = reader.info();
  const std::vector<log::LaserScan> scans = reader.ReadScans();
  const std::vector<log::OdometrySample> odometry =
      info.has_odometry ? reader.ReadOdometry() : std::vector<log::OdometrySample>{};
  if (scans.empty()) throw ErrorInFile(reader.manifest_path(), "the log has no scans");
  Progress progress(tool, "scans", scans.size());
  const LaserResult result = RunLaserFrontEnd(*info.laser, scans, odometry, options.laser,
                                              [&](size_t i) { progress.Update(i); });
  progress.Finish();
  if (result.stats.matched == 0 && scans.size() > 1) {
    throw Error(reader.dir().string() + ": no scan could be matched (min_score " +
                text::ShortestDouble(options.laser.min_score) +
                "); is the laser calibration right?");
  }
  EnsureWritableDirectory(options.out);
  keyframes::Write(options.out / "keyframes.txt", result.keyframes);
  Manifest manifest;
  manifest.tool = tool;
  manifest.tool_version = kVersion;
  manifest.AddInput(options.out, reader.manifest_path(), "log");
  manifest.options = {{"sensor", "laser"}, {"laser", LaserOptionTable().ToJson(options.laser)}};
  manifest.AddFile(options.out, "keyframes", "keyframes.txt");
  const LaserStats& s = result.stats;
  manifest.extra["front_end"] = {{"sensor", "laser"},          {"scans", s.scans},
                                 {"keyframes", s.keyframes},   {"matched", s.matched},
                                 {"rejected", s.rejected},     {"skipped", s.skipped},
                                 {"degenerate", s.degenerate}, {"mean_score", s.mean_score}};
  if (!odometry.empty()) {
    manifest.extra["front_end"]["odometry_scale"] = {
        {"scale", s.odometry_scale},
        {"evidence_m", s.odometry_scale_evidence_m},
        {"applied", options.laser.calibrate_odometry_scale}};
  } else {
    // A log without odometry records the prior instead.
    manifest.extra["front_end"]["odometry_prior"] = {
        {"prior",
         "none: the log has no odometry; each scan seeded by the previous motion "
         "(constant velocity)"},
        {"window_linear_m", options.laser.no_odometry_window_linear_m},
        {"window_angular_rad", options.laser.no_odometry_window_angular_rad}};
  }
  manifest.extra["node_ids"] = "scan index in the log";
  posegraph::WriteGraphFolder(options.out, result.graph, manifest);
}

}  // namespace

const cli::OptionTable<LaserOptions>& LaserOptionTable() {
  using T = cli::OptionTable<LaserOptions>;
  using geometry::OdometryNoise;
  static const T table = {
      {"keyframe_distance_m", "--keyframe-distance", &LaserOptions::keyframe_distance_m,
       "New keyframe after this travel, m"},
      {"keyframe_rotation_rad", "--keyframe-rotation", &LaserOptions::keyframe_rotation_rad,
       "New keyframe after this rotation, rad"},
      {"submap_keyframes", "--submap-keyframes", &LaserOptions::submap_keyframes,
       "Keyframes in the local submap matched against"},
      {"max_range_m", "--max-range", &LaserOptions::max_range_m, "Beams beyond are not matched, m"},
      {"resolution_m", "--resolution", &LaserOptions::resolution_m,
       "Likelihood field cell size, m"},
      {"sigma_m", "--sigma", &LaserOptions::sigma_m, "Likelihood field kernel width, m"},
      {"max_gap_m", "--max-gap", &LaserOptions::max_gap_m,
       "Consecutive beam points closer are joined in the field, m"},
      {"voxel_m", "--voxel", &LaserOptions::voxel_m, "Thinning of the matched scan, m"},
      {"window_linear_m", "--window-linear", &LaserOptions::window_linear_m,
       "Correlative search half-width, m"},
      {"window_angular_rad", "--window-angular", &LaserOptions::window_angular_rad,
       "Correlative search half-width, rad"},
      {"angular_step_rad", "--angular-step", &LaserOptions::angular_step_rad,
       "Correlative search step, rad"},
      {"translation_penalty", "--translation-penalty", &LaserOptions::translation_penalty,
       "Correlative score discount exp(-p |dt|^2) away from the seed, per m^2"},
      {"rotation_penalty", "--rotation-penalty", &LaserOptions::rotation_penalty,
       "Correlative score discount exp(-p dyaw^2) away from the seed, per rad^2"},
      {"translation_weight", "--translation-weight", &LaserOptions::translation_weight,
       "Refinement pull towards the coarse pose, per m"},
      {"rotation_weight", "--rotation-weight", &LaserOptions::rotation_weight,
       "Refinement pull towards the coarse pose, per rad"},
      {"min_score", "--min-score", &LaserOptions::min_score, "Matches scoring below use odometry"},
      {"min_points", "--min-points", &LaserOptions::min_points,
       "Scans with fewer points are not matched"},
      {"degenerate_ratio", "--degenerate-ratio", &LaserOptions::degenerate_ratio,
       "Hessian eigenvalue ratio below which a match is degenerate"},
      {"information_scale", "--information-scale", &LaserOptions::information_scale,
       "Fit curvature to information factor (accounts for correlated beams)"},
      {"calibrate_odometry_scale", "--calibrate-odometry-scale",
       &LaserOptions::calibrate_odometry_scale,
       "Correct the odometry by its distance scale (measured from the scan matches either way, "
       "in the manifest's front_end)",
       cli::kOnOff},
      {"odom_trans_per_m", "--odom-trans-per-m",
       T::Member(&LaserOptions::odometry, &OdometryNoise::trans_per_m), "Odometry sigma per metre"},
      {"odom_rot_per_rad", "--odom-rot-per-rad",
       T::Member(&LaserOptions::odometry, &OdometryNoise::rot_per_rad),
       "Odometry yaw sigma per radian"},
      {"odom_rot_per_m", "--odom-rot-per-m",
       T::Member(&LaserOptions::odometry, &OdometryNoise::rot_per_m),
       "Odometry yaw sigma per metre, rad/m"},
      {"odom_min_trans_m", "--odom-min-trans",
       T::Member(&LaserOptions::odometry, &OdometryNoise::min_trans_m),
       "Odometry translation sigma floor, m"},
      {"odom_min_rot_rad", "--odom-min-rot",
       T::Member(&LaserOptions::odometry, &OdometryNoise::min_rot_rad),
       "Odometry rotation sigma floor, rad"},
      // Recorded in the manifest's front_end, and only for a log without odometry.
      {"", "--no-odometry-window-linear", &LaserOptions::no_odometry_window_linear_m,
       "Search half-width without odometry (constant-velocity seed), m", cli::kNotInManifest},
      {"", "--no-odometry-window-angular", &LaserOptions::no_odometry_window_angular_rad,
       "Search half-width without odometry (constant-velocity seed), rad", cli::kNotInManifest}};
  return table;
}

void Run(const Options& options, const std::string& tool) {
  const log::LogReader reader(options.log);
  const std::string sensor =
      log::ResolveSensor(options.sensor, reader.info(), reader.manifest_path());
  if (sensor == "laser") return RunLaser(options, reader, tool);
  throw UsageError(
      options.log.string() +
      ": the log holds RGB-D frames and no laser scans; the visual front end reads the "
      "keyframes strata-extract writes: strata-extract LOG --out KEYFRAMES, then "
      "strata-match KEYFRAMES --sensor visual");
}

}  // namespace strata::match
