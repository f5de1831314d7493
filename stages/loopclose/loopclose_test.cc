#include "stages/loopclose/loopclose.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <unordered_map>
#include <vector>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "stages/loopclose/revisits.h"
#include "stages/loopclose/submaps.h"
#include "stages/match/match.h"
#include "tests/support/test_world.h"
#include "tests/support/testing.h"

namespace strata::loopclose {
namespace {
namespace tw = scan_matching::testworld;

using Sim = tw::LaserLog;

Sim Simulate(double laps, uint32_t seed) {
  const std::vector<Pose2> truth = tw::LoopTrajectory(laps, 0.15);
  // Strong heading drift, so the front end is visibly off when it comes back.
  return tw::SimulateLaserLog(tw::LoopWorld(), tw::Laser(), truth,
                              tw::NoisyOdometry(truth, seed, 0.03, 0.05, 0.02, 0.01), 50.0, seed,
                              0.01);
}

// The front end's graph of a simulated log (scan edges weighted as strata-match's 0.05).
posegraph::Graph FrontEnd(const Sim& s) {
  match::LaserOptions mo;
  mo.information_scale = 0.05;
  return match::RunLaserFrontEnd(tw::Laser(), s.scans, s.odometry, mo).graph;
}

// Windows capped at 1.5 m and 0.15 rad, reached within one lap of the loop world.
LaserOptions Narrow() {
  LaserOptions o;
  o.max_radius_m = 1.5;
  o.max_angle_rad = 0.15;
  return o;
}

// Accepted loops off the truth by more than 0.2 m (across a weak axis) or 0.02 rad.
int WrongLoops(const Sim& s, const LaserResult& r) {
  int n = 0;
  for (const Candidate& c : r.candidates) {
    if (!c.accepted) continue;
    const Pose2 t = Between(s.truth[c.anchor], s.truth[c.query]);
    Eigen::Vector2d error(c.measured.x - t.x, c.measured.y - t.y);
    if (c.degenerate) error -= error.dot(c.weak_axis) * c.weak_axis;
    n += error.norm() > 0.2 || std::abs(NormalizeAngle(c.measured.yaw - t.yaw)) > 0.02;
  }
  return n;
}

TEST(LoopcloseLaser, AcceptedLoopsAreTrueAndWrongOnesRejected) {
  const Sim s = Simulate(1.3, 5);
  const posegraph::Graph fe = FrontEnd(s);
  const LaserResult r = CloseLoops(fe, tw::Laser(), s.scans, {});
  ASSERT_GT(r.candidates.size(), 5u);
  EXPECT_GE(r.accepted, 3);
  int loop_edges = 0, degenerate = 0;
  for (const auto& e : r.graph.edges) {
    if (e.kind != posegraph::EdgeKind::kLoop) continue;
    ++loop_edges;
    EXPECT_TRUE(e.switchable);
    EXPECT_GT(e.information2.determinant(), 0.0);
  }
  for (const Candidate& c : r.candidates) {
    if (!c.accepted) continue;
    // The measured anchor_from_query against the truth (node ids are scan indices).
    const Pose2 t = Between(s.truth[c.anchor], s.truth[c.query]);
    const Eigen::Vector2d error(c.measured.x - t.x, c.measured.y - t.y);
    EXPECT_NEAR(NormalizeAngle(c.measured.yaw - t.yaw), 0.0, 0.01);
    if (!c.degenerate) {
      EXPECT_LT(error.norm(), 0.06) << c.anchor << " -> " << c.query;
      continue;
    }
    // A corridor loop is kept without information along the corridor: only the error across
    // it must be small, and the edge must carry (almost) nothing along it.
    ++degenerate;
    const Eigen::Vector2d across(-c.weak_axis.y(), c.weak_axis.x());
    EXPECT_LT(std::abs(error.dot(across)), 0.06) << c.anchor << " -> " << c.query;
    const Eigen::Vector2d weak_in_query = Eigen::Rotation2Dd(-c.measured.yaw) * c.weak_axis;
    const Eigen::Vector2d across_in_query = Eigen::Rotation2Dd(-c.measured.yaw) * across;
    const Eigen::Matrix2d info = c.information.topLeftCorner<2, 2>();
    EXPECT_LT(weak_in_query.dot(info * weak_in_query),
              1e-3 * across_in_query.dot(info * across_in_query));
  }
  std::cout << r.accepted << " loops accepted, " << degenerate << " of them degenerate\n";
  EXPECT_EQ(loop_edges, r.accepted);
  // Every candidate has a reason; the first lap's submaps only (earlier submaps, far enough).
  for (const Candidate& c : r.candidates) {
    EXPECT_FALSE(c.reason.empty());
    EXPECT_LT(c.last, c.query);
  }
  // A second lap displaced by 3 m and 0.25 rad (beyond the search windows): whatever the
  // search finds there is aliasing, and nothing wrong may be accepted.
  posegraph::Graph displaced = fe;
  const Pose2 shift{3.0, 0.0, 0.25};
  for (auto& node : displaced.nodes) {
    if (node.id > 330) node.pose2 = shift * node.pose2;
  }
  const LaserResult bad = CloseLoops(displaced, tw::Laser(), s.scans, Narrow());
  int wrong_accepted = 0;
  for (const Candidate& c : bad.candidates) {
    if (!c.accepted) continue;
    const Pose2 t = Between(s.truth[c.anchor], s.truth[c.query]);
    Eigen::Vector2d error(c.measured.x - t.x, c.measured.y - t.y);
    if (c.degenerate) error -= error.dot(c.weak_axis) * c.weak_axis;  // no information there
    if (error.norm() > 0.2 || std::abs(NormalizeAngle(c.measured.yaw - t.yaw)) > 0.02) {
      ++wrong_accepted;
    }
  }
  EXPECT_EQ(wrong_accepted, 0);
}

// Nearly three laps with drift caps reached within one lap: the third lap's queries rank the first
// lap's submaps (twice the drift beyond the caps: the true pose more often outside the searched
// window) behind the second lap's, for at least as many loops, none wrong.
TEST(LoopcloseLaser, LaterPassesRankBeforeDriftBeyondTheCaps) {
  const Sim s = Simulate(2.75, 7);
  const posegraph::Graph fe = FrontEnd(s);
  LaserOptions o = Narrow();
  o.max_candidates_per_query = 1;
  LaserOptions by_distance = o;
  by_distance.uncovered_drift_weight = 0.0;
  const LaserResult ranked = CloseLoops(fe, tw::Laser(), s.scans, o);
  const LaserResult nearest = CloseLoops(fe, tw::Laser(), s.scans, by_distance);
  const auto lap = static_cast<int64_t>(s.truth.size() / 2.75);
  auto first_lap_for_third = [&](const LaserResult& r) {
    int n = 0;
    for (const Candidate& c : r.candidates) n += c.query >= 2 * lap && c.last < lap;
    return n;
  };
  int64_t scored_ranked = 0, scored_nearest = 0;
  for (const Candidate& c : ranked.candidates) scored_ranked += c.scored;
  for (const Candidate& c : nearest.candidates) scored_nearest += c.scored;
  std::cout << "ranked by uncovered drift: " << ranked.accepted << " of "
            << ranked.candidates.size() << " accepted, " << first_lap_for_third(ranked)
            << " third-lap queries on first-lap submaps, " << scored_ranked
            << " scored; by distance: " << nearest.accepted << " of " << nearest.candidates.size()
            << ", " << first_lap_for_third(nearest) << ", " << scored_nearest << "\n";
  EXPECT_EQ(ranked.candidates.size(), nearest.candidates.size());
  EXPECT_GT(first_lap_for_third(nearest), 10);
  EXPECT_EQ(first_lap_for_third(ranked), 0);
  EXPECT_GE(ranked.accepted, nearest.accepted);
  EXPECT_EQ(WrongLoops(s, ranked), 0);
}

// Every visit within the drift radius searched: nearly three laps, each query against the best
// submap of every earlier pass of its place (not the nearest few, which may all come from one
// pass); a strong score from a window wider than --strong-max-radius needs a partner.
TEST(LoopcloseLaser, EveryVisitWithinTheRadiusIsSearchedOnce) {
  const Sim s = Simulate(2.75, 7);
  const posegraph::Graph fe = FrontEnd(s);
  LaserOptions o = Narrow();
  o.max_candidates_per_query = 0;
  o.submaps_per_visit = 1;
  const LaserResult r = CloseLoops(fe, tw::Laser(), s.scans, o);
  const auto lap = static_cast<int64_t>(s.truth.size() / 2.75);
  std::unordered_map<int64_t, std::vector<const Candidate*>> by_query;
  for (const Candidate& c : r.candidates) {
    if (c.pass == 1) by_query[c.query].push_back(&c);
  }
  int both_laps = 0;
  for (const auto& [query, cs] : by_query) {
    bool first = false, second = false;
    for (const Candidate* a : cs) {
      first |= a->last < lap;
      second |= a->first >= lap && a->last < 2 * lap;
      for (const Candidate* b : cs) {
        if (a != b) EXPECT_GT(std::abs(a->submap - b->submap), 1) << "query " << query;
      }
    }
    both_laps += query >= 2 * lap && first && second;
  }
  std::cout << r.accepted << " of " << r.candidates.size() << " accepted, " << both_laps
            << " third-lap queries searched on both earlier laps\n";
  EXPECT_GT(both_laps, 20);
  EXPECT_GE(r.accepted, 20);
  EXPECT_EQ(WrongLoops(s, r), 0);
  // Strong scores alone accepted only from windows up to 1 m (none here): every loop then has a
  // consistent partner.
  LaserOptions strict = o;
  strict.strong_max_radius_m = 1.0;
  const LaserResult p = CloseLoops(fe, tw::Laser(), s.scans, strict);
  int alone = 0;
  for (const Candidate& c : p.candidates) alone += c.accepted && c.consistent_partners == 0;
  EXPECT_EQ(alone, 0);
  EXPECT_GT(p.accepted, 0);
}

// The audit against the truth: the 0.3 lap past the start revisits the first lap; each revisit
// has an accepted loop near it or is listed with why not, and a loop moved 1 m off the truth is
// counted false.
TEST(LoopcloseLaser, RevisitAuditAgainstTheTruth) {
  const Sim s = Simulate(1.3, 5);
  const match::LaserResult fe = match::RunLaserFrontEnd(tw::Laser(), s.scans, s.odometry, {});
  const LaserOptions o;
  LaserResult r = CloseLoops(fe.graph, tw::Laser(), s.scans, o);
  trajectory::Trajectory truth;
  for (size_t i = 0; i < s.truth.size(); ++i) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(s.truth[i].yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(s.truth[i].x, s.truth[i].y, 0);
    truth.push_back({s.scans[i].stamp, p});
  }
  const Keyframes kf = KeyframesOf(fe.graph, tw::Laser(), s.scans, o);
  const std::vector<Submap> submaps = BuildSubmaps(kf, o);
  const RevisitAudit a = AuditRevisits(kf, submaps, r.candidates, truth, o);
  std::cout << a.revisits << " revisits, " << a.covered << " covered, " << a.accepted
            << " loops checked, " << a.false_loops.size() << " false\n";
  ASSERT_GT(a.revisits, 20u);
  EXPECT_EQ(a.accepted, r.accepted);
  EXPECT_EQ(a.covered + a.missed.size(), a.revisits);
  EXPECT_GE(a.recall, 0.95);
  EXPECT_TRUE(a.false_loops.empty());
  for (const MissedRevisit& m : a.missed) EXPECT_FALSE(m.why.empty());
  // No accepted loop: every revisit missed, each with the reason of a candidate or of its absence.
  std::vector<Candidate> none = r.candidates;
  for (Candidate& c : none) c.accepted = false;
  const RevisitAudit b = AuditRevisits(kf, submaps, none, truth, o);
  EXPECT_EQ(b.covered, 0u);
  ASSERT_EQ(b.missed.size(), a.revisits);
  for (const MissedRevisit& m : b.missed) {
    EXPECT_TRUE(m.why.find("accepted") != std::string::npos ||
                m.why.find("no candidate") != std::string::npos)
        << m.why;
  }
  // One accepted (full-information) loop moved 1 m off: false.
  std::vector<Candidate> moved = r.candidates;
  for (Candidate& c : moved) {
    if (!c.accepted || c.degenerate) continue;
    c.measured.x += 1.0;
    break;
  }
  const RevisitAudit f = AuditRevisits(kf, submaps, moved, truth, o);
  ASSERT_EQ(f.false_loops.size(), 1u);
  EXPECT_NEAR(f.false_loops[0].error_m, 1.0, 0.1);
}

TEST(LoopcloseLaser, RunWritesGraphAndAudit) {
  const auto dir = testing::ScratchDir();
  const Sim s = Simulate(1.15, 9);
  tw::WriteLaserLog(dir / "log", s);
  match::Options mo;
  mo.log = dir / "log";
  mo.out = dir / "match";
  match::Run(mo, "strata-match");
  Options o;
  o.graph = dir / "match";
  o.log = dir / "log";
  o.out = dir / "a";
  const LaserResult r = loopclose::Run(o, "strata-loopclose");
  o.out = dir / "b";
  loopclose::Run(o, "strata-loopclose");
  EXPECT_EQ(ReadFileText(dir / "a/loops.json"), ReadFileText(dir / "b/loops.json"));
  EXPECT_EQ(ReadFileText(dir / "a/manifest.json"), ReadFileText(dir / "b/manifest.json"));
  const Json audit = ReadJsonFile(dir / "a/loops.json");
  EXPECT_EQ(audit["format"], "strata.loop_audit");
  EXPECT_EQ(audit["version"], 1);
  EXPECT_EQ(audit["accepted"], r.accepted);
  ASSERT_EQ(audit["candidates"].size(), r.candidates.size());
  for (const auto& c : audit["candidates"]) {
    EXPECT_TRUE(c.contains("query") && c.contains("anchor") && c.contains("reason"));
    if (c["found"]) EXPECT_TRUE(c.contains("score") && c.contains("hit_ratio"));
  }
  const posegraph::Graph g = posegraph::ReadGraphFolder(dir / "a");
  const posegraph::Graph fe = posegraph::ReadGraphFolder(dir / "match");
  EXPECT_EQ(g.nodes.size(), fe.nodes.size());
  EXPECT_EQ(g.edges.size(), fe.edges.size() + static_cast<size_t>(r.accepted));
  EXPECT_TRUE(std::filesystem::exists(dir / "a/keyframes.txt"));
  // A graph from another log is refused.
  o.log = dir / "log";
  posegraph::Graph other = fe;
  other.nodes[3].stamp = 1.0;
  Manifest m;
  m.tool = "test";
  posegraph::WriteGraphFolder(dir / "other", other, m);
  o.graph = dir / "other";
  o.out = dir / "c";
  EXPECT_THROW(loopclose::Run(o, "strata-loopclose"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "c/manifest.json"));
  // A negative ranking weight is a usage error, before anything is written.
  o.graph = dir / "match";
  o.out = dir / "d";
  o.laser.uncovered_drift_weight = -1;
  EXPECT_THROW(loopclose::Run(o, "strata-loopclose"), UsageError);
  EXPECT_FALSE(std::filesystem::exists(dir / "d"));
}

}  // namespace
}  // namespace strata::loopclose
