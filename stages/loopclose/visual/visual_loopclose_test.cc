#include "stages/loopclose/visual/visual_loopclose.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "stages/extract/extract.h"
#include "tests/support/rgbd_testing.h"
#include "tests/support/testing.h"

namespace strata::loopclose::visual {
namespace {
namespace fs = std::filesystem;

posegraph::Graph Chain(const features::FeatureFile& f) { return ChainGraph(f); }

// The ORB descriptors of cabinet keyframe i (strata-extract's defaults).
std::vector<strata::visual::Descriptor> CabinetDescriptors(const fs::path& data, int i) {
  const features::Intrinsics tum{640, 480, 535.4, 539.2, 320.1, 247.6};
  char name[64];
  std::snprintf(name, sizeof name, "%04d", i);
  const cv::Mat color =
      cv::imread((data / "rgb" / (std::string(name) + "_rgb_raw.jpg")).string(), cv::IMREAD_COLOR);
  const cv::Mat depth = cv::imread(
      (data / "depth" / (std::string(name) + "_depth_raw.png")).string(), cv::IMREAD_UNCHANGED);
  if (color.empty()) throw Error(std::string("cabinet keyframe ") + name + " missing");
  return extract::ExtractFrame(color, depth, tum, 5000.0, extract::Options()).keyframe.descriptors;
}

// The transition of RTAB-Map's default model: every column sums to 1; from a hypothesis well
// inside, p(no loop | j) = PredictionLC[0] = 0.1 and j keeps 0.36 of the 1.44 its two-sided
// neighbourhood adds up to, scaled to 0.9; a hypothesis at the end keeps the missing side's share.
TEST(VisualLoopClose, PredictionIsRtabmapsNormalisedModel) {
  const Options o;
  const int n = 40;
  for (int j = -1; j < n; ++j) {
    std::vector<double> one_hot(n + 1, 0.0);
    one_hot[1 + j] = 1.0;
    const auto prior = PredictLoopPrior(one_hot, n, o);
    double sum = 0;
    for (double v : prior) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-6) << j;
  }
  std::vector<double> at(n + 1, 0.0);
  at[1 + 20] = 1.0;
  auto prior = PredictLoopPrior(at, n, o);
  EXPECT_NEAR(prior[0], 0.1, 1e-12);
  EXPECT_NEAR(prior[1 + 20], 0.36 * 0.9 / 1.44, 1e-3);
  EXPECT_NEAR(prior[1 + 21], 0.30 * 0.9 / 1.44, 1e-3);
  EXPECT_NEAR(prior[1 + 19], prior[1 + 21], 1e-12);
  // The newest hypothesis: one side only adds up to 0.9, nothing to scale.
  at.assign(n + 1, 0.0);
  at[n] = 1.0;
  prior = PredictLoopPrior(at, n, o);
  EXPECT_NEAR(prior[n], 0.36, 1e-3);
  EXPECT_NEAR(prior[n - 1], 0.30, 1e-3);
  // "No loop" stays with the virtual-place prior and spreads the rest evenly.
  at.assign(n + 1, 0.0);
  at[0] = 1.0;
  prior = PredictLoopPrior(at, n, o);
  EXPECT_NEAR(prior[0], 0.9, 1e-12);
  EXPECT_NEAR(prior[5], 0.1 / n, 1e-12);
  // A previous posterior shorter than the hypotheses (keyframes added since): they start at 0.
  prior = PredictLoopPrior({1.0}, 3, o);
  EXPECT_NEAR(prior[0], 0.9, 1e-12);
  EXPECT_NEAR(prior[3], 0.1 / 3, 1e-12);
}

// slambook2's loop set: 10 real fr2_desk views; 10 revisits 1. Only view 1 has depth (it is
// pair/1.png, whose depth is pair/1_depth.png), so the check of 10 -> 1 is 3D-2D.
// The ten views through strata-extract into dir/extract.
features::FeatureFile ExtractFr2Loop(const fs::path& data, const fs::path& dir) {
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
  return features::ReadExtractFolder(dir / "extract");
}

TEST(VisualLoopClose, Fr2DeskLoopTenRevisitsOne) {
  STRATA_DATA_OR_SKIP(data, "tum_fr2_desk_slambook2");
  const fs::path dir = testing::ScratchDir();
  const features::FeatureFile f = ExtractFr2Loop(data, dir);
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
  // RTAB-Map's defaults (VirtualPlacePriorThr 0.9, PredictionLC, LoopThr H 0.11, TF-IDF
  // likelihood, I 20): 10 -> 1 reaches a loop probability of 0.1106, just over H (with 7
  // hypotheses a loop seen in a single view peaks near H), and is the only pair accepted. DBoW2's
  // L1 score in place of the TF-IDF likelihood gives 0.1116 and the same single loop.
  {
    Options l1 = o;
    l1.likelihood = "l1";
    const Result d = DetectLoops(f, chain, Eigen::Isometry3d::Identity(), l1);
    print(d);
    ASSERT_EQ(d.accepted, 1);
    EXPECT_TRUE(d.candidates.back().accepted);
    EXPECT_EQ(d.candidates.back().match, 0);
  }
  const Result r = visual::Run(o);
  print(r);
  EXPECT_EQ(r.accepted, 1);
  ASSERT_EQ(r.candidates.size(), 7u);
  EXPECT_EQ(r.candidates.back().query, 9);
  EXPECT_GE(r.candidates.back().loop_probability, o.threshold_h);
  // No other keyframe comes near H once the first ones are past (3 and 4 have 1 and 2
  // hypotheses, whose probability comes from the prior and is refused as no evidence).
  for (const auto& c : r.candidates) {
    if (c.query > 4 && c.query != 9) {
      EXPECT_LT(c.loop_probability, 0.07);
    }
  }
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
  // Two threads (vocabulary search and geometric checks): the same bytes in every file.
  Options two = o;
  two.threads = 2;
  two.out = dir / "loops2";
  visual::Run(two);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "loops")) {
    const fs::path name = entry.path().filename();
    EXPECT_EQ(ReadFileBytes(entry.path(), 1 << 26), ReadFileBytes(dir / "loops2" / name, 1 << 26))
        << name;
    ++files;
  }
  EXPECT_GE(files, 3);
}

