#include "stages/match/visual/visual_match.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <optional>

#include "common/cli.h"
#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/version.h"
#include "core/visual/rigid.h"

namespace strata::match::visual {
namespace fs = std::filesystem;
using posegraph::Matrix6d;

namespace {

std::string Format(const char* fmt, double a, double b = 0) {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, fmt, a, b);
  return buffer;
}

void CheckOptions(const Options& o) {
  if (o.window < 1) throw UsageError("--window must be at least 1");
  if (o.min_inliers < 3) throw UsageError("--min-inliers must be at least 3");
  if (!(o.inlier_threshold_m > 0)) throw UsageError("--inlier-threshold-m must be positive");
  if (o.ransac_iterations < 1) throw UsageError("--ransac-iterations must be at least 1");
  if (!(o.descriptor.ratio > 0) || o.descriptor.ratio > 1) {
    throw UsageError("--ratio must be in (0, 1]");
  }
  if (!(o.sigma_floor_m > 0) || !(o.information_scale > 0) || !(o.lost_sigma_m > 0) ||
      !(o.lost_sigma_rad > 0)) {
    throw UsageError("sigmas and the information scale must be positive");
  }
  if (!(o.icp_options.voxel_m > 0)) throw UsageError("--icp-voxel must be positive");
  if (o.icp_options.max_iterations < 1) throw UsageError("--icp-max-iterations must be at least 1");
  if (!(o.icp_options.min_cost_decrease >= 0) || o.icp_options.min_cost_decrease >= 1) {
    throw UsageError("--icp-min-cost-decrease must be in [0, 1)");
  }
  if (!(o.icp_options.epsilon_translation_m > 0))
    throw UsageError("--icp-epsilon must be positive");
  if (o.icp_max_gap < 1) throw UsageError("--icp-max-gap must be at least 1");
}

// Keyframes [begin, end) of a source read in order, indexed by their position in the file.
class Window {
 public:
  Window(size_t count, const KeyframeSource& next) : count_(count), next_(next) {}
  size_t size() const { return count_; }
  // Drops the keyframes before `begin`, reads up to `end`.
  void Keep(size_t begin, size_t end) {
    while (first_ < begin && !kept_.empty()) {
      kept_.pop_front();
      ++first_;
    }
    while (first_ + kept_.size() < end) {
      features::Keyframe k;
      if (!next_(&k)) {
        throw Error("keyframe source ended after " + std::to_string(first_ + kept_.size()) +
                    " of " + std::to_string(count_) + " keyframes");
      }
      kept_.push_back(std::move(k));
    }
  }
  const features::Keyframe& operator[](size_t i) const { return kept_.at(i - first_); }

 private:
  size_t count_;
  const KeyframeSource& next_;
  std::deque<features::Keyframe> kept_;
  size_t first_ = 0;  // index of kept_.front()
};

}  // namespace

