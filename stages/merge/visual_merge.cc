#include "stages/merge/visual_merge.h"

#include "core/geometry/skew.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/progress.h"
#include "common/version.h"
#include "formats/features/features.h"
#include "formats/log/log.h"
#include "stages/match/match.h"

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
  const match::LaserOptions odometry_model;  // the laser front end's odometry noise model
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
        *node_stamp = c->first;
      }
    }
    return best;
  };
  // Odometry motion from stamp s to stamp t, with its covariance.
  auto bridge = [&](double s, double t, Eigen::Matrix3d* cov) {
    const Pose2 delta = Between(match::OdometryAt(odometry, s), match::OdometryAt(odometry, t));
    *cov = match::OdometryInformation(delta, odometry_model).inverse();
    return delta;
  };

  const bool use_icp = options.visual.icp;
  std::map<int64_t, strata::visual::IcpCloud> clouds;  // each prepared once for all its pairs
  auto cloud = [&](int64_t id) -> const strata::visual::IcpCloud& {
    auto it = clouds.find(id);
    if (it == clouds.end()) {
      const features::NodeCloud c = features::ReadNodeCloud(
          ResolveInside(options.features, features::NodeCloudPath(id), features_manifest));
      it = clouds.emplace(id, strata::visual::IcpCloud(c.points, options.visual.icp_options)).first;
    }
    return it->second;
  };
  Progress progress =
      options.progress ? Progress("strata-merge", "keyframes", kfs.size()) : Progress::Silent();
  const size_t laser_edges = g.edges.size();
  for (size_t j = 1; j < kfs.size(); ++j) {
    while (use_icp && !clouds.empty() &&
           clouds.begin()->first + options.visual.window < kfs[j].node_id) {
      clouds.erase(clouds.begin());
    }
    const size_t first =
        j >= static_cast<size_t>(options.visual.window) ? j - options.visual.window : 0;
    for (size_t i = first; i < j; ++i) {
      match::visual::PairResult p = match::visual::MatchPair(kfs[i], kfs[j], options.visual);
      if (p.accepted && use_icp && static_cast<int64_t>(j - i) <= options.visual.icp_max_gap) {
        match::visual::RefinePair(cloud(kfs[i].node_id), cloud(kfs[j].node_id), options.visual, &p);
      }
      PairRecord rec;
      rec.from_keyframe = kfs[i].node_id;
      rec.to_keyframe = kfs[j].node_id;
      double stamp_a = 0, stamp_b = 0;
      rec.from_node = nearest(kfs[i].stamp, &stamp_a);
      rec.to_node = nearest(kfs[j].stamp, &stamp_b);
      if (!p.accepted) {
        rec.reason = "visual pair " + p.reason;
      } else if (rec.from_node < 0 || rec.to_node < 0) {
        rec.reason = "no laser node within " + Format("%.3f s", options.max_stamp_gap_s);
      } else if (rec.from_node == rec.to_node) {
        rec.reason = "both keyframes nearest to laser node " + std::to_string(rec.from_node);
      } else {
        const Eigen::Isometry3d base_i_from_base_j =
            base_from_camera * p.from_from_to * base_from_camera.inverse();
        const Pose2 v = Planar(base_i_from_base_j);
        Eigen::Matrix3d cov_v;
        try {
          cov_v = PlanarCovariance(p.information, base_from_camera);
        } catch (const Error& e) {
          rec.reason = e.what();
          result.pairs.push_back(rec);
          continue;
        }
        Eigen::Matrix3d cov_a, cov_c;
        const Pose2 a = bridge(stamp_a, kfs[i].stamp, &cov_a);
        const Pose2 c = bridge(kfs[j].stamp, stamp_b, &cov_c);
        const Eigen::Matrix3d cov = ComposeCovariance(a, cov_a, v, cov_v, c, cov_c);
        posegraph::Edge e;
        e.from = rec.from_node;
        e.to = rec.to_node;
        e.kind = posegraph::EdgeKind::kVisual;
        e.measurement2 = a * v * c;
        e.information2 = options.information_scale * cov.inverse();
        e.information2 = 0.5 * (e.information2 + e.information2.transpose()).eval();
        if (!posegraph::InformationIsPositiveDefinite(e.information2)) {
          rec.reason = "merged information not positive definite";
        } else {
          g.edges.push_back(e);
          rec.merged = true;
          rec.reason = "merged: " + p.reason;
          ++result.visual_edges;
        }
      }
      result.pairs.push_back(rec);
    }
    progress.Update(j + 1);
  }
  progress.Finish();
  posegraph::Validate(g, options.out / posegraph::kGraphFileName);

  EnsureWritableDirectory(options.out);
  Json pairs = Json::array();
  for (const PairRecord& r : result.pairs) {
    pairs.push_back({{"from_keyframe", r.from_keyframe},
                     {"to_keyframe", r.to_keyframe},
                     {"from_node", r.from_node},
                     {"to_node", r.to_node},
                     {"merged", r.merged},
                     {"reason", r.reason}});
  }
  WriteJsonFile(options.out / "merge.json",
                Json{{"format", kReportFormat}, {"version", kReportVersion}, {"pairs", pairs}});
  Manifest m;
  m.tool = "strata-merge";
  m.tool_version = strata::kVersion;
  m.AddInput(options.out, laser_manifest, "laser_graph");
  m.AddInput(options.out, features_manifest, "features");
  m.AddInput(options.out, reader.manifest_path(), "log");
  const auto& v = options.visual;
  m.options = {{"window", v.window},
               {"max_distance", v.descriptor.max_distance},
               {"ratio", v.descriptor.ratio},
               {"cross_check", v.descriptor.cross_check},
               {"inlier_threshold_m", v.inlier_threshold_m},
               {"ransac_iterations", v.ransac_iterations},
               {"min_inliers", v.min_inliers},
               {"max_translation_m", v.max_translation_m},
               {"max_rotation_rad", v.max_rotation_rad},
               {"sigma_floor_m", v.sigma_floor_m},
               {"information_scale", v.information_scale},
               {"icp", v.icp},
               {"icp_max_gap", v.icp_max_gap},
               {"icp_information_scale", v.icp_information_scale},
               {"seed", v.seed},
               {"max_stamp_gap_s", options.max_stamp_gap_s},
               {"visual_information_scale", options.information_scale}};
  m.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  m.frames = {{"nodes", "map_from_base"}, {"edges", "from_from_to (base frames)"}};
  m.extra = {{"laser_edges", laser_edges},
             {"visual_pairs", result.pairs.size()},
             {"visual_edges", result.visual_edges}};
  m.files.push_back({"report", "merge.json", Sha256OfFile(options.out / "merge.json")});
  posegraph::WriteGraphFolder(options.out, g, m);
  return result;
}

}  // namespace strata::merge
