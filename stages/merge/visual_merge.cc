#include "stages/merge/visual_merge.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/geometry/odometry.h"
#include "formats/features/features.h"
#include "formats/log/log.h"
#include "types/skew.h"

namespace strata::merge {
namespace fs = std::filesystem;
using posegraph::Matrix6d;

namespace {

// SE(2) adjoint for ξ = (x, y, θ): T exp(ξ) = exp(Ad_T ξ) T.
Eigen::Matrix3d Adjoint2(const Pose2& t) {
  const double c = std::cos(t.yaw), s = std::sin(t.yaw);
  Eigen::Matrix3d a;
  a << c, -s, t.y, s, c, -t.x, 0, 0, 1;
  return a;
}

std::string Format(const char* fmt, double a) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, fmt, a);
  return buffer;
}

void CheckOptions(const Options& o) {
  if (!(o.max_stamp_gap_s >= 0)) throw UsageError("--max-stamp-gap-s must be non-negative");
  if (!(o.information_scale > 0)) throw UsageError("--visual-information-scale must be positive");
  if (o.visual.window < 1) throw UsageError("--visual-window must be at least 1");
}

}  // namespace

const cli::OptionTable<Options>& OptionTable() {
  using T = cli::OptionTable<Options>;
  auto descriptor = [](auto field) {
    using F = std::remove_reference_t<decltype(std::declval<visual::MatchOptions&>().*field)>;
    return T::Ref<F>([field](Options& o) -> F& { return o.visual.descriptor.*field; });
  };
  static const T table = {
      {"window", "--visual-window", T::Member(&Options::visual, &visual::PairOptions::window),
       "Keyframes each keyframe is matched with", cli::kValue, CLI::PositiveNumber},
      {"max_distance", "--max-distance", descriptor(&visual::MatchOptions::max_distance),
       "Descriptor matches farther than this (bits of 256) are dropped", cli::kValue,
       CLI::Range(0, 256)},
      {"ratio", "--ratio", descriptor(&visual::MatchOptions::ratio),
       "Lowe's ratio: best < ratio * second best (1 disables)", cli::kValue, CLI::Range(0.0, 1.0)},
      {"cross_check", "--cross-check", descriptor(&visual::MatchOptions::cross_check),
       "Keep only mutual nearest neighbours"},
      {"inlier_threshold_m", "--inlier-threshold-m",
       T::Member(&Options::visual, &visual::PairOptions::inlier_threshold_m),
       "RANSAC inlier distance, m", cli::kValue, CLI::PositiveNumber},
      {"ransac_iterations", "--ransac-iterations",
       T::Member(&Options::visual, &visual::PairOptions::ransac_iterations),
       "RANSAC samples at most", cli::kValue, CLI::PositiveNumber},
      {"min_inliers", "--min-inliers",
       T::Member(&Options::visual, &visual::PairOptions::min_inliers),
       "Fewer RANSAC inliers: pair refused"},
      {"max_translation_m", "--max-translation-m",
       T::Member(&Options::visual, &visual::PairOptions::max_translation_m),
       "A pair moving farther between its keyframes is refused, m"},
      {"max_rotation_rad", "--max-rotation-rad",
       T::Member(&Options::visual, &visual::PairOptions::max_rotation_rad),
       "A pair turning more between its keyframes is refused, rad"},
      {"sigma_floor_m", "--sigma-floor-m",
       T::Member(&Options::visual, &visual::PairOptions::sigma_floor_m),
       "A pair's residual sigma is never taken below this, m"},
      {"information_scale", "--pair-information-scale",
       T::Member(&Options::visual, &visual::PairOptions::information_scale),
       "Feature correlation factor on a pair's information"},
      {"icp", "--icp", T::Member(&Options::visual, &visual::PairOptions::icp),
       "Refine pairs by ICP on the node clouds"},
      {"icp_max_gap", "--icp-max-gap",
       T::Member(&Options::visual, &visual::PairOptions::icp_max_gap),
       "ICP only for pairs at most this many keyframes apart"},
      {"icp_information_scale", "--icp-information-scale",
       T::Member(&Options::visual, &visual::PairOptions::icp_information_scale),
       "Point correlation factor on an ICP pair's information"},
      {"seed", "--seed", T::Member(&Options::visual, &visual::PairOptions::seed),
       "RANSAC seed (the outputs are a function of it)"},
      {"max_stamp_gap_s", "--max-stamp-gap-s", &Options::max_stamp_gap_s,
       "A keyframe farther than this from every laser node is not merged", cli::kValue,
       CLI::NonNegativeNumber},
      {"visual_information_scale", "--visual-information-scale", &Options::information_scale,
       "Extra factor on the merged edges' information", cli::kValue, CLI::PositiveNumber},
      {"icp_voxel_m", "--icp-voxel",
       T::Ref<double>([](Options& o) -> double& { return o.visual.icp_options.voxel_m; }),
       "GICP's voxel subsampling, m", cli::kValue, CLI::PositiveNumber},
      {"icp_source_stride", "--icp-source-stride",
       T::Ref<int>([](Options& o) -> int& { return o.visual.icp_options.source_stride; }),
       "GICP: every n-th point of the source cloud takes part", cli::kValue, CLI::PositiveNumber},
      {"min_inlier_ratio", "--min-inlier-ratio",
       T::Member(&Options::visual, &visual::PairOptions::min_inlier_ratio),
       "Inliers per correspondence below this: pair refused", cli::kValue, CLI::Range(0.0, 1.0)},
      {"icp_max_change_m", "--icp-max-change-m",
       T::Member(&Options::visual, &visual::PairOptions::icp_max_change_m),
       "ICP moving RANSAC's answer farther than this is refused, m"},
      {"icp_max_change_rad", "--icp-max-change-rad",
       T::Member(&Options::visual, &visual::PairOptions::icp_max_change_rad),
       "... or turning it more than this, rad"},
      {"visual_loops", "--visual-loops", &Options::visual_loops,
       "Visual loops: a strata-loopclose --sensor visual folder made without a front end "
       "(EXTRACT EXTRACT), moved onto the laser keyframes",
       cli::kGivenInManifest},
      {"variance_components", "--variance-components", &Options::variance_components,
       "Scale each sensor's information by its variance component (needs --loop-check)"}};
  return table;
}

