#include "stages/eval/eval.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/log/log.h"
#include "stages/eval/corrected.h"
#include "tests/support/testing.h"

namespace strata::eval {
namespace {
namespace fs = std::filesystem;
using trajectory::Trajectory;

Eigen::Isometry3d Planar(double x, double y, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, 0);
  return p;
}

Trajectory Walk(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Trajectory t;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  for (int i = 0; i < n; ++i) {
    t.push_back({100.0 + 0.1 * i, p});
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() =
        Eigen::AngleAxisd(0.1 * g(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
            .toRotationMatrix();
    step.translation() = Eigen::Vector3d(0.3 + 0.05 * g(rng), 0.05 * g(rng), 0.05 * g(rng));
    p = p * step;
  }
  return t;
}

TEST(Ate, RigidAndSimilarityAlignment) {
  const Trajectory gt = Walk(200, 1);
  Eigen::Isometry3d offset = Eigen::Isometry3d::Identity();
  offset.linear() =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  offset.translation() = Eigen::Vector3d(5, -2, 1);
  Trajectory est = gt;
  for (auto& p : est) {
    p.pose = offset * p.pose;
    p.stamp += 0.005;  // within the 0.02 s tolerance
  }
  AteResult r = ComputeAte(est, gt, {});
  EXPECT_EQ(r.translation_m.count, 200u);
  EXPECT_LT(r.translation_m.max, 1e-9);
  // Scaled estimate: SE(3) leaves an error, Sim(3) recovers the scale.
  for (auto& p : est) p.pose.translation() *= 0.5;
  r = ComputeAte(est, gt, {});
  EXPECT_GT(r.translation_m.rmse, 0.1);
  r = ComputeAte(est, gt, {.sim3 = true});
  EXPECT_NEAR(r.scale, 2.0, 1e-9);
  EXPECT_LT(r.translation_m.max, 1e-9);
  // A known error: one pose moved by 1 m along z after perfect alignment of the others is
  // not exactly 1 m (the alignment moves too), but a constant offset in every pose is absorbed.
  Trajectory noisy = gt;
  noisy[10].pose.translation() += Eigen::Vector3d(0, 0, 1);
  r = ComputeAte(noisy, gt, {});
  EXPECT_NEAR(r.translation_m.max, 1.0, 0.02);
  EXPECT_NEAR(r.translation_m.rmse, std::sqrt(1.0 / 200), 0.01);
  // Stamps beyond the tolerance do not match.
  Trajectory late = gt;
  for (auto& p : late) p.stamp += 0.05;
  EXPECT_THROW(ComputeAte(late, gt, {}), Error);
}

TEST(Rpe, ConstantDriftPerPair) {
  const Trajectory gt = Walk(100, 2);
  Trajectory est = gt;
  // Each 0.1 s step is scaled by 1.1 → pairs 1 s (10 steps) apart have translation errors.
  EXPECT_LT(ComputeRpe(est, gt, {}).translation_m.max, 1e-9);
  for (size_t i = 1; i < est.size(); ++i) {
    const Eigen::Isometry3d step = gt[i - 1].pose.inverse() * gt[i].pose;
    Eigen::Isometry3d rotated = step;
    rotated.linear() =
        step.linear() * Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    est[i].pose = est[i - 1].pose * rotated;
  }
  const RpeResult r = ComputeRpe(est, gt, {.delta_s = 0.1});
  EXPECT_NEAR(r.rotation_deg.mean, 0.01 * 180 / std::numbers::pi, 1e-6);
  EXPECT_EQ(r.rotation_deg.count, 99u);
}

TEST(Relations, ReproducingTheRelationsScoresZero) {
  const Trajectory t = Walk(100, 3);
  std::string text = "# t1 t2 x y z roll pitch yaw\n";
  std::vector<Relation> relations;
  for (size_t i = 0; i + 5 < t.size(); i += 2) {
    const Eigen::Isometry3d m = t[i].pose.inverse() * t[i + 5].pose;
    const Eigen::Vector3d ypr = m.linear().eulerAngles(2, 1, 0);
    char line[256];
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
                  t[i].stamp + 0.03, t[i + 5].stamp - 0.04, m.translation().x(),
                  m.translation().y(), m.translation().z(), ypr(2), ypr(1), ypr(0));
    text += line;
  }
  const fs::path file = testing::ScratchDir() / "walk.relations";
  WriteFileAtomic(file, text);
  const std::vector<Relation> read = ReadRelations(file);
  RelationsResult r = ScoreRelations(t, read, {});
  EXPECT_EQ(r.relations, 48u);
  EXPECT_EQ(r.matched, 48u);
  EXPECT_LT(r.translation_m.max, 1e-9);
  EXPECT_LT(r.rotation_deg.max, 1e-6);
  // A pose 0.2 m off changes exactly the one relation that starts at it (t1 poses are even, t2
  // odd).
  Trajectory moved = t;
  moved[10].pose.translation() += Eigen::Vector3d(0.2, 0, 0);
  r = ScoreRelations(moved, read, {});
  EXPECT_NEAR(r.translation_m.max, 0.2, 1e-9);
  EXPECT_NEAR(r.translation_m.mean, 0.2 / 48, 1e-9);
  EXPECT_NEAR(r.translation2_m2.mean, 0.04 / 48, 1e-9);
  // A stamp offset moves every relation out of reach unless it is undone.
  Trajectory shifted = t;
  for (auto& p : shifted) p.stamp -= 1000.0;
  EXPECT_EQ(ScoreRelations(shifted, read, {}).matched, 0u);
  EXPECT_EQ(ScoreRelations(shifted, read, {.max_dt = 0.1, .stamp_offset = 1000.0}).matched, 48u);
}

TEST(Relations, WrappedAnglesAndSampleStd) {
  Trajectory t = {{0.0, Planar(0, 0, 3.1)}, {1.0, Planar(1, 0, -3.1)}};
  const std::vector<Relation> rel = {{0.0, 1.0, Planar(1, 0, 0)}};
  // The motion in t's frame turns by 2π − 6.2 ≈ 0.083 rad, not 6.2.
  RelationsResult r = ScoreRelations(t, rel, {});
  ASSERT_EQ(r.matched, 1u);
  EXPECT_NEAR(r.rotation_deg.mean, (2 * std::numbers::pi - 6.2) * 180 / std::numbers::pi, 1e-9);
  const ErrorStats s = Stats({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, std::sqrt(5.0 / 3.0), 1e-12);  // sample std, n − 1
}

TEST(Relations, FloorAndDistinctEndsBesideTheMetric) {
  // Poses 1 s apart; relation A spans two poses (exactly reproduced, error 0), relation B has both
  // stamps nearest to the pose at 2 s (a 0.3 m motion the metric must score as error whatever the
  // trajectory), relation C spans poses with a 0.1 m error.
  const Trajectory t = {{0.0, Planar(0, 0, 0)},
                        {1.0, Planar(1, 0, 0)},
                        {2.0, Planar(2, 0, 0)},
                        {3.0, Planar(3.1, 0, 0)}};
  const std::vector<Relation> rel = {
      {0.0, 1.0, Planar(1, 0, 0)}, {1.96, 2.04, Planar(0.3, 0, 0.2)}, {2.0, 3.0, Planar(1, 0, 0)}};
  const RelationsResult r = ScoreRelations(t, rel, {});
  ASSERT_EQ(r.matched, 3u);
  EXPECT_EQ(r.same_pose, 1u);
  // The metric is unchanged: mean over all three.
  EXPECT_NEAR(r.translation_m.mean, (0 + 0.3 + 0.1) / 3, 1e-9);
  EXPECT_NEAR(r.rotation_deg.mean, 0.2 * 180 / std::numbers::pi / 3, 1e-9);
  // Floor: only the same-pose relation keeps its whole motion.
  EXPECT_EQ(r.floor_translation_m.count, 3u);
  EXPECT_NEAR(r.floor_translation_m.mean, 0.3 / 3, 1e-9);
  EXPECT_NEAR(r.floor_rotation_deg.mean, 0.2 * 180 / std::numbers::pi / 3, 1e-9);
  // Distinct ends: A and C.
  EXPECT_EQ(r.distinct_translation_m.count, 2u);
  EXPECT_NEAR(r.distinct_translation_m.mean, 0.05, 1e-9);
  EXPECT_NEAR(r.distinct_rotation_deg.max, 0.0, 1e-9);
  const Json j = ToJson(r);
  EXPECT_EQ(j["floor"]["same_pose"], 1);
  EXPECT_EQ(j["distinct_ends"]["relations"], 2);
}

TEST(RelationsRealData, IntelRelationsParse) {
  STRATA_DATA_OR_SKIP(path, "carmen/intel/intel.relations");
  const std::vector<Relation> r = ReadRelations(path);
  ASSERT_EQ(r.size(), 2984u);
  EXPECT_DOUBLE_EQ(r[0].t1, 976052905.167303);
  EXPECT_NEAR(r[0].motion.translation().x(), -0.056990, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(r[0].motion.linear()).angle(), 1.682210, 1e-9);
}

TEST(RelationsRealData, BadLinesNameTheLine) {
  const fs::path file = testing::ScratchDir() / "bad.relations";
  WriteFileAtomic(file, std::string("1 2 0 0 0 0 0 0\n1 2 0 0 0 0 0\n"));
  try {
    ReadRelations(file);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.relations:2: expected 8 fields"), std::string::npos)
        << e.what();
  }
  WriteFileAtomic(file, std::string("1 2 0 0 nan 0 0 0\n"));
  EXPECT_THROW(ReadRelations(file), Error);
}

TEST(Grid, AgreementCountsCellsKnownInBoth) {
  grid::OccupancyGrid a;
  a.resolution_m = 0.5;
  a.width = 4;
  a.height = 2;
  a.cells = {0, 0, 100, -1, 0, 100, 100, 50};
  grid::OccupancyGrid b = a;
  b.origin_m = Eigen::Vector2d(0.5, 0.0);  // shifted one cell: b's cell x is a's x + 1
  b.cells = {0, 100, -1, 0, 100, 100, 0, 0};
  const GridAgreement r = CompareGrids(a, b);
  // a(0,0)=free ↔ b(-1,0) outside; a(1,0)=free ↔ b(0,0)=free; a(2,0)=occ ↔ b(1,0)=occ;
  // a(0,1)=free outside; a(1,1)=occ ↔ b(0,1)=occ; a(2,1)=occ ↔ b(1,1)=occ; a(3,1) unknown (50).
  EXPECT_EQ(r.known_both, 4u);
  EXPECT_EQ(r.agree, 4u);
  EXPECT_DOUBLE_EQ(r.agreement, 1.0);
  b.cells[1] = 0;  // b(1,0) now free: a(2,0) disagrees
  const GridAgreement s = CompareGrids(a, b);
  EXPECT_EQ(s.agree, 3u);
  EXPECT_DOUBLE_EQ(s.agreement, 0.75);
  EXPECT_DOUBLE_EQ(s.occupied_iou, 2.0 / 3.0);
  // Recall and precision of occupied cells, exact and with a one-cell tolerance.
  const GridAgreement exact = CompareGrids(a, b, 0);
  EXPECT_EQ(exact.occupied_a, 3u);
  EXPECT_EQ(exact.occupied_b, 2u);
  EXPECT_DOUBLE_EQ(exact.occupied_precision, 2.0 / 3.0);  // a(2,0) has no occupied b cell under it
  EXPECT_DOUBLE_EQ(exact.occupied_recall, 1.0);
  EXPECT_DOUBLE_EQ(CompareGrids(a, b, 1).occupied_precision, 1.0);  // b(1,1) is a neighbour
  // Through the tool, from nav2 files.
  const fs::path dir = testing::ScratchDir();
  grid::WriteMap(a, dir, "a");
  grid::WriteMap(b, dir, "b");
  const auto run = testing::RunCommand(testing::ToolPath("eval").string() + " grid " +
                                       (dir / "a.yaml").string() + " " + (dir / "b.yaml").string() +
                                       " --out " + (dir / "m").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const Json m = ReadJsonFile(dir / "m" / "metrics.json");
  EXPECT_EQ(m["metric"], "grid");
  EXPECT_EQ(m["agree"], 3);
  EXPECT_EQ(m["known_both"], 4);
}

// The GMapping-corrected CSAIL log keeps 406 scans of the raw mit-csail log, ranges unchanged and
// stamps printed with %g: each is found by its ranges, in order. A trajectory made of the
// corrected poses themselves (moved rigidly) scores 0; one with every other pose 0.1 m off
// scores 0.1 / sqrt(2) (before the alignment absorbs a little of it).
TEST(CorrectedRealData, CsailScansMatchTheRawLogByRanges) {
  STRATA_DATA_OR_SKIP(clf, "carmen/mit-csail/mit-csail.clf");
  STRATA_DATA_OR_SKIP(corrected, "carmen/corrected/csail-corrected.log.gz");
  const fs::path dir = testing::ScratchDir();
  const std::string import = testing::ToolPath("import").string();
  for (const std::string& c :
       {import + " carmen " + clf.string() + " --out " + (dir / "raw").string(),
        import + " carmen " + corrected.string() + " --restamp 0.2 --odometry synthetic --out " +
            (dir / "corrected").string()}) {
    const auto r = testing::RunCommand(c + " 2>&1");
    ASSERT_EQ(r.exit_code, 0) << c << "\n" << r.output;
  }
  const log::LogReader raw(dir / "raw"), cor(dir / "corrected");
  const std::vector<log::LaserScan> raw_scans = raw.ReadScans();
  const ScanCorrespondence m = MatchScansByRanges(raw_scans, cor.ReadScans());
  EXPECT_EQ(m.corrected_scans, 406u);
  EXPECT_EQ(m.matched, 406u);
  EXPECT_EQ(m.repeated, 0u);
  for (size_t k = 1; k < m.matched; ++k) EXPECT_LT(m.raw_index[k - 1], m.raw_index[k]);
  const Trajectory truth = cor.ReadGroundTruth();
  ASSERT_EQ(truth.size(), 406u);
  Trajectory ours, off;
  const Eigen::Isometry3d moved = Planar(3, -2, 0.7);
  for (size_t k = 0; k < m.matched; ++k) {
    const double stamp = raw_scans[m.raw_index[k]].stamp;
    ours.push_back({stamp, moved * truth[m.corrected_index[k]].pose});
    Eigen::Isometry3d p = ours.back().pose;
    if (k % 2 == 1) p.translation().x() += 0.1;
    off.push_back({stamp, p});
  }
  const CorrectedScore exact = ScoreAgainstCorrected(ours, raw, cor);
  EXPECT_EQ(exact.scored, 406u);
  EXPECT_LT(exact.ate.translation_m.rmse, 1e-6);
  const CorrectedScore shifted = ScoreAgainstCorrected(off, raw, cor);
  EXPECT_NEAR(shifted.ate.translation_m.rmse, 0.05, 0.002);
  // Outside the trajectory's stamps nothing is scored: the first half only.
  off.resize(203);
  EXPECT_EQ(ScoreAgainstCorrected(off, raw, cor).scored, 203u);
}

TEST(Markers, ErrorsByName) {
  markers::MarkerSet ref, est;
  ref.markers = {{.name = "kitchen", .position = {1, 2, 0}},
                 {.name = "door", .position = {0, 0, 0}}};
  est.markers = {{.name = "kitchen", .position = {1, 2.3, 0}},
                 {.name = "bed", .position = {5, 5, 0}}};
  const MarkerErrors r = CompareMarkers(est, ref);
  EXPECT_EQ(r.position_m.count, 1u);
  EXPECT_NEAR(r.position_m.mean, 0.3, 1e-12);
  ASSERT_EQ(r.missing.size(), 1u);
  EXPECT_EQ(r.missing[0], "door");
}

TEST(EvalTool, GraphScoresMatchTheOptimizer) {
  STRATA_DATA_OR_SKIP(intel, "posegraphs/sesync/intel.g2o");
  const fs::path out = testing::ScratchDir();
  const auto opt = testing::RunCommand(testing::ToolPath("optimize").string() + " " +
                                       intel.string() + " --out " + (out / "opt").string());
  ASSERT_EQ(opt.exit_code, 0) << opt.output;
  const auto r = testing::RunCommand(
      testing::ToolPath("eval").string() + " graph " + intel.string() + " --solution " +
      (out / "opt" / "graph.g2o").string() + " --out " + (out / "eval").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json m = ReadJsonFile(out / "eval" / "metrics.json");
  EXPECT_EQ(m["format"], "strata.metrics");
  EXPECT_EQ(m["edges"], 2512);
  EXPECT_NEAR(m["chi2"].get<double>(), 45.00, 0.045);
  EXPECT_NEAR(m["sesync"].get<double>(), 54.5, 0.5);
  EXPECT_TRUE(fs::exists(out / "eval" / "manifest.json"));
  // Without --solution: the file's own poses.
  const auto own =
      testing::RunCommand(testing::ToolPath("eval").string() + " graph " + intel.string());
  ASSERT_EQ(own.exit_code, 0) << own.output;
  EXPECT_NE(own.output.find("\"chi2\""), std::string::npos);
  // Ground truth against itself scores zero through the tool.
  STRATA_DATA_OR_SKIP(gt, "tum_groundtruth/rgbd_dataset_freiburg1_xyz-groundtruth.txt");
  const auto ate = testing::RunCommand(testing::ToolPath("eval").string() + " ate " + gt.string() +
                                       " " + gt.string());
  ASSERT_EQ(ate.exit_code, 0) << ate.output;
  const Json a = ParseJson(ate.output, "stdout");
  EXPECT_LT(a["translation_m"]["max"].get<double>(), 1e-9);
  EXPECT_GT(a["matched"].get<int>(), 1000);
  const auto bad = testing::RunCommand(testing::ToolPath("eval").string() + " ate " + gt.string() +
                                       " " + (out / "missing.tum").string());
  EXPECT_EQ(bad.exit_code, 1);
}

}  // namespace
}  // namespace strata::eval
