#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/error.h"
#include "core/visual/matching.h"
#include "core/visual/plane.h"
#include "core/visual/rigid.h"
#include "core/visual/vocabulary.h"
#include "core/visual/word_scan.h"
#include "tests/support/test_poses.h"

namespace strata::visual {
namespace {

using test::MakePose;

double Uniform(SplitMix64& rng) { return static_cast<double>(rng.Next() >> 11) * 0x1.0p-53; }

TEST(FitRigid, RecoversExactTransform) {
  const Eigen::Isometry3d truth = MakePose(0.3, -0.2, 1.1, 0.5, -1.0, 2.0);
  SplitMix64 rng(7);
  std::vector<Eigen::Vector3d> b, a;
  for (int i = 0; i < 20; ++i) {
    b.emplace_back(Uniform(rng) * 4 - 2, Uniform(rng) * 4 - 2, Uniform(rng) * 4 + 0.5);
    a.push_back(truth * b.back());
  }
  const auto fit = FitRigid(b, a);
  ASSERT_TRUE(fit);
  EXPECT_LT((fit->matrix() - truth.matrix()).norm(), 1e-9);
}

TEST(FitRigid, RefusesDegenerateInput) {
  std::vector<Eigen::Vector3d> b = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_FALSE(FitRigid(b, b));  // collinear
  EXPECT_FALSE(FitRigid({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}}));
}

TEST(FitRigid, NeverReturnsAReflection) {
  // Planar points mirrored: the best rotation must still have determinant +1.
  std::vector<Eigen::Vector3d> b = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  std::vector<Eigen::Vector3d> a = {{0, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {-1, 1, 0}};
  const auto fit = FitRigid(b, a);
  ASSERT_TRUE(fit);
  EXPECT_NEAR(fit->linear().determinant(), 1.0, 1e-12);
}

TEST(RansacRigid, FindsTransformAmongOutliers) {
  const Eigen::Isometry3d truth = MakePose(0.05, 0.1, -0.2, 0.1, 0.02, -0.05);
  SplitMix64 rng(3);
  std::vector<Eigen::Vector3d> b, a;
  for (int i = 0; i < 200; ++i) {
    b.emplace_back(Uniform(rng) * 4 - 2, Uniform(rng) * 3 - 1.5, Uniform(rng) * 3 + 0.5);
    if (i % 5 < 2) {  // 40 % outliers
      a.emplace_back(Uniform(rng) * 4 - 2, Uniform(rng) * 3 - 1.5, Uniform(rng) * 3 + 0.5);
    } else {
      const Eigen::Vector3d noise(Uniform(rng) - 0.5, Uniform(rng) - 0.5, Uniform(rng) - 0.5);
      a.push_back(truth * b.back() + 0.01 * noise);
    }
  }
  RansacOptions options;
  const RansacResult r = RansacRigid(b, a, options);
  ASSERT_TRUE(r.success);
  EXPECT_GE(r.inliers.size(), 118u);
  EXPECT_LE(r.inliers.size(), 125u);
  EXPECT_LT((r.a_from_b.translation() - truth.translation()).norm(), 0.005);
  EXPECT_LT(Eigen::AngleAxisd(r.a_from_b.linear().transpose() * truth.linear()).angle(), 0.005);
  EXPECT_LT(r.rmse_m, 0.01);
  // Same seed, same answer, bit for bit.
  const RansacResult again = RansacRigid(b, a, options);
  EXPECT_EQ(again.inliers, r.inliers);
  EXPECT_EQ(again.a_from_b.matrix(), r.a_from_b.matrix());
}

TEST(RansacRigid, FailsBelowMinimumInliers) {
  SplitMix64 rng(5);
  std::vector<Eigen::Vector3d> b, a;
  for (int i = 0; i < 50; ++i) {
    b.emplace_back(Uniform(rng), Uniform(rng), Uniform(rng));
    a.emplace_back(Uniform(rng) * 5, Uniform(rng) * 5, Uniform(rng) * 5);
  }
  RansacOptions options;
  options.min_inliers = 20;
  EXPECT_FALSE(RansacRigid(b, a, options).success);
}

Descriptor RandomDescriptor(SplitMix64& rng) {
  Descriptor d;
  for (auto& byte : d) byte = static_cast<uint8_t>(rng.Next());
  return d;
}

Descriptor Flip(Descriptor d, int bits, SplitMix64& rng) {
  for (int i = 0; i < bits; ++i) {
    const int bit = static_cast<int>(rng.Below(256));
    d[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
  }
  return d;
}

TEST(Hamming, CountsBits) {
  Descriptor a{}, b{};
  b[0] = 0xff;
  b[31] = 0x01;
  EXPECT_EQ(Hamming(a, b), 9);
  EXPECT_EQ(Hamming(b, b), 0);
}

TEST(MatchDescriptors, RatioAndCrossCheck) {
  SplitMix64 rng(11);
  std::vector<Descriptor> train;
  for (int i = 0; i < 50; ++i) train.push_back(RandomDescriptor(rng));
  std::vector<Descriptor> query;
  for (int i = 0; i < 50; ++i) query.push_back(Flip(train[(i * 7) % 50], 10, rng));
  query.push_back(train[3]);  // a second query for train 3: cross check drops the farther one
  MatchOptions options;
  const auto matches = MatchDescriptors(query, train, options);
  int correct = 0;
  for (const Match& m : matches) {
    if (m.query < 50 && m.train == (m.query * 7) % 50) ++correct;
    EXPECT_NE(m.query, 29);  // query 29 maps to train 3 but query 50 is nearer (distance 0)
  }
  EXPECT_EQ(correct, 49);
  EXPECT_EQ(matches.size(), 50u);
  // A duplicate train entry makes the ratio test reject the match.
  std::vector<Descriptor> dup = {train[0], train[0]};
  EXPECT_TRUE(MatchDescriptors({train[0]}, dup, options).empty());
}

// The AVX-512 kernel (where the processor has it) gives the portable loop's matches exactly:
// ties to the lower index, the second distance for the ratio test, the cross check, for set sizes
// that fill no block and sets with duplicates.
TEST(MatchDescriptors, VectorKernelEqualsScalar) {
  std::printf("vector matching: %s\n", HasVectorMatching() ? "AVX-512" : "none");
  SplitMix64 rng(41);
  std::vector<MatchOptions> settings = {{}, {256, 1.0, false}, {60, 0.8, true}, {256, 0.95, false}};
  int compared = 0;
  for (size_t n_q : {1, 5, 8, 9, 64, 301}) {
    for (size_t n_t : {1, 2, 7, 8, 9, 17, 250, 1001}) {
      std::vector<Descriptor> train;
      for (size_t i = 0; i < n_t; ++i) {
        // Every third a near copy of an earlier one, some exact duplicates: ties and close
        // seconds.
        if (i > 0 && i % 3 == 0) {
          train.push_back(Flip(train[rng.Below(i)], static_cast<int>(rng.Below(3)), rng));
        } else {
          train.push_back(RandomDescriptor(rng));
        }
      }
      std::vector<Descriptor> query;
      for (size_t i = 0; i < n_q; ++i) {
        query.push_back(i % 2 ? RandomDescriptor(rng)
                              : Flip(train[rng.Below(n_t)], static_cast<int>(rng.Below(30)), rng));
      }
      for (const MatchOptions& o : settings) {
        const auto want = MatchDescriptors(query, train, o, MatchKernel::kScalar);
        const auto got = MatchDescriptors(query, train, o, MatchKernel::kAuto);
        ASSERT_EQ(got.size(), want.size()) << n_q << " x " << n_t;
        for (size_t k = 0; k < want.size(); ++k) {
          ASSERT_EQ(got[k].query, want[k].query);
          ASSERT_EQ(got[k].train, want[k].train) << n_q << " x " << n_t << " match " << k;
          ASSERT_EQ(got[k].distance, want[k].distance);
        }
        compared += static_cast<int>(want.size());
      }
    }
  }
  EXPECT_GT(compared, 2000);
}

TEST(Vocabulary, CreatesWordsAndScores) {
  SplitMix64 rng(21);
  std::vector<Descriptor> scene_a, scene_b;
  for (int i = 0; i < 100; ++i) scene_a.push_back(RandomDescriptor(rng));
  for (int i = 0; i < 100; ++i) scene_b.push_back(RandomDescriptor(rng));
  Vocabulary vocabulary;
  const auto wa = vocabulary.Quantize(scene_a, true);
  EXPECT_EQ(vocabulary.word_count(), 100u);  // random descriptors are ~128 bits apart
  vocabulary.AddImage(0, wa);
  const auto wb = vocabulary.Quantize(scene_b, true);
  EXPECT_EQ(vocabulary.word_count(), 200u);
  vocabulary.AddImage(1, wb);
  // A noisy revisit of scene a (15 of 256 bits flipped) reuses a's words.
  std::vector<Descriptor> revisit;
  for (int i = 0; i < 80; ++i) revisit.push_back(Flip(scene_a[i], 15, rng));
  const auto wr = vocabulary.Quantize(revisit, false);
  int same = 0;
  for (int i = 0; i < 80; ++i) same += wr[i] == wa[i];
  EXPECT_EQ(same, 80);
  EXPECT_EQ(vocabulary.word_count(), 200u);
  const auto scores = vocabulary.Score(wr);
  ASSERT_EQ(scores.size(), 2u);
  EXPECT_EQ(scores[0].first, 0);
  // Query words are a subset of image 0's: L1 score = 80 / 100 of the mass shared.
  EXPECT_NEAR(scores[0].second, 0.8, 1e-9);
  EXPECT_NEAR(scores[1].second, 0.0, 1e-12);
  EXPECT_NEAR(vocabulary.Score(wa)[0].second, 1.0, 1e-12);
  // RTAB-Map's TF-IDF likelihood: the 80 distinct query words are in image 0 once each (of its
  // 100): N = 3 places with the query, N_w = 2, so 80 x (1/100) x log10(3/2); image 1 shares none.
  const auto tfidf = vocabulary.TfIdfLikelihood(wr);
  ASSERT_EQ(tfidf.size(), 2u);
  EXPECT_NEAR(tfidf[0].second, 0.8 * std::log10(1.5), 1e-12);
  EXPECT_EQ(tfidf[1].second, 0.0);
  // A repeated query word counts once (RTAB-Map takes the query's distinct words).
  std::vector<int> twice = wr;
  twice.push_back(wr[0]);
  EXPECT_NEAR(vocabulary.TfIdfLikelihood(twice)[0].second, tfidf[0].second, 1e-12);
  EXPECT_THROW(vocabulary.AddImage(0, wa), std::exception);
}

}  // namespace
}  // namespace strata::visual

namespace strata::visual {
namespace {

// A noisy floor 1.2 m below a camera tilted 30°, a wall and scattered outliers: the floor comes
// out with its normal, offset and inliers; the wall is outside the cone around the axis.
TEST(PlaneRansac, FindsTheFloorNotTheWall) {
  SplitMix64 rng(7);
  auto uniform = [&](double a, double b) {
    return a + (b - a) * static_cast<double>(rng.Next() >> 11) / 9007199254740992.0;
  };
  const Eigen::Vector3d up = Eigen::AngleAxisd(0.52, Eigen::Vector3d::UnitX()) *
                             Eigen::Vector3d(0, -1, 0);  // camera up, tilted
  const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 3000; ++i) {  // floor: up · p = -1.2, noise 5 mm
    const Eigen::Vector3d p =
        -1.2 * up + uniform(-2, 2) * e1 + uniform(-2, 2) * e2 + uniform(-0.005, 0.005) * up;
    points.push_back(p.cast<float>());
  }
  for (int i = 0; i < 4000; ++i) {  // wall: normal ⟂ up, 2 m ahead
    const Eigen::Vector3d p = 2.0 * e1 + uniform(-2, 2) * e2 + uniform(-1, 1) * up;
    points.push_back(p.cast<float>());
  }
  for (int i = 0; i < 500; ++i) {
    points.push_back(Eigen::Vector3f(uniform(-3, 3), uniform(-3, 3), uniform(-3, 3)));
  }
  PlaneOptions o;
  o.axis = Eigen::Vector3d(0, -1, 0);
  o.max_angle_rad = 0.6;
  o.inlier_threshold_m = 0.02;
  const Plane plane = FitPlaneRansac(points, o);
  ASSERT_TRUE(plane.found);
  EXPECT_LT(std::acos(std::min(1.0, plane.normal.dot(up))), 0.01);
  EXPECT_NEAR(plane.offset, 1.2, 0.005);
  EXPECT_GE(plane.inliers.size(), 3000u);
  EXPECT_LT(plane.inliers.size(), 3100u);
  // Deterministic, and nothing left once the floor's points are used.
  EXPECT_EQ(FitPlaneRansac(points, o).inliers, plane.inliers);
  std::vector<uint8_t> used(points.size(), 0);
  for (size_t i = 0; i < 3000; ++i) used[i] = 1;
  const Plane rest = FitPlaneRansac(points, o, used);
  EXPECT_LT(rest.inliers.size(), 300u);
}

// The nearest two of `words` within `radius` of `q` by a linear scan: (distance, index) ordered.
NearestTwo LinearNearestTwo(const Descriptor& q, const std::vector<Descriptor>& words, int radius) {
  NearestTwo n;
  for (int w = 0; w < static_cast<int>(words.size()); ++w) {
    const int d = Hamming(q, words[w]);
    if (d > radius) continue;
    if (n.best < 0 || d < n.best_distance) {
      n.second = n.best;
      n.second_distance = n.best_distance;
      n.best = w;
      n.best_distance = d;
    } else if (n.second < 0 || d < n.second_distance) {
      n.second = w;
      n.second_distance = d;
    }
  }
  return n;
}

// Descriptors around `centres` (a few bits to tens of bits off, exact copies now and then, so
// that ties and near words occur), as ORB descriptors of revisited places are.
std::vector<Descriptor> Around(const std::vector<Descriptor>& centres, int count, int max_flips,
                               SplitMix64& rng) {
  std::vector<Descriptor> out;
  for (int i = 0; i < count; ++i) {
    const Descriptor& c = centres[rng.Below(centres.size())];
    out.push_back(rng.Below(10) == 0 ? c : Flip(c, static_cast<int>(rng.Below(max_flips)), rng));
  }
  return out;
}

// The blocked scan (AVX-512 where the processor has it, and the portable loop) finds exactly
// the one-at-a-time scan's two nearest words, ties to the lower index, at every radius and
// for word and query counts that fill no block or group.
TEST(WordScan, SearchEqualsLinearScan) {
  SplitMix64 rng(31);
  std::vector<Descriptor> centres;
  for (int i = 0; i < 300; ++i) centres.push_back(RandomDescriptor(rng));
  std::vector<Descriptor> words = Around(centres, 3001, 40, rng);
  for (int i = 0; i < 200; ++i) words.push_back(RandomDescriptor(rng));
  WordScan scan;
  for (const Descriptor& w : words) scan.Add(w);
  ASSERT_EQ(scan.size(), words.size());
  std::vector<Descriptor> queries = Around(centres, 300, 60, rng);
  for (int i = 0; i < 50; ++i) queries.push_back(words[rng.Below(words.size())]);
  for (int i = 0; i < 53; ++i) queries.push_back(RandomDescriptor(rng));
  std::printf("vector kernel: %s\n", WordScan::HasVectorKernel() ? "AVX-512" : "none");
  int with_two = 0, with_none = 0;
  for (int radius : {-1, 0, 1, 15, 40, 44, 63, 100, 256}) {
    for (WordScan::Kernel kernel : {WordScan::Kernel::kAuto, WordScan::Kernel::kScalar}) {
      std::vector<NearestTwo> got(queries.size());
      scan.Search(queries.data(), queries.size(), radius, got.data(), kernel);
      for (size_t q = 0; q < queries.size(); ++q) {
        const NearestTwo want = LinearNearestTwo(queries[q], words, radius);
        ASSERT_EQ(got[q].best, want.best) << "radius " << radius << " query " << q;
        ASSERT_EQ(got[q].second, want.second) << "radius " << radius << " query " << q;
        if (want.best >= 0) {
          ASSERT_EQ(got[q].best_distance, want.best_distance);
        }
        if (want.second >= 0) {
          ASSERT_EQ(got[q].second_distance, want.second_distance);
        }
        with_two += want.second >= 0;
        with_none += want.best < 0;
      }
    }
  }
  EXPECT_GT(with_two, 1000);
  EXPECT_GT(with_none, 1000);
}

// Quantize (blocked scan, threads) gives the words of the one-at-a-time scan, call after call
// (words made within a call included), for radii and ratios around the defaults and at any thread
// count.
TEST(Vocabulary, QuantizeEqualsLinearScanAtAnyThreadCount) {
  const std::vector<VocabularyOptions> settings = {{40, 0.9}, {40, 1.0},  {20, 0.5},
                                                   {0, 0.9},  {60, 0.8},  {40, 1.3},
                                                   {40, 0.0}, {300, 0.9}, {-1, 0.9}};
  for (const VocabularyOptions& o : settings) {
    SplitMix64 rng(41);
    std::vector<Descriptor> places;
    for (int i = 0; i < 300; ++i) places.push_back(RandomDescriptor(rng));
    Vocabulary linear(o), one(o), two(o), three(o);
    size_t assigned = 0, made = 0;
    for (int image = 0; image < 16; ++image) {
      const std::vector<Descriptor> d = Around(places, 150, 50, rng);
      const bool create = image % 4 != 3;
      const size_t before = linear.word_count();
      const std::vector<int> want = linear.QuantizeLinear(d, create);
      const std::string at = "radius " + std::to_string(o.radius_bits) + " ratio " +
                             std::to_string(o.ratio) + " image " + std::to_string(image);
      ASSERT_EQ(one.Quantize(d, create, 1), want) << at;
      ASSERT_EQ(two.Quantize(d, create, 2), want) << at;
      ASSERT_EQ(three.Quantize(d, create, 3), want) << at;
      ASSERT_EQ(three.word_count(), linear.word_count()) << at;
      for (int w : want) assigned += w >= 0 && static_cast<size_t>(w) < before;
      made += linear.word_count() - before;
    }
    if (o.radius_bits >= 20 && o.ratio > 0) {
      EXPECT_GT(assigned, 100u) << o.radius_bits << " " << o.ratio;
    }
    // A radius past 256 bits: the first word takes every descriptor (no second word ever).
    EXPECT_GT(made, o.radius_bits > 256 ? 0u : 100u) << o.radius_bits << " " << o.ratio;
  }
  Vocabulary v;
  EXPECT_THROW(v.Quantize({Descriptor{}}, true, 0), Error);
}

// The vocabulary tree searched without a budget (checks past the number of words) visits every
// leaf, so it must give exactly the linear scan's two nearest words: every word is in exactly
// one leaf, after the build and after inserts that split leaves. With the default budget it
// finds the exact nearest word for most queries near a word, and two trees of the same words
// answer the same.
TEST(WordTree, ExhaustiveSearchEqualsLinearScanAndBudgetedSearchFindsMost) {
  SplitMix64 rng(51);
  std::vector<Descriptor> centres;
  for (int i = 0; i < 400; ++i) centres.push_back(RandomDescriptor(rng));
  std::vector<Descriptor> words = Around(centres, 6000, 40, rng);
  const std::vector<Descriptor> later = Around(centres, 3000, 40, rng);
  std::vector<Descriptor> queries = Around(centres, 400, 30, rng);
  for (int i = 0; i < 40; ++i) queries.push_back(RandomDescriptor(rng));
  WordTree::Options all;
  all.checks = 1 << 30;
  all.leaf_words = 16;
  WordTree exhaustive(all), budget, again;
  exhaustive.Build(words);
  budget.Build(words);
  again.Build(words);
  EXPECT_GT(exhaustive.node_count(), 6000u / 16);
  for (size_t i = 0; i < later.size(); ++i) {  // inserts: leaves past 32 words split
    words.push_back(later[i]);
    exhaustive.Insert(later[i], static_cast<int>(words.size()) - 1);
    budget.Insert(later[i], static_cast<int>(words.size()) - 1);
    again.Insert(later[i], static_cast<int>(words.size()) - 1);
  }
  EXPECT_EQ(exhaustive.size(), words.size());
  EXPECT_EQ(exhaustive.built_size(), 6000u);
  size_t found = 0, with_word = 0;
  for (int radius : {-1, 0, 44, 256}) {
    std::vector<NearestTwo> got(queries.size()), approx(queries.size()), same(queries.size());
    exhaustive.Search(queries.data(), queries.size(), radius, got.data());
    budget.Search(queries.data(), queries.size(), radius, approx.data());
    again.Search(queries.data(), queries.size(), radius, same.data());
    for (size_t q = 0; q < queries.size(); ++q) {
      const NearestTwo want = LinearNearestTwo(queries[q], words, radius);
      ASSERT_EQ(got[q].best, want.best) << "radius " << radius << " query " << q;
      ASSERT_EQ(got[q].second, want.second) << "radius " << radius << " query " << q;
      ASSERT_EQ(got[q].best_distance, want.best_distance);
      ASSERT_EQ(got[q].second_distance, want.second_distance);
      ASSERT_EQ(same[q].best, approx[q].best);
      ASSERT_EQ(same[q].second, approx[q].second);
      // The budgeted search offers real words at their true distances, within the radius.
      if (approx[q].best >= 0) {
        ASSERT_EQ(approx[q].best_distance, Hamming(queries[q], words[approx[q].best]));
        ASSERT_LE(approx[q].best_distance, radius);
        ASSERT_GE(approx[q].best_distance, want.best_distance);
      }
      if (radius == 44 && want.best >= 0) {
        ++with_word;
        found += approx[q].best == want.best;
      }
    }
  }
  // Searched one at a time in LocalityOrder (a permutation), each query gets what the batch gave.
  const std::vector<uint32_t> order = budget.LocalityOrder(queries.data(), queries.size());
  ASSERT_EQ(order.size(), queries.size());
  std::vector<bool> seen(queries.size(), false);
  for (uint32_t q : order) {
    ASSERT_LT(q, queries.size());
    ASSERT_FALSE(seen[q]);
    seen[q] = true;
  }
  EXPECT_NE(order, [&] {
    std::vector<uint32_t> identity(queries.size());
    for (size_t q = 0; q < identity.size(); ++q) identity[q] = static_cast<uint32_t>(q);
    return identity;
  }());
  std::vector<NearestTwo> batch(queries.size());
  budget.Search(queries.data(), queries.size(), 44, batch.data());
  for (uint32_t q : order) {
    NearestTwo one;
    budget.Search(&queries[q], 1, 44, &one);
    ASSERT_EQ(one.best, batch[q].best);
    ASSERT_EQ(one.second, batch[q].second);
  }
  std::printf("budgeted tree: exact nearest word for %zu of %zu queries\n", found, with_word);
  EXPECT_GT(with_word, 380u);
  EXPECT_GE(found, with_word * 9 / 10);
}

// Quantize through the tree from the first word, with an unlimited budget, is the linear scan:
// the tree made, grown by inserts and rebuilt at every doubling holds every word once. With the
// default budget the words are the same at any thread count.
TEST(Vocabulary, TreeQuantizeExhaustiveEqualsLinearScanAndAnyThreadCount) {
  VocabularyOptions exhaustive;
  exhaustive.tree_min_words = 0;
  exhaustive.tree_leaf_words = 8;
  exhaustive.tree_checks = 1 << 30;
  VocabularyOptions budget;
  budget.tree_min_words = 500;
  SplitMix64 rng(61);
  std::vector<Descriptor> places;
  for (int i = 0; i < 300; ++i) places.push_back(RandomDescriptor(rng));
  Vocabulary linear, tree(exhaustive), one(budget), two(budget), three(budget);
  for (int image = 0; image < 16; ++image) {
    const std::vector<Descriptor> d = Around(places, 150, 50, rng);
    const std::string at = "image " + std::to_string(image);
    const std::vector<int> want = linear.QuantizeLinear(d, true);
    ASSERT_EQ(tree.Quantize(d, true, 2), want) << at;
    ASSERT_TRUE(tree.uses_tree());
    const std::vector<int> w1 = one.Quantize(d, true, 1);
    ASSERT_EQ(two.Quantize(d, true, 2), w1) << at;
    ASSERT_EQ(three.Quantize(d, true, 3), w1) << at;
  }
  EXPECT_TRUE(one.uses_tree());
  EXPECT_FALSE(linear.uses_tree());
  EXPECT_EQ(three.word_count(), one.word_count());
}

}  // namespace
}  // namespace strata::visual