const cli::OptionTable<LoopCheckOptions>& LoopOptionTable() {
  using L = LoopCheckOptions;
  static const cli::OptionTable<L> table = {
      {"check", "--loop-check", &L::enabled,
       "Check each loop by the other sensor, solve robustly, write loops.json"},
      {"laser_map_nodes", "--loop-laser-map-nodes", &L::laser_map_nodes,
       "Laser check: keyframes each side of a loop's first node in its local map"},
      {"laser_exclude_nodes", "--loop-laser-exclude-nodes", &L::laser_exclude_nodes,
       "Laser check: ... without those this near its second node"},
      {"max_free_share", "--loop-max-free-share", &L::max_free_share,
       "Laser check: a larger share of the scan's points in free space contradicts"},
      {"laser_max_range_m", "--loop-laser-max-range", &L::laser_max_range_m,
       "Laser check: beams beyond are not used, m"},
      {"laser_resolution_m", "--loop-laser-resolution", &L::laser_resolution_m,
       "Laser check: cell of the local likelihood field, m"},
      {"laser_sigma_m", "--loop-laser-sigma", &L::laser_sigma_m,
       "Laser check: the field's sigma, m"},
      {"laser_max_gap_m", "--loop-laser-max-gap", &L::laser_max_gap_m,
       "Laser check: beam points closer are joined in the field, m"},
      {"laser_voxel_m", "--loop-laser-voxel", &L::laser_voxel_m,
       "Laser check: thinning of the matched scan, m"},
      {"agree_hit_ratio", "--loop-hit-ratio", &L::agree_hit_ratio,
       "Laser check: share of scan points on surfaces a fit needs"},
      {"agree_m", "--loop-agree-m", &L::agree_m,
       "The other sensor's fit within this: agreement, m"},
      {"agree_rad", "--loop-agree-rad", &L::agree_rad, "... and within this, rad"},
      {"min_view_overlap", "--loop-view-overlap", &L::min_view_overlap,
       "Camera check: share of points the other view should see for a failed match to "
       "contradict"},
      {"max_view_yaw_rad", "--loop-max-view-yaw", &L::max_view_yaw_rad,
       "Camera check: views turned farther apart may not match, rad"},
      {"outlier_chi2", "--loop-outlier-chi2", &L::outlier_chi2,
       "Robust solve: chi2 above which a loop is set aside"},
      {"drift_base_m", "--loop-drift-base", &L::drift_base_m,
       "Laser trajectory check: drift window without travel, m"},
      {"drift_per_m", "--loop-drift-per-m", &L::drift_per_m,
       "... its growth per metre travelled between the loop's nodes"},
      {"drift_max_m", "--loop-drift-max", &L::drift_max_m, "... its cap, m"},
      {"drift_base_rad", "--loop-drift-base-rad", &L::drift_base_rad,
       "... in heading without travel, rad"},
      {"drift_rad_per_m", "--loop-drift-rad-per-m", &L::drift_rad_per_m,
       "... its growth per metre, rad"},
      {"drift_max_rad", "--loop-drift-max-rad", &L::drift_max_rad, "... its cap, rad"}};
  return table;
}

