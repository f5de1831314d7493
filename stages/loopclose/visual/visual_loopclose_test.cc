#include "stages/loopclose/visual/visual_loopclose.h"

#include <gtest/gtest.h>

#include "common/manifest.h"
#include "stages/extract/extract.h"
#include "stages/extract/rgbd_testing.h"
#include "tests/support/testing.h"

namespace strata::loopclose::visual {
namespace {
namespace fs = std::filesystem;

posegraph::Graph Chain(const features::FeatureFile& f) {
  posegraph::Graph g;
  g.dimension = posegraph::Dimension::kSE3;
  for (const auto& k : f.keyframes) {
    posegraph::Node n;
    n.id = k.node_id;
    n.stamp = k.stamp;
    g.nodes.push_back(n);
    if (g.nodes.size() > 1) {
      posegraph::Edge e;
      e.from = g.nodes[g.nodes.size() - 2].id;
      e.to = n.id;
      e.kind = posegraph::EdgeKind::kVisual;
      g.edges.push_back(e);
    }
  }
  return g;
}

// slambook2's loop set: 10 real fr2_desk views; 10 revisits 1. Only view 1 has depth (it is
// pair/1.png, whose depth is pair/1_depth.png), so the check of 10 -> 1 is 3D-2D.
TEST(VisualLoopClose, Fr2DeskLoopTenRevisitsOne) {
  STRATA_DATA_OR_SKIP(data, "tum_fr2_desk_slambook2");
  const fs::path dir = testing::ScratchDir();
  std::vector<rgbd_testing::ImageFrame> frames;
  for (int i = 1; i <= 10; ++i) {
    rgbd_testing::ImageFrame f;
    f.color = data / "loop" / (std::to_string(i) + ".png");
    if (i == 1) f.depth = data / "pair/1_depth.png";
    frames.push_back(f);
  }
  rgbd_testing::MakeImageLog(frames, data / "intrinsics.txt", dir / "log");
  extract::Options eo;
  eo.log = dir / "log";
  eo.out = dir / "extract";
  eo.progress = false;
  extract::Run(eo);
  const features::FeatureFile f = features::ReadExtractFolder(dir / "extract");
  ASSERT_EQ(f.keyframes.size(), 10u);
  posegraph::Graph chain = Chain(f);
  Manifest m;
  m.tool = "test";
  posegraph::WriteGraphFolder(dir / "graph", chain, m);
  Options o;
  o.graph = dir / "graph";
  o.features = dir / "extract";
  o.out = dir / "loops";
  o.progress = false;
  auto print = [](const Result& r) {
    for (const auto& c : r.candidates) {
      std::printf("query %lld best %lld score %.3f posterior %.3f loop %.4f: %s\n",
                  static_cast<long long>(c.query), static_cast<long long>(c.match), c.score,
                  c.posterior, c.loop_probability, c.reason.c_str());
    }
  };
  // RTAB-Map's defaults (p_stay 0.9, H 0.11, I 20): with 7 hypotheses a loop seen in a single
  // view peaks near H (one view's likelihood ratio is at most about N - sqrt(N)): measured 0.109
  // for 10 -> 1, the highest of the run, and no pair is accepted.
  {
    const Result d = DetectLoops(f, chain, Eigen::Isometry3d::Identity(), o);
    print(d);
    EXPECT_EQ(d.accepted, 0);
    ASSERT_EQ(d.candidates.size(), 7u);
    const Candidate& last = d.candidates.back();
    EXPECT_EQ(last.query, 9);
    EXPECT_EQ(last.match, 0);
    EXPECT_GT(last.loop_probability, 0.10);
    for (const auto& c : d.candidates) {
      if (c.query != 9 && c.query > 4) EXPECT_LT(c.loop_probability, last.loop_probability);
    }
  }
  // A transition that leaves "no loop" a little more easily (p_stay 0.85) detects it.
  o.p_stay = 0.85;
  const Result r = visual::Run(o);
  print(r);
  EXPECT_EQ(r.accepted, 1);
  int accepted_9_0 = 0;
  for (const auto& c : r.candidates) {
    if (c.accepted) {
      EXPECT_EQ(c.query, 9);
      EXPECT_EQ(c.match, 0);
      accepted_9_0 += c.query == 9 && c.match == 0;
      EXPECT_GE(c.inliers, 20);
    }
  }
  EXPECT_EQ(accepted_9_0, 1);
  const posegraph::Graph out = posegraph::ReadGraphFolder(dir / "loops");
  ASSERT_EQ(out.edges.size(), chain.edges.size() + 1);
  EXPECT_EQ(out.edges.back().kind, posegraph::EdgeKind::kLoop);
  EXPECT_TRUE(out.edges.back().switchable);
  const Json audit = ReadJsonFile(dir / "loops/loops.json");
  EXPECT_EQ(audit["format"], "strata.loop_audit");
  EXPECT_EQ(audit["version"], 1);
  EXPECT_EQ(audit["candidates"].size(), r.candidates.size());
}

}  // namespace
}  // namespace strata::loopclose::visual