Result MatchKeyframeSource(size_t count, const KeyframeSource& next,
                           const Eigen::Isometry3d& base_from_camera, const Options& options,
                           const fs::path& extract_dir) {
  CheckOptions(options);
  Result result;
  posegraph::Graph& g = result.graph;
  g.dimension = posegraph::Dimension::kSE3;
  // The keyframes in memory: those of the current block and the `window` before it.
  Window kfs(count, next);
  const Eigen::Isometry3d camera_from_base = base_from_camera.inverse();
  auto to_base = [&](const Eigen::Isometry3d& c) {
    return base_from_camera * c * camera_from_base;
  };
  Progress progress =
      options.progress ? Progress("strata-match", "keyframes", kfs.size()) : Progress::Silent();
  Eigen::Isometry3d last_motion = Eigen::Isometry3d::Identity();  // base frame, previous step
  const bool use_icp = options.icp && !extract_dir.empty();
  const int threads = std::max(1, options.threads > 0 ? options.threads : cli::DefaultThreads());
  // Keyframes are taken in blocks: the pairs of a block (each a pure function of its two
  // keyframes and the seed) are matched in parallel, then joined in order, so the graph does not
  // depend on the thread count. Only the clouds of a block and its window are in memory.
  const size_t block = static_cast<size_t>(std::max(8, 4 * threads));
  std::map<int64_t, strata::visual::IcpCloud> clouds;  // each prepared once for all its pairs
  for (size_t j0 = 0; j0 < kfs.size(); j0 += block) {
    const size_t j1 = std::min(kfs.size(), j0 + block);
    kfs.Keep(j0 >= static_cast<size_t>(options.window) ? j0 - options.window : 0, j1);
    struct Job {
      size_t i, j;
    };
    std::vector<Job> jobs;
    for (size_t j = std::max<size_t>(j0, 1); j < j1; ++j) {
      const size_t first = j >= static_cast<size_t>(options.window) ? j - options.window : 0;
      for (size_t i = first; i < j; ++i) jobs.push_back({i, j});
    }
    if (use_icp) {
      const size_t first = j0 >= static_cast<size_t>(options.window) ? j0 - options.window : 0;
      while (!clouds.empty() && clouds.begin()->first < kfs[first].node_id) {
        clouds.erase(clouds.begin());
      }
      std::vector<int64_t> missing;
      for (size_t k = first; k < j1; ++k) {
        if (!clouds.count(kfs[k].node_id)) missing.push_back(kfs[k].node_id);
      }
      std::vector<std::optional<strata::visual::IcpCloud>> prepared(missing.size());
      ParallelFor(missing.size(), threads, [&](size_t n) {
        prepared[n].emplace(
            features::ReadNodeCloud(extract_dir / features::NodeCloudPath(missing[n])).points,
            options.icp_options);
      });
      for (size_t n = 0; n < missing.size(); ++n) {
        clouds.emplace(missing[n], std::move(*prepared[n]));
      }
    }
    std::vector<PairResult> done(jobs.size());
    ParallelFor(jobs.size(), threads, [&](size_t n) {
      const size_t i = jobs[n].i, j = jobs[n].j;
      PairResult p = MatchPair(kfs[i], kfs[j], options);
      if (p.accepted && use_icp && static_cast<int64_t>(j - i) <= options.icp_max_gap) {
        RefinePair(clouds.at(kfs[i].node_id), clouds.at(kfs[j].node_id), options, &p);
      }
      done[n] = std::move(p);
    });
    size_t job = 0;
    for (size_t j = j0; j < j1; ++j) {
      posegraph::Node node;
      node.id = kfs[j].node_id;
      node.stamp = kfs[j].stamp;
      if (j == 0) {
        g.nodes.push_back(node);
        continue;
      }
      int best = -1;
      for (; job < jobs.size() && jobs[job].j == j; ++job) {
        PairResult& p = done[job];
        if (p.accepted) {
          posegraph::Edge e;
          e.from = p.from;
          e.to = p.to;
          e.kind = posegraph::EdgeKind::kVisual;
          e.measurement3 = to_base(p.from_from_to);
          e.information3 = strata::visual::InformationToBase(p.information, base_from_camera);
          g.edges.push_back(e);
          if (best < 0 || p.inliers > result.pairs[best].inliers ||
              (p.inliers == result.pairs[best].inliers && p.from > result.pairs[best].from)) {
            best = static_cast<int>(result.pairs.size());
          }
        }
        result.pairs.push_back(std::move(p));
      }
      const Eigen::Isometry3d prev_pose = g.nodes.back().pose3;
      if (best >= 0) {
        const PairResult& p = result.pairs[best];
        const int64_t from_index = g.IndexOf(p.from);
        node.pose3 = g.nodes[from_index].pose3 * to_base(p.from_from_to);
        last_motion = prev_pose.inverse() * node.pose3;
      } else {
        // Tracking lost: constant velocity from the previous keyframe, with low information.
        posegraph::Edge e;
        e.from = kfs[j - 1].node_id;
        e.to = kfs[j].node_id;
        e.kind = posegraph::EdgeKind::kOdometry;
        e.measurement3 = last_motion;
        e.information3.setZero();
        const double it = 1.0 / (options.lost_sigma_m * options.lost_sigma_m);
        // Rotation error in the g2o error is the quaternion vector part (≈ θ/2).
        const double ir = 4.0 / (options.lost_sigma_rad * options.lost_sigma_rad);
        e.information3.diagonal() << it, it, it, ir, ir, ir;
        g.edges.push_back(e);
        node.pose3 = prev_pose * last_motion;
        result.lost.push_back(node.id);
        PairResult note;
        note.from = e.from;
        note.to = e.to;
        note.reason = "tracking lost: no predecessor matched; constant-velocity edge (sigma " +
                      Format("%.2f m, %.2f rad)", options.lost_sigma_m, options.lost_sigma_rad);
        result.pairs.push_back(note);
      }
      g.nodes.push_back(node);
      progress.Update(j + 1);
    }
  }
  progress.Finish();
  return result;
}

Result MatchKeyframes(const features::FeatureFile& file, const Eigen::Isometry3d& base_from_camera,
                      const Options& options, const fs::path& extract_dir) {
  size_t i = 0;
  const KeyframeSource next = [&](features::Keyframe* k) {
    if (i >= file.keyframes.size()) return false;
    *k = file.keyframes[i++];
    return true;
  };
  return MatchKeyframeSource(file.keyframes.size(), next, base_from_camera, options, extract_dir);
}