const char* EdgeModelName(EdgeModel model) {
  switch (model) {
    case kOdometry:
      return "odometry";
    case kLaserMatch:
      return "laser matches";
    case kLaserLoop:
      return "laser loops";
    case kVisualPair:
      return "visual pairs (RANSAC)";
    case kVisualPairIcp:
      return "visual pairs (ICP)";
    case kVisualLoop:
      return "visual loops";
    case kEdgeModels:
      break;
  }
  return "?";
}

Pose2 Planar(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.rotation();
  return {t.translation().x(), t.translation().y(), std::atan2(r(1, 0), r(0, 0))};
}

Eigen::Matrix3d PlanarCovariance(const Matrix6d& camera_information,
                                 const Eigen::Isometry3d& base_from_camera) {
  const Eigen::LLT<Matrix6d> llt(camera_information);
  if (llt.info() != Eigen::Success) throw Error("visual information is not positive definite");
  Eigen::Matrix<double, 6, 1> d;
  d << 1, 1, 1, 2, 2, 2;
  // Covariance of the camera-frame perturbation (ρ, θ): e = (ρ, θ/2).
  const Matrix6d cov_c = d.asDiagonal() * llt.solve(Matrix6d::Identity()) * d.asDiagonal();
  const Eigen::Matrix3d r = base_from_camera.rotation();
  Matrix6d ad = Matrix6d::Zero();
  ad.topLeftCorner<3, 3>() = r;
  ad.topRightCorner<3, 3>() = Skew(base_from_camera.translation()) * r;
  ad.bottomRightCorner<3, 3>() = r;
  const Matrix6d cov_b = ad * cov_c * ad.transpose();
  const int index[3] = {0, 1, 5};  // ρx, ρy, θz
  Eigen::Matrix3d planar;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) planar(i, j) = cov_b(index[i], index[j]);
  return 0.5 * (planar + planar.transpose());
}

Eigen::Matrix3d ComposeCovariance(const Pose2& a, const Eigen::Matrix3d& cov_a, const Pose2& v,
                                  const Eigen::Matrix3d& cov_v, const Pose2& c,
                                  const Eigen::Matrix3d& cov_c) {
  // a exp(α) v exp(ν) c exp(γ) = (a v c) exp(Ad_{(vc)⁻¹} α + Ad_{c⁻¹} ν + γ).
  const Eigen::Matrix3d ja = Adjoint2((v * c).Inverse());
  const Eigen::Matrix3d jv = Adjoint2(c.Inverse());
  const Eigen::Matrix3d cov = ja * cov_a * ja.transpose() + jv * cov_v * jv.transpose() + cov_c;
  return 0.5 * (cov + cov.transpose());
}

