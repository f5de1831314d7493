// Issue 24, acceptance 2: false loops of both sensors injected into the fused graph of the full
// pipeline. The 30-s simulated ward goes through full.mk up to its two loop closers; then 10, 50
// and 100 false visual loops (added to the visual loop closer's graph, between keyframes) and as
// many false laser loops (added to the laser loop closer's graph) go through strata-merge and
// strata-optimize --robust dcs as full.mk runs them. Each false loop is the true relative pose
// of its two nodes moved by 0.3 to 3 m and turned by up to 0.5 rad, with the information of a
// real edge of its sensor. The trajectory must stay within 1 % of the clean run's ATE, and
// loops.json must list every injected loop as rejected or down-weighted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/posegraph/posegraph.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "tests/support/testing.h"
#include "types/pose2.h"

namespace strata::fullpipe {
namespace {
namespace fs = std::filesystem;
using testing::ShellQuoted;

// The planar pose of the truth nearest in stamp.
Pose2 TruthAt(const trajectory::Trajectory& truth, double stamp) {
  auto it = std::lower_bound(truth.begin(), truth.end(), stamp,
                             [](const auto& p, double s) { return p.stamp < s; });
  if (it == truth.end() || (it != truth.begin() && stamp - (it - 1)->stamp < it->stamp - stamp)) {
    --it;
  }
  const Eigen::Matrix3d r = it->pose.rotation();
  return {it->pose.translation().x(), it->pose.translation().y(), std::atan2(r(1, 0), r(0, 0))};
}

Eigen::Isometry3d Lift(const Pose2& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.x, p.y, 0.0);
  return t;
}

// A loop closer's folder with `extra` loop edges added (its loops.json copied, so the real loops
// keep their audit and the injected ones appear in no loop closer's audit).
void WriteWithLoops(const fs::path& from, const fs::path& to,
                    const std::vector<posegraph::Edge>& extra) {
  posegraph::Graph g = posegraph::ReadGraphFolder(from);
  g.edges.insert(g.edges.end(), extra.begin(), extra.end());
  Manifest m = ReadManifest(from / "manifest.json", posegraph::kFormat, {posegraph::kVersion});
  fs::create_directories(to);
  fs::copy_file(from / "loops.json", to / "loops.json", fs::copy_options::overwrite_existing);
  posegraph::WriteGraphFolder(to, g, m);
}

double Ate(const fs::path& optimize, const trajectory::Trajectory& truth) {
  return eval::ComputeAte(trajectory::ReadTum(optimize / "trajectory.tum"), truth, {})
      .translation_m.rmse;
}

void RunTool(const std::string& tool, const std::string& args) {
  const auto r = testing::RunCommand(ShellQuoted(testing::ToolPath(tool)) + " " + args + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
}

// merge + optimize as full.mk runs them (default options).
void MergeAndOptimize(const fs::path& w, const fs::path& laser, const fs::path& visual,
                      const fs::path& out) {
  RunTool("merge", ShellQuoted(laser) + " " + ShellQuoted(w / "extract") + " " +
                       ShellQuoted(w / "log") + " --visual-loops " + ShellQuoted(visual) +
                       " --out " + ShellQuoted(out / "merge"));
  RunTool("optimize",
          ShellQuoted(out / "merge") + " --robust dcs --out " + ShellQuoted(out / "optimize"));
}

TEST(FusionFalseLoops, InjectedLoopsOfBothSensorsAreSetAside) {
  const fs::path out = testing::ScratchDir() / "ward";
  const fs::path w = out / "work";
  const std::string make = "cd " + ShellQuoted(testing::SourceDir()) +
                           " && env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory "
                           "-f pipelines/run.mk PIPELINE=full DATA= WORLD=examples/ward.json "
                           "SEED=2 BIN=" +
                           ShellQuoted(testing::ToolPath("sim").parent_path()) +
                           " OUT=" + ShellQuoted(out) + " SIM_OPTS='--max-duration 30' ";
  for (const std::string goal :
       {std::string("log"), (w / "loopclose/manifest.json").string() + " " +
                                (w / "vloopclose/manifest.json").string()}) {
    const auto r = testing::RunCommand(make + goal + " 2>&1 | grep -v Processed");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const trajectory::Trajectory truth = trajectory::ReadTum(w / "log/groundtruth.tum");
  MergeAndOptimize(w, w / "loopclose", w / "vloopclose", out / "clean");
  if (HasFatalFailure()) return;
  const double clean = Ate(out / "clean/optimize", truth);
  std::printf("clean: ATE %.5f m\n", clean);

  {
    // Wrong visual pairs (as a RANSAC fit aliased by a repeating texture at a doorway gives: every
    // pair from one keyframe off by the same 0.2-0.4 m, so they agree with each other): merge
    // writes the pairs as switchable edges, and optimize sets these aside.
    SCOPED_TRACE("wrong visual pairs");
    posegraph::Graph fused = posegraph::ReadGraphFolder(out / "clean/merge");
    std::map<int64_t, std::vector<size_t>> pairs_from;
    for (size_t k = 0; k < fused.edges.size(); ++k) {
      const posegraph::Edge& e = fused.edges[k];
      if (e.kind != posegraph::EdgeKind::kVisual) continue;
      EXPECT_TRUE(e.switchable) << e.from << " -> " << e.to;
      pairs_from[e.from].push_back(k);
    }
    ASSERT_GT(pairs_from.size(), 40u);
    std::mt19937_64 random(22);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    int wrong = 0;
    for (size_t n = 1; n <= 4; ++n) {
      auto it = pairs_from.begin();
      std::advance(it, n * pairs_from.size() / 5);
      const double length = 0.2 + 0.2 * unit(random), direction = 2 * M_PI * unit(random);
      const Pose2 off{length * std::cos(direction), length * std::sin(direction), 0.05};
      for (size_t k : it->second) {
        fused.edges[k].measurement2 = off * fused.edges[k].measurement2;
        ++wrong;
      }
    }
    Manifest m =
        ReadManifest(out / "clean/merge/manifest.json", posegraph::kFormat, {posegraph::kVersion});
    const fs::path run = out / "wrong_pairs";
    fs::create_directories(run / "merge");
    posegraph::WriteGraphFolder(run / "merge", fused, m);
    RunTool("optimize",
            ShellQuoted(run / "merge") + " --robust dcs --out " + ShellQuoted(run / "optimize"));
    if (HasFatalFailure()) return;
    const double ate = Ate(run / "optimize", truth);
    std::printf("%d wrong visual pairs (from 4 keyframes): ATE %.5f m (clean %.5f m, %+.2f %%)\n",
                wrong, ate, clean, 100 * (ate / clean - 1));
    // Setting the wrong pairs aside may also leave out a good one: no worse than the clean run.
    EXPECT_LE(ate, 1.01 * clean);
  }

  const posegraph::Graph laser = posegraph::ReadGraphFolder(w / "loopclose");
  const posegraph::Graph visual = posegraph::ReadGraphFolder(w / "vloopclose");
  std::vector<Eigen::Matrix3d> laser_information;
  for (const posegraph::Edge& e : laser.edges) {
    if (e.kind == posegraph::EdgeKind::kScan) laser_information.push_back(e.information2);
  }
  std::vector<posegraph::Matrix6d> visual_information;
  for (const posegraph::Edge& e : visual.edges) {
    if (e.kind == posegraph::EdgeKind::kLoop) visual_information.push_back(e.information3);
  }
  ASSERT_FALSE(laser_information.empty());
  ASSERT_FALSE(visual_information.empty());
  std::mt19937_64 random(24);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // The true a_from_b moved by 0.3 to 3 m in any direction and turned by 0.05 to 0.5 rad.
  auto falsify = [&](const Pose2& truth_a_from_b) {
    const double length = 0.3 + 2.7 * unit(random), direction = 2 * M_PI * unit(random);
    const double turn = (unit(random) < 0.5 ? -1 : 1) * (0.05 + 0.45 * unit(random));
    return truth_a_from_b * Pose2{length * std::cos(direction), length * std::sin(direction), turn};
  };
  auto pick = [&](size_t n, size_t min_apart) {
    size_t a = 0, b = 0;
    while (b < a + min_apart) {
      a = static_cast<size_t>(unit(random) * n);
      b = static_cast<size_t>(unit(random) * n);
      if (a > b) std::swap(a, b);
    }
    return std::make_pair(a, b);
  };

  for (const int count : {10, 50, 100}) {
    SCOPED_TRACE(std::to_string(count) + " false loops of each sensor");
    std::set<std::tuple<std::string, int64_t, int64_t>> injected;
    // `count` false loops between nodes of `graph` at least 10 apart (beyond the pair window),
    // each given its measurement and information by set(edge, falsified a_from_b, index).
    auto inject = [&](const posegraph::Graph& graph, const std::string& sensor, auto set) {
      std::vector<posegraph::Edge> loops;
      while (static_cast<int>(loops.size()) < count) {
        const auto [i, j] = pick(graph.nodes.size(), 10);
        const posegraph::Node &a = graph.nodes[i], &b = graph.nodes[j];
        if (!injected.insert({sensor, a.id, b.id}).second) continue;
        posegraph::Edge e;
        e.from = a.id;
        e.to = b.id;
        e.kind = posegraph::EdgeKind::kLoop;
        e.switchable = true;
        set(e, falsify(Between(TruthAt(truth, *a.stamp), TruthAt(truth, *b.stamp))), loops.size());
        loops.push_back(e);
      }
      return loops;
    };
    const auto laser_loops = inject(laser, "laser", [&](posegraph::Edge& e, Pose2 z, size_t k) {
      e.measurement2 = z;
      e.information2 = laser_information[k % laser_information.size()];
    });
    const auto visual_loops = inject(visual, "visual", [&](posegraph::Edge& e, Pose2 z, size_t k) {
      e.measurement3 = Lift(z);
      e.information3 = visual_information[k % visual_information.size()];
    });
    const fs::path run = out / ("false" + std::to_string(count));
    WriteWithLoops(w / "loopclose", run / "loopclose", laser_loops);
    WriteWithLoops(w / "vloopclose", run / "vloopclose", visual_loops);
    MergeAndOptimize(w, run / "loopclose", run / "vloopclose", run);
    if (HasFatalFailure()) return;
    const double ate = Ate(run / "optimize", truth);

    // loops.json: every injected loop listed as found in no loop closer's audit, and set aside.
    const Json audit = ReadJsonFile(run / "merge/loops.json");
    std::map<std::string, int> outcomes;
    int listed = 0;
    for (const Json& c : audit.at("candidates")) {
      if (!c.contains("source")) continue;
      const auto key = std::make_tuple(c.at("sensor").get<std::string>(),
                                       c.at("from").get<int64_t>(), c.at("to").get<int64_t>());
      if (!injected.count(key)) continue;
      ++listed;
      const std::string outcome = c.at("fusion").at("outcome");
      ++outcomes[std::get<0>(key) + " " + outcome];
      EXPECT_TRUE(outcome == "rejected" || outcome == "down-weighted")
          << std::get<0>(key) << " " << std::get<1>(key) << " -> " << std::get<2>(key) << ": "
          << c.dump();
      EXPECT_FALSE(c.at("accepted").get<bool>());
    }
    EXPECT_EQ(listed, 2 * count);
    std::string summary;
    for (const auto& [what, n] : outcomes) summary += " " + what + " " + std::to_string(n) + ";";
    std::printf("%d false loops of each sensor: ATE %.5f m (clean %.5f m, %+.2f %%);%s\n", count,
                ate, clean, 100 * (ate / clean - 1), summary.c_str());
    EXPECT_LE(std::abs(ate - clean), 0.01 * clean);

    // graph.g2o holds what the robust solve kept: none of the loops it set aside, so a plain
    // re-solve of the file (as a g2o or evo user would) lands on the stage's poses.
    const Json manifest = ReadJsonFile(run / "optimize/manifest.json");
    const Json report = ReadJsonFile(run / "optimize/solve.json");
    const posegraph::Graph exported = posegraph::ReadG2oFile(run / "optimize/graph.g2o");
    EXPECT_EQ(exported.edges.size(),
              report.at("edges").get<size_t>() - report.at("outliers").get<size_t>());
    EXPECT_EQ(manifest.at("g2o_edges").get<size_t>(), exported.edges.size());
    RunTool("optimize", ShellQuoted(run / "optimize/graph.g2o") + " --init none --out " +
                            ShellQuoted(run / "resolved"));
    const posegraph::Graph resolved = posegraph::ReadG2oFile(run / "resolved/graph.g2o");
    ASSERT_EQ(resolved.nodes.size(), exported.nodes.size());
    double worst = 0;
    for (size_t k = 0; k < resolved.nodes.size(); ++k) {
      const Pose2 d = Between(exported.nodes[k].pose2, resolved.nodes[k].pose2);
      worst = std::max(worst, std::hypot(d.x, d.y));
    }
    EXPECT_LT(worst, 1e-3) << "a plain re-solve of graph.g2o moved a node by " << worst << " m";
  }
}

}  // namespace
}  // namespace strata::fullpipe