Result Run(const Options& options) {
  CheckOptions(options);
  const fs::path manifest_path = options.features / "manifest.json";
  Manifest in;
  // Streamed: only the keyframes of a block and its window are in memory (MatchKeyframeSource);
  // the file's end and SHA-256 are checked by the last Next, before anything is written.
  features::FeatureStream stream = features::OpenExtractFolder(options.features, &in);
  const Eigen::Isometry3d base_from_camera = features::BaseFromCamera(in, manifest_path);
  Result result = MatchKeyframeSource(
      stream.keyframe_count(), [&](features::Keyframe* k) { return stream.Next(k); },
      base_from_camera, options, options.features);
  features::Keyframe none;
  if (stream.Next(&none)) {
    throw ErrorInFile(stream.name(), "more keyframes than the file declares");  // unreachable
  }
  // The map frame strata-extract chose (z up on the floor for RGB-D-only logs): the first
  // node's pose; every front-end pose moves with it (edges are relative, unchanged). Extract
  // folders written before the field existed keep the first base frame.
  Eigen::Isometry3d map_from_first = Eigen::Isometry3d::Identity();
  std::string map_frame = "base frame of the first keyframe";
  if (in.extra.contains("map_from_first_base")) {
    Manifest view;  // BaseFromCamera's checks, applied to this field
    view.extra["base_from_camera"] = in.extra["map_from_first_base"];
    map_from_first = features::BaseFromCamera(view, manifest_path);
    if (in.extra.contains("map_frame") && in.extra["map_frame"].is_string()) {
      map_frame = in.extra["map_frame"].get<std::string>();
    }
  }
  for (posegraph::Node& n : result.graph.nodes) n.pose3 = map_from_first * n.pose3;
  EnsureWritableDirectory(options.out);
  Json pairs = Json::array();
  int accepted = 0;
  for (const PairResult& p : result.pairs) {
    accepted += p.accepted;
    pairs.push_back({{"from", p.from},
                     {"to", p.to},
                     {"accepted", p.accepted},
                     {"matches", p.matches},
                     {"inliers", p.inliers},
                     {"rmse_m", p.rmse_m},
                     {"icp_refined", p.icp_refined},
                     {"icp_rmse_m", p.icp_rmse_m},
                     {"icp_overlap", p.icp_overlap},
                     {"reason", p.reason}});
  }
  WriteJsonFile(options.out / "pairs.json", Json{{"format", kPairsFormat},
                                                 {"version", kPairsVersion},
                                                 {"lost", result.lost},
                                                 {"pairs", pairs}});
  Manifest m;
  m.tool = "strata-match";
  m.tool_version = kVersion;
  m.AddInput(options.out, manifest_path, "features");
  m.options = {{"sensor", "visual"},
               {"window", options.window},
               {"max_distance", options.descriptor.max_distance},
               {"ratio", options.descriptor.ratio},
               {"cross_check", options.descriptor.cross_check},
               {"inlier_threshold_m", options.inlier_threshold_m},
               {"ransac_iterations", options.ransac_iterations},
               {"min_inliers", options.min_inliers},
               {"min_inlier_ratio", options.min_inlier_ratio},
               {"max_translation_m", options.max_translation_m},
               {"max_rotation_rad", options.max_rotation_rad},
               {"sigma_floor_m", options.sigma_floor_m},
               {"information_scale", options.information_scale},
               {"lost_sigma_m", options.lost_sigma_m},
               {"lost_sigma_rad", options.lost_sigma_rad},
               {"icp", options.icp},
               {"icp_voxel_m", options.icp_options.voxel_m},
               {"icp_max_correspondence_m", options.icp_options.max_correspondence_m},
               {"icp_max_iterations", options.icp_options.max_iterations},
               {"icp_epsilon_m", options.icp_options.epsilon_translation_m},
               {"icp_epsilon_rotation", options.icp_options.epsilon_rotation},
               {"icp_min_cost_decrease", options.icp_options.min_cost_decrease},
               {"icp_min_overlap", options.icp_options.min_overlap},
               {"icp_max_gap", options.icp_max_gap},
               {"icp_information_scale", options.icp_information_scale},
               {"icp_max_change_m", options.icp_max_change_m},
               {"icp_max_change_rad", options.icp_max_change_rad},
               {"seed", options.seed}};
  m.units = {{"length", "m"}, {"angle", "rad"}, {"time", "s"}};
  m.frames = {{"nodes", "map_from_base"}, {"edges", "from_from_to (base frames)"}};
  m.AddFile(options.out, "pairs", "pairs.json");
  m.extra = {{"sensor", "visual"},
             {"map_frame", map_frame},
             {"pairs_tried", result.pairs.size()},
             {"pairs_accepted", accepted},
             {"tracking_lost", result.lost.size()}};
  posegraph::WriteGraphFolder(options.out, result.graph, m);
  return result;
}

}  // namespace strata::match::visual