// --joined-window (the full pipeline: keyframes within strata-merge's pair window): a candidate
// that close to its query is not verified, and nothing else changes (the filter keeps it as a
// hypothesis). The loop 10 -> 1 is 9 keyframes apart: verified with a window of 8, not with 9.
TEST(VisualLoopClose, JoinedWindowSkipsOnlyTheCheckOfCloseCandidates) {
  STRATA_DATA_OR_SKIP(data, "tum_fr2_desk_slambook2");
  const fs::path dir = testing::ScratchDir();
  const features::FeatureFile f = ExtractFr2Loop(data, dir);
  ASSERT_EQ(f.keyframes.size(), 10u);
  Options o;
  o.progress = false;
  const Result all = DetectLoops(f, KeyframeNodes(f), Eigen::Isometry3d::Identity(), o);
  ASSERT_EQ(all.accepted, 1);
  for (int window : {8, 9}) {
    Options w = o;
    w.joined_window = window;
    const Result r = DetectLoops(f, KeyframeNodes(f), Eigen::Isometry3d::Identity(), w);
    ASSERT_EQ(r.candidates.size(), all.candidates.size());
    for (size_t i = 0; i < r.candidates.size(); ++i) {
      const Candidate& c = r.candidates[i];
      const Candidate& a = all.candidates[i];
      EXPECT_EQ(c.match, a.match);
      EXPECT_EQ(c.loop_probability, a.loop_probability);
      const bool close = a.match >= 0 && a.query - a.match <= window;
      EXPECT_EQ(c.verified, a.verified && !close) << i;
      EXPECT_EQ(c.accepted, a.accepted && !close) << i;
      if (close && a.verified) {
        EXPECT_NE(c.reason.find("joined by the pair window"), std::string::npos) << c.reason;
      }
    }
    EXPECT_EQ(r.accepted, window == 8 ? 1 : 0);
  }
}

// The stage's vocabulary takes the exact scan below 2^16 words, so these ten views (16 391
// words) give exactly the scan's result: the loop 10 -> 1 over H. With the tree from the first
// word the search is approximate: a few descriptors miss their nearest word and become words of
// their own (16 404), and this thin loop (0.1106 against H = 0.11) falls to 0.1089, still the
// best hypothesis but under H. That is why the stage keeps the scan where it is the cheaper.
TEST(VisualLoopClose, Fr2DeskLoopExactBelowTheTreeThreshold) {
  STRATA_DATA_OR_SKIP(data, "tum_fr2_desk_slambook2");
  const fs::path dir = testing::ScratchDir();
  const features::FeatureFile f = ExtractFr2Loop(data, dir);
  ASSERT_EQ(f.keyframes.size(), 10u);
  Options stage;
  stage.progress = false;
  ASSERT_EQ(stage.vocabulary.tree_min_words, 65536);
  Options exact = stage;
  exact.vocabulary.tree_min_words = INT64_MAX;
  Options tree = stage;
  tree.vocabulary.tree_min_words = 0;
  const Result d = DetectLoops(f, Chain(f), Eigen::Isometry3d::Identity(), stage);
  const Result e = DetectLoops(f, Chain(f), Eigen::Isometry3d::Identity(), exact);
  const Result t = DetectLoops(f, Chain(f), Eigen::Isometry3d::Identity(), tree);
  std::printf("scan %zu words, loop probability %.4f; tree %zu words, %.4f\n", e.words,
              e.candidates.back().loop_probability, t.words, t.candidates.back().loop_probability);
  ASSERT_EQ(d.candidates.size(), e.candidates.size());
  for (size_t i = 0; i < d.candidates.size(); ++i) {
    EXPECT_EQ(d.candidates[i].match, e.candidates[i].match) << i;
    EXPECT_EQ(d.candidates[i].loop_probability, e.candidates[i].loop_probability) << i;
    EXPECT_EQ(d.candidates[i].accepted, e.candidates[i].accepted) << i;
  }
  EXPECT_EQ(d.words, e.words);
  EXPECT_EQ(d.accepted, 1);
  EXPECT_TRUE(d.candidates.back().accepted);
  // The tree's words: within 0.2 % of the scan's, and 10 -> 1 still the best hypothesis.
  EXPECT_GE(t.words, e.words);
  EXPECT_LE(t.words, e.words + e.words / 500);
  EXPECT_EQ(t.candidates.back().match, 0);
  EXPECT_NEAR(t.candidates.back().loop_probability, e.candidates.back().loop_probability, 0.003);
}