Result Run(const Options& options) {
  CheckOptions(options);
  Result result;
  result.graph = posegraph::ReadGraphFolder(options.laser_graph);
  posegraph::Graph& g = result.graph;
  const fs::path laser_manifest = ManifestDir(options.laser_graph) / "manifest.json";
  if (!g.is_se2()) throw ErrorInFile(laser_manifest, "the laser graph must be SE(2)");
  std::vector<std::pair<double, int64_t>> nodes;  // (stamp, id), sorted
  for (const posegraph::Node& n : g.nodes) {
    if (!n.stamp) {
      throw ErrorInFile(laser_manifest, "node " + std::to_string(n.id) + " has no stamp");
    }
    nodes.emplace_back(*n.stamp, n.id);
  }
  std::sort(nodes.begin(), nodes.end());
  if (nodes.empty()) throw ErrorInFile(laser_manifest, "the laser graph has no nodes");
  const log::LogReader reader(options.log);
  if (!reader.info().has_odometry) {
    throw ErrorInFile(reader.manifest_path(), "the log has no wheel odometry to bridge stamps");
  }
  const std::vector<log::OdometrySample> odometry = reader.ReadOdometry();
  const geometry::OdometryNoise odometry_model;  // the laser front end's (its defaults)
  Manifest fm;
  const features::FeatureFile file = features::ReadExtractFolder(options.features, &fm);
  const fs::path features_manifest = options.features / "manifest.json";
  const Eigen::Isometry3d base_from_camera = features::BaseFromCamera(fm, features_manifest);
  const auto& kfs = file.keyframes;

  // The laser node nearest in stamp, or -1 beyond max_stamp_gap_s.
  auto nearest = [&](double stamp, double* node_stamp) -> int64_t {
    auto it = std::lower_bound(nodes.begin(), nodes.end(), std::make_pair(stamp, INT64_MIN));
    int64_t best = -1;
    double gap = options.max_stamp_gap_s;
    for (auto c : {it, it == nodes.begin() ? it : it - 1}) {
      if (c == nodes.end()) continue;
      if (std::abs(c->first - stamp) <= gap) {
        gap = std::abs(c->first - stamp);
        best = c->second;
        if (node_stamp != nullptr) *node_stamp = c->first;
      }
    }
    return best;
  };
  // Odometry motion from stamp s to stamp t, with its covariance.
  auto bridge = [&](double s, double t, Eigen::Matrix3d* cov) {
    const Pose2 delta =
        Between(geometry::OdometryAt(odometry, s), geometry::OdometryAt(odometry, t));
    *cov = geometry::OdometryInformation(delta, odometry_model).inverse();
    return delta;
  };

  // base_i_from_base_j (information over the g2o error of camera_from_camera, the fit's frame)
  // between keyframes at stamps s_i and s_j as an edge between the laser nodes nearest to them:
  // false, with the reason, when it cannot be attached.
  auto attach = [&](double s_i, double s_j, const Eigen::Isometry3d& base_i_from_base_j,
                    const Matrix6d& information, const Eigen::Isometry3d& fit_frame,
                    int64_t* from_node, int64_t* to_node, posegraph::Edge* e, std::string* reason) {
    double stamp_a = 0, stamp_b = 0;
    *from_node = nearest(s_i, &stamp_a);
    *to_node = nearest(s_j, &stamp_b);
    if (*from_node < 0 || *to_node < 0) {
      *reason = "no laser node within " + Format("%.3f s", options.max_stamp_gap_s);
      return false;
    }
    if (*from_node == *to_node) {
      *reason = "both keyframes nearest to laser node " + std::to_string(*from_node);
      return false;
    }
    const Pose2 v = Planar(base_i_from_base_j);
    Eigen::Matrix3d cov_v;
    try {
      cov_v = PlanarCovariance(information, fit_frame);
    } catch (const Error& error) {
      *reason = error.what();
      return false;
    }
    Eigen::Matrix3d cov_a, cov_c;
    const Pose2 a = bridge(stamp_a, s_i, &cov_a);
    const Pose2 c = bridge(s_j, stamp_b, &cov_c);
    const Eigen::Matrix3d cov = ComposeCovariance(a, cov_a, v, cov_v, c, cov_c);
    e->from = *from_node;
    e->to = *to_node;
    e->measurement2 = a * v * c;
    e->information2 = options.information_scale * cov.inverse();
    e->information2 = 0.5 * (e->information2 + e->information2.transpose()).eval();
    if (!posegraph::InformationIsPositiveDefinite(e->information2)) {
      *reason = "merged information not positive definite";
      return false;
    }
    return true;
  };

  const bool use_icp = options.visual.icp;
  const int threads = options.threads > 0 ? options.threads : 1;
  const size_t window = static_cast<size_t>(options.visual.window);
  // ICP clouds, each prepared once for all its pairs: those of a block's keyframes and the window
  // before it.
  std::map<int64_t, strata::visual::IcpCloud> clouds;
  Progress progress =
      options.progress ? Progress("strata-merge", "keyframes", kfs.size()) : Progress::Silent();
  const size_t laser_edges = g.edges.size();
  for (const posegraph::Edge& e : g.edges) {
    result.edge_model.push_back(e.kind == posegraph::EdgeKind::kOdometry ? kOdometry
                                : e.kind == posegraph::EdgeKind::kLoop   ? kLaserLoop
                                                                         : kLaserMatch);
  }
  // Keyframes in blocks: a block's pairs (each a function of its two keyframes alone) are matched
  // on the workers, then attached in order, so the graph does not depend on the thread count.
  constexpr size_t kBlock = 32;
  for (size_t j0 = 1; j0 < kfs.size(); j0 += kBlock) {
    const size_t j1 = std::min(kfs.size(), j0 + kBlock);
    const size_t first = j0 >= window ? j0 - window : 0;
    std::vector<std::pair<size_t, size_t>> todo;  // (i, j)
    for (size_t j = j0; j < j1; ++j) {
      for (size_t i = j >= window ? j - window : 0; i < j; ++i) todo.emplace_back(i, j);
    }
    if (use_icp) {
      while (!clouds.empty() && clouds.begin()->first < kfs[first].node_id) {
        clouds.erase(clouds.begin());
      }
      std::vector<size_t> missing;
      for (size_t k = first; k < j1; ++k) {
        if (!clouds.count(kfs[k].node_id)) missing.push_back(k);
      }
      std::vector<std::unique_ptr<strata::visual::IcpCloud>> made(missing.size());
      ParallelFor(missing.size(), threads, [&](size_t m) {
        const features::NodeCloud c = features::ReadNodeCloud(ResolveInside(
            options.features, features::NodeCloudPath(kfs[missing[m]].node_id), features_manifest));
        made[m] = std::make_unique<strata::visual::IcpCloud>(c.points, options.visual.icp_options);
      });
      for (size_t m = 0; m < missing.size(); ++m) {
        clouds.emplace(kfs[missing[m]].node_id, std::move(*made[m]));
      }
    }
    std::vector<strata::visual::PairResult> matched(todo.size());
    ParallelFor(todo.size(), threads, [&](size_t k) {
      const auto [i, j] = todo[k];
      strata::visual::PairResult& p = matched[k];
      p = strata::visual::MatchPair(kfs[i], kfs[j], options.visual);
      if (p.accepted && use_icp && static_cast<int64_t>(j - i) <= options.visual.icp_max_gap) {
        strata::visual::RefinePair(clouds.at(kfs[i].node_id), clouds.at(kfs[j].node_id),
                                   options.visual, &p);
      }
    });
    for (size_t k = 0; k < todo.size(); ++k) {
      const auto [i, j] = todo[k];
      const strata::visual::PairResult& p = matched[k];
      PairRecord rec;
      rec.from_keyframe = kfs[i].node_id;
      rec.to_keyframe = kfs[j].node_id;
      if (!p.accepted) {
        rec.from_node = nearest(kfs[i].stamp, nullptr);
        rec.to_node = nearest(kfs[j].stamp, nullptr);
        rec.reason = "visual pair " + p.reason;
      } else {
        const Eigen::Isometry3d base_i_from_base_j =
            base_from_camera * p.from_from_to * base_from_camera.inverse();
        posegraph::Edge e;
        if (attach(kfs[i].stamp, kfs[j].stamp, base_i_from_base_j, p.information, base_from_camera,
                   &rec.from_node, &rec.to_node, &e, &rec.reason)) {
          e.kind = posegraph::EdgeKind::kVisual;
          // Switchable, as a loop is: a pair can be wrong and still agree with its neighbours
          // (a RANSAC fit aliased by a repeating texture puts every pair of one keyframe off by
          // the same shift), and only the laser and the odometry then say so. The robust back
          // end sets such a pair aside; a pair consistent with the graph keeps its full weight.
          e.switchable = true;
          g.edges.push_back(e);
          result.edge_model.push_back(p.icp_refined ? kVisualPairIcp : kVisualPair);
          rec.merged = true;
          rec.reason = "merged: " + p.reason;
          ++result.visual_edges;
        }
      }
      result.pairs.push_back(rec);
    }
    progress.Update(j1);
  }
  progress.Finish();
  if (options.loops.enabled) {
    LoopContext context;
    context.reader = &reader;
    context.file = &file;
    context.base_from_camera = base_from_camera;
    context.laser_edges = laser_edges;
    context.odometry = [&](double s, double t) {
      Eigen::Matrix3d unused;
      return bridge(s, t, &unused);
    };
    context.attach = attach;
    FuseLoops(options, context, &result);
    // The pairs the robust solve set aside (the fused graph keeps the pairs' edges in order).
    size_t merged = 0;
    for (size_t k = 0; k < g.edges.size(); ++k) {
      if (g.edges[k].kind != posegraph::EdgeKind::kVisual) continue;
      while (!result.pairs[merged].merged) ++merged;
      PairRecord& rec = result.pairs[merged++];
      if (result.set_aside[k]) {
        rec.set_aside = true;
        rec.reason += "; set aside by the robust solve of the fused graph";
        ++result.visual_edges_set_aside;
      }
    }
  }
  posegraph::Validate(g, options.out / posegraph::kGraphFileName);

  EnsureWritableDirectory(options.out);
  Json pairs = Json::array();
  for (const PairRecord& r : result.pairs) {
    pairs.push_back({{"from_keyframe", r.from_keyframe},
                     {"to_keyframe", r.to_keyframe},
                     {"from_node", r.from_node},
                     {"to_node", r.to_node},
                     {"merged", r.merged},
                     {"set_aside", r.set_aside},
                     {"reason", r.reason}});
  }
  WriteJsonFile(options.out / "merge.json",
                Json{{"format", kReportFormat}, {"version", kReportVersion}, {"pairs", pairs}});
  if (options.loops.enabled) {
    WriteJsonFile(options.out / "loops.json", LoopAuditJson(options, result));
  }
  Manifest m;
  m.tool = "strata-merge";
  m.tool_version = strata::kVersion;
  m.AddInput(options.out, laser_manifest, "laser_graph");
  m.AddInput(options.out, features_manifest, "features");
  m.AddInput(options.out, reader.manifest_path(), "log");
  if (!options.visual_loops.empty()) {
    m.AddInput(options.out, ManifestDir(options.visual_loops) / "manifest.json", "visual_loops");
  }
  m.options = OptionTable().ToJson(options);
  m.options["loops"] = LoopOptionTable().ToJson(options.loops);
  m.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  m.frames = {{"nodes", "map_from_base"}, {"edges", "from_from_to (base frames)"}};
  m.extra = {{"laser_edges", laser_edges},
             {"visual_pairs", result.pairs.size()},
             {"visual_edges", result.visual_edges}};
  if (options.loops.enabled) m.extra["visual_edges_set_aside"] = result.visual_edges_set_aside;
  m.files.push_back({"report", "merge.json", Sha256OfFile(options.out / "merge.json")});
  if (options.loops.enabled) {
    auto count = [&](const std::string& outcome) {
      return std::count_if(result.loops.begin(), result.loops.end(),
                           [&](const LoopRecord& r) { return r.outcome == outcome; });
    };
    m.extra["loops"] = {{"loops", result.loops.size()},
                        {"accepted", count("kept")},
                        {"down_weighted", count("down-weighted")},
                        {"rejected", count("rejected")},
                        {"skipped", count("skipped")}};
    m.AddFile(options.out, "loop_audit", "loops.json");
  }
  if (options.loops.enabled && options.variance_components) {
    Json groups = Json::array();
    for (const VarianceGroup& v : result.variance.groups) {
      groups.push_back({{"group", v.name},
                        {"edges", v.edges},
                        {"estimated", {v.estimated[0], v.estimated[1]}},
                        {"scale", {v.scale_translation, v.scale_rotation}},
                        {"chi2", {v.chi2[0], v.chi2[1]}},
                        {"redundancy", {v.redundancy[0], v.redundancy[1]}}});
    }
    m.extra["variance_components"] = {{"iterations", result.variance.iterations},
                                      {"converged", result.variance.converged},
                                      {"groups", groups}};
  }
  posegraph::WriteGraphFolder(options.out, g, m);
  return result;
}

}  // namespace strata::merge
