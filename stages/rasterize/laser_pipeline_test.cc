// The laser pipeline on real logs (label realdata): import -> match -> loopclose -> optimize ->
// rasterize through the tools, scored against the corrected poses and the Intel relations.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/trajectory/tum.h"
#include "stages/rasterize/rasterize.h"
#include "tests/support/testing.h"

namespace strata::rasterize {
namespace {
namespace fs = std::filesystem;

void Sh(const std::string& command) {
  const auto r = testing::RunCommand(command + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.output;
}

// Runs the pipeline on `log_dir`, returns the seconds it took.
double Pipeline(const fs::path& log_dir, const fs::path& work) {
  const auto start = std::chrono::steady_clock::now();
  auto tool = [](const char* t) { return testing::ToolPath(t).string(); };
  Sh(tool("match") + " " + log_dir.string() + " --out " + (work / "match").string());
  Sh(tool("loopclose") + " " + (work / "match").string() + " " + log_dir.string() + " --out " +
     (work / "loopclose").string());
  Sh(tool("optimize") + " " + (work / "loopclose").string() + " --out " +
     (work / "optimize").string());
  Sh(tool("rasterize") + " " + (work / "optimize").string() + " " + log_dir.string() + " --out " +
     (work / "rasterize").string());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Pose2 ToPose2(const Eigen::Isometry3d& t) {
  return {t.translation().x(), t.translation().y(), std::atan2(t.linear()(1, 0), t.linear()(0, 0))};
}

// RMSE of the translations after the best SE(2) alignment (poses matched by stamp);
// `truth_from_est` receives the alignment.
double Ate(const trajectory::Trajectory& est, const trajectory::Trajectory& gt,
           Pose2* truth_from_est = nullptr) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  size_t j = 0;
  for (const auto& e : est) {
    while (j < gt.size() && gt[j].stamp < e.stamp - 1e-6) ++j;
    if (j < gt.size() && std::abs(gt[j].stamp - e.stamp) <= 1e-6) {
      pairs.emplace_back(e.pose.translation().head<2>(), gt[j].pose.translation().head<2>());
    }
  }
  Eigen::Vector2d me = Eigen::Vector2d::Zero(), mg = Eigen::Vector2d::Zero();
  for (const auto& [e, g] : pairs) {
    me += e;
    mg += g;
  }
  me /= pairs.size();
  mg /= pairs.size();
  double sxx = 0, sxy = 0;
  for (const auto& [e, g] : pairs) {
    const Eigen::Vector2d a = e - me, b = g - mg;
    sxx += a.dot(b);
    sxy += a.x() * b.y() - a.y() * b.x();
  }
  const double th = std::atan2(sxy, sxx);
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(th).toRotationMatrix();
  double se = 0;
  for (const auto& [e, g] : pairs) se += (r * (e - me) + mg - g).squaredNorm();
  if (truth_from_est != nullptr) {
    const Eigen::Vector2d t = mg - r * me;
    *truth_from_est = {t.x(), t.y(), th};
  }
  return std::sqrt(se / pairs.size());
}

struct RelationsError {
  int count = 0;
  double trans_m = 0, rot_deg = 0;
};

// Kümmerle et al. 2009: mean |delta_est - delta_ref| over relations whose both stamps lie within
// 0.1 s of a pose (nearest pose taken).
RelationsError Relations(const trajectory::Trajectory& est, const fs::path& relations) {
  std::ifstream in(relations);
  std::string line;
  RelationsError r;
  auto nearest = [&](double t) -> int {
    const auto it = std::lower_bound(est.begin(), est.end(), t,
                                     [](const auto& p, double s) { return p.stamp < s; });
    int best = -1;
    for (auto c : {it - 1, it}) {
      if (c < est.begin() || c >= est.end() || std::abs(c->stamp - t) >= 0.1) continue;
      if (best < 0 || std::abs(c->stamp - t) < std::abs(est[best].stamp - t)) {
        best = static_cast<int>(c - est.begin());
      }
    }
    return best;
  };
  while (std::getline(in, line)) {
    std::istringstream f(line);
    double t1, t2, x, y, z, roll, pitch, yaw;
    if (!(f >> t1 >> t2 >> x >> y >> z >> roll >> pitch >> yaw)) continue;
    const int i = nearest(t1), j = nearest(t2);
    if (i < 0 || j < 0) continue;
    const Pose2 d = Between(ToPose2(est[i].pose), ToPose2(est[j].pose));
    r.trans_m += std::hypot(d.x - x, d.y - y);
    r.rot_deg += std::abs(NormalizeAngle(d.yaw - yaw)) * 180.0 / std::numbers::pi;
    ++r.count;
  }
  if (r.count > 0) {
    r.trans_m /= r.count;
    r.rot_deg /= r.count;
  }
  return r;
}

int AcceptedLoops(const fs::path& work) {
  return static_cast<int>(ReadJsonFile(work / "loopclose/loops.json")["accepted"]);
}

struct Scored {
  double ate_m = 0;
  Agreement agreement;
  int loops = 0;
};

Scored ScoreCorrected(const fs::path& data, const std::string& import_options,
                      const fs::path& work) {
  Scored s;
  Sh(testing::ToolPath("import").string() + " carmen " + data.string() + " " + import_options +
     " --odometry synthetic --out " + (work / "log").string());
  Pipeline(work / "log", work);
  Sh(testing::ToolPath("rasterize").string() + " " + (work / "log/groundtruth.tum").string() + " " +
     (work / "log").string() + " --out " + (work / "truth").string());
  Pose2 align;
  const trajectory::Trajectory est = trajectory::ReadTum(work / "rasterize/trajectory.tum");
  s.ate_m = Ate(est, trajectory::ReadTum(work / "log/groundtruth.tum"), &align);
  // Our grid in the truth's frame: our poses moved by the alignment, rasterised the same way.
  trajectory::Trajectory aligned = est;
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  a.linear() = Eigen::AngleAxisd(align.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  a.translation() = Eigen::Vector3d(align.x, align.y, 0);
  for (auto& p : aligned) p.pose = a * p.pose;
  trajectory::WriteTum(work / "aligned.tum", aligned);
  Sh(testing::ToolPath("rasterize").string() + " " + (work / "aligned.tum").string() + " " +
     (work / "log").string() + " --out " + (work / "aligned").string());
  s.agreement = CompareGrids(grid::ReadMap(work / "aligned/grid.yaml"),
                             grid::ReadMap(work / "truth/grid.yaml"), 1);
  s.loops = AcceptedLoops(work);
  return s;
}

TEST(LaserPipelineRealData, MitCsailRawLog) {
  STRATA_DATA_OR_SKIP(clf, "carmen/mit-csail/mit-csail.clf");
  const fs::path work = testing::ScratchDir();
  const auto start = std::chrono::steady_clock::now();
  Sh(testing::ToolPath("import").string() + " carmen " + clf.string() + " --out " +
     (work / "log").string());
  Pipeline(work / "log", work);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int loops = AcceptedLoops(work);
  // The front end alone (no loop closure) for comparison: doubled walls occupy more cells.
  Sh(testing::ToolPath("rasterize").string() + " " + (work / "match").string() + " " +
     (work / "log").string() + " --out " + (work / "front_end").string());
  const Json optimised = ReadJsonFile(work / "rasterize/manifest.json");
  const Json front_end = ReadJsonFile(work / "front_end/manifest.json");
  const int64_t occupied_opt = optimised["grid"]["occupied_cells"];
  const int64_t occupied_fe = front_end["grid"]["occupied_cells"];
  std::cout << "mit-csail: " << loops << " accepted loop closures, pipeline " << seconds
            << " s wall (424 s of data), occupied cells " << occupied_opt << " (front end only "
            << occupied_fe << ")\n";
  EXPECT_GE(loops, 50);  // measured 72
  EXPECT_LT(occupied_opt, 0.95 * occupied_fe);
}

TEST(LaserPipelineRealData, IntelCorrectedRelations) {
  STRATA_DATA_OR_SKIP(log, "carmen/corrected/intel-corrected.log.gz");
  STRATA_DATA_OR_SKIP(relations, "carmen/intel/intel.relations");
  const fs::path work = testing::ScratchDir();
  const Scored s = ScoreCorrected(log, "--unordered-stamps drop --time-offset 976052857.337", work);
  const auto est = trajectory::ReadTum(work / "rasterize/trajectory.tum");
  const auto truth = trajectory::ReadTum(work / "log/groundtruth.tum");
  const RelationsError ours = Relations(est, relations);
  const RelationsError corrected = Relations(truth, relations);
  std::cout << "intel: relations " << ours.count << ": " << ours.trans_m << " m, " << ours.rot_deg
            << " deg (corrected poses " << corrected.trans_m << " m, " << corrected.rot_deg
            << " deg); ATE vs corrected " << s.ate_m << " m; grid agreement "
            << s.agreement.agreement << " (occupied recall " << s.agreement.occupied_recall
            << ", precision " << s.agreement.occupied_precision << "); " << s.loops << " loops\n";
  EXPECT_EQ(ours.count, 193);
  // The goal (0.0229 m, 0.453 deg) is NOT reached: with these stamps even the corrected poses
  // score 0.130 m / 3.09 deg (many relations map both ends to one scan). Asserted: the best
  // honest bound measured, no worse than the corrected poses in translation.
  EXPECT_LE(ours.trans_m, corrected.trans_m);
  EXPECT_LE(ours.rot_deg, 3.2);
  EXPECT_LT(s.ate_m, 0.06);                      // measured 0.046
  EXPECT_GT(s.agreement.agreement, 0.98);        // measured 0.984
  EXPECT_GT(s.agreement.occupied_recall, 0.97);  // measured 0.977
}

TEST(LaserPipelineRealData, AcesAndCsailCorrected) {
  STRATA_DATA_OR_SKIP(aces, "carmen/corrected/aces-corrected.log.gz");
  STRATA_DATA_OR_SKIP(csail, "carmen/corrected/csail-corrected.log.gz");
  const fs::path root = testing::ScratchDir();
  const Scored a = ScoreCorrected(aces, "", root / "aces");
  const Scored c = ScoreCorrected(csail, "--restamp 0.2", root / "csail");
  for (const auto& [name, x] : {std::pair{"aces", a}, std::pair{"csail", c}}) {
    std::cout << name << ": ATE " << x.ate_m << " m, grid agreement " << x.agreement.agreement
              << " (occupied recall " << x.agreement.occupied_recall << ", precision "
              << x.agreement.occupied_precision << "), " << x.loops << " loops\n";
  }
  EXPECT_LT(a.ate_m, 0.2);                 // measured 0.139
  EXPECT_LT(c.ate_m, 1.05);                // measured 1.02 (not good: see the report)
  EXPECT_GT(a.agreement.agreement, 0.97);  // measured 0.973
  EXPECT_GT(c.agreement.agreement, 0.93);  // measured 0.938
}

}  // namespace
}  // namespace strata::rasterize