// The vocabulary's blocked, threaded scan against the plain scan on real ORB descriptors: the 29
// cabinet keyframes (2000 keypoints each, textureless and heavy JPEG: many near words), quantised
// one after the other as the loop closer does, give the same words at 1 and 2 threads.
TEST(VisualLoopClose, VocabularyScanEqualsPlainScanOnRealDescriptors) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  strata::visual::Vocabulary linear, one, two;
  size_t descriptors = 0, joined = 0;
  for (int i = 0; i < 29; ++i) {
    const std::string name = std::to_string(i);
    const auto d = CabinetDescriptors(data, i);
    const size_t before = linear.word_count();
    const std::vector<int> want = linear.QuantizeLinear(d, true);
    ASSERT_EQ(one.Quantize(d, true, 1), want) << name;
    ASSERT_EQ(two.Quantize(d, true, 2), want) << name;
    for (int w : want) joined += static_cast<size_t>(w) < before;
    descriptors += d.size();
    linear.AddImage(i, want);
  }
  EXPECT_EQ(two.word_count(), linear.word_count());
  EXPECT_GT(descriptors, 29u * 1000);
  // Revisits of the same cabinet: a good share of the descriptors joins earlier words.
  EXPECT_GT(joined, descriptors / 10) << linear.word_count() << " words";
}

// The vocabulary tree on real ORB descriptors (the 29 cabinet keyframes, 58 000 descriptors,
// quantised one after the other): from the first word, the same words at 1 and 2 threads; a few
// more words than the exact scan makes (descriptors that missed their nearest word), about as
// many descriptors joining earlier words; and on the scan's own words, the tree's nearest word
// is the exact one for most descriptors of the last keyframe that have a word within 40 bits.
TEST(VisualLoopClose, VocabularyTreeOnRealDescriptors) {
  STRATA_DATA_OR_SKIP(data, "tum_fr3_cabinet_kf");
  strata::visual::VocabularyOptions from_start;
  from_start.tree_min_words = 0;
  strata::visual::Vocabulary scan, one(from_start), two(from_start);
  size_t joined_scan = 0, joined_tree = 0;
  std::vector<strata::visual::Descriptor> last;
  for (int i = 0; i < 29; ++i) {
    const std::string name = std::to_string(i);
    const auto d = CabinetDescriptors(data, i);
    if (i == 28) {
      last = d;
      break;
    }
    const size_t before_scan = scan.word_count(), before_tree = one.word_count();
    for (int w : scan.Quantize(d, true, 2)) joined_scan += static_cast<size_t>(w) < before_scan;
    const std::vector<int> w1 = one.Quantize(d, true, 1);
    ASSERT_EQ(two.Quantize(d, true, 2), w1) << name;
    for (int w : w1) joined_tree += static_cast<size_t>(w) < before_tree;
  }
  ASSERT_TRUE(one.uses_tree());
  // The tree over the scan's words against the scan, for the last keyframe's descriptors.
  std::vector<strata::visual::Descriptor> centres;
  for (size_t w = 0; w < scan.word_count(); ++w)
    centres.push_back(scan.centre(static_cast<int>(w)));
  strata::visual::WordTree tree;
  tree.Build(centres);
  strata::visual::WordScan exact;
  for (const auto& c : centres) exact.Add(c);
  std::vector<strata::visual::NearestTwo> a(last.size()), b(last.size());
  tree.Search(last.data(), last.size(), scan.search_radius(), a.data());
  exact.Search(last.data(), last.size(), scan.search_radius(), b.data());
  size_t near = 0, same = 0;
  for (size_t i = 0; i < last.size(); ++i) {
    if (b[i].best < 0 || b[i].best_distance > 40) continue;
    ++near;
    same += a[i].best == b[i].best;
  }
  std::printf(
      "words: scan %zu, tree %zu; joined earlier words: scan %zu, tree %zu; "
      "exact nearest found for %zu of %zu\n",
      scan.word_count(), one.word_count(), joined_scan, joined_tree, same, near);
  EXPECT_EQ(two.word_count(), one.word_count());
  // Measured: 19 101 and 19 116 words, 4 135 and 4 106 joined, 621 of 649 (95.7 %).
  EXPECT_GE(one.word_count(), scan.word_count());
  EXPECT_LE(one.word_count(), scan.word_count() + scan.word_count() / 200);
  EXPECT_GE(joined_tree, joined_scan * 98 / 100);
  EXPECT_GT(near, 500u);
  EXPECT_GE(same, near * 93 / 100);
}

}  // namespace
}  // namespace strata::loopclose::visual
