// Several sessions of one building in one bundle (issue 17), on the bundles the fixtures of
// tests/sessions/CMakeLists.txt make through `make map` (make_sessions.sh):
//   - Ward2: two simulated ward sessions with different seeds, the second starting in the Office
//     (which the first never enters), turned: aligned, the merged trajectory (both sessions in the
//     first's frame) within 1 cm of the single sessions' ATEs, the merged grid agreeing with the
//     true grid at least as well as each session's own grid (acceptance 1);
//   - Base: three sessions added one at a time through BASE= against the three given together
//     (acceptance 5), and BASE= refused when a reused file does not match its manifest;
//   - Rgbd: the full pipeline over two sessions: one cloud, an object seen in both sessions one
//     marker;
//   - Apart: a session of another building, not aligned, kept as its own map (acceptance 2's
//     bundle side; strata-align's own tests cover the false merges over seeds).
// Each test prints its figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/grid/grid.h"
#include "formats/markers/markers.h"
#include "formats/trajectory/tum.h"
#include "stages/eval/eval.h"
#include "tests/support/testing.h"

namespace fs = std::filesystem;
using strata::Json;
using strata::testing::RunCommand;
using strata::testing::ShellQuoted;
namespace trajectory = strata::trajectory;
namespace eval = strata::eval;

namespace {

// Later sessions' stamps are moved by this much, so that one trajectory holds every session.
constexpr double kStampShift = 1e6;

fs::path Root() { return STRATA_SESSIONS_BUNDLES; }
fs::path Logs() { return Root() / "logs"; }

#define BUNDLE_OR_FAIL(var, name)                                                           \
  const fs::path var = Root() / (name);                                                     \
  ASSERT_TRUE(fs::exists(var / "manifest.json"))                                            \
      << var << " holds no bundle: run through ctest, whose fixture sessions_make_* makes " \
      << "it (make log: " << var.string() << ".log)"

trajectory::Trajectory Shifted(trajectory::Trajectory t, double shift) {
  for (auto& p : t) p.stamp += shift;
  return t;
}
void Append(trajectory::Trajectory* a, const trajectory::Trajectory& b) {
  a->insert(a->end(), b.begin(), b.end());
}

// The truth frame from the map frame, in the plane (the grids' comparison).
Eigen::Isometry2d Planar(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.rotation();
  return Eigen::Translation2d(t.translation().x(), t.translation().y()) *
         Eigen::Rotation2Dd(std::atan2(r(1, 0), r(0, 0)));
}

struct Score {
  eval::AteResult ate;
  eval::GridAgreement grid;
};

// A trajectory and a grid against a log's truth (the grid looked up through the ATE alignment).
Score ScoreAgainstTruth(const trajectory::Trajectory& estimate, const trajectory::Trajectory& truth,
                        const fs::path& grid_yaml, const fs::path& truth_grid_yaml) {
  Score s;
  s.ate = eval::ComputeAte(estimate, truth, {});
  s.grid =
      eval::CompareGrids(strata::grid::ReadMap(truth_grid_yaml), strata::grid::ReadMap(grid_yaml),
                         1, Planar(s.ate.reference_from_estimate));
  return s;
}

// A session alone: its own optimised graph (its work folder's) rasterised, as `make map
// DATA=log` bundles it, scored against its truth.
Score SingleSession(const fs::path& work, const fs::path& log, const fs::path& scratch) {
  const auto r = RunCommand(ShellQuoted(strata::testing::ToolPath("rasterize")) + " " +
                            ShellQuoted(work / "optimize") + " " + ShellQuoted(log) + " --out " +
                            ShellQuoted(scratch));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return ScoreAgainstTruth(trajectory::ReadTum(scratch / "trajectory.tum"),
                           trajectory::ReadTum(log / "truth/trajectory.tum"), scratch / "grid.yaml",
                           log / "truth/grid.yaml");
}

Json Sessions(const fs::path& bundle) {
  const Json m = strata::ReadJsonFile(bundle / "manifest.json");
  EXPECT_TRUE(m.contains("sessions")) << bundle << ": the manifest lists no sessions";
  return m.value("sessions", Json::array());
}

std::set<std::string> LayerFiles(const fs::path& bundle) {
  std::set<std::string> files;
  const Json manifest = strata::ReadJsonFile(bundle / "manifest.json");
  for (const Json& l : manifest.at("layers")) {
    files.insert(l.at("file").get<std::string>());
  }
  return files;
}

// The manifest's record of one session: its log's hash, frames and time span from the log.
void ExpectSessionRecord(const Json& s, size_t index, const fs::path& log) {
  EXPECT_EQ(s.at("session"), index);
  EXPECT_EQ(s.at("log_sha256"), strata::Sha256OfFile(log / "manifest.json"));
  EXPECT_GT(s.at("frames").at("scans").get<int>(), 0);
  EXPECT_GT(s.at("duration_s").get<double>(), 0.0);
  EXPECT_EQ(s.at("time_span_s").size(), 2u);
  EXPECT_FALSE(s.at("alignment").get<std::string>().empty());
}

TEST(Sessions, Ward2SecondSessionFromAnotherRoomMerged) {
  BUNDLE_OR_FAIL(bundle, "ward2");
  const fs::path a = Logs() / "ward-a", b = Logs() / "ward-b";
  const Json sessions = Sessions(bundle);
  ASSERT_EQ(sessions.size(), 2u);
  ExpectSessionRecord(sessions[0], 0, a);
  ExpectSessionRecord(sessions[1], 1, b);
  EXPECT_TRUE(sessions[0].at("aligned").get<bool>());
  ASSERT_TRUE(sessions[1].at("aligned").get<bool>()) << sessions[1].dump(2);
  EXPECT_EQ(sessions[1].at("map"), ".");
  EXPECT_TRUE(sessions[1].contains("map_from_session"));
  EXPECT_TRUE(sessions[1].contains("covariance"));
  ASSERT_TRUE(LayerFiles(bundle).count("trajectory.session1.tum"));

  // Both sessions in the first's frame, one alignment to the truth for both.
  trajectory::Trajectory merged = trajectory::ReadTum(bundle / "trajectory.tum");
  Append(&merged, Shifted(trajectory::ReadTum(bundle / "trajectory.session1.tum"), kStampShift));
  trajectory::Trajectory truth = trajectory::ReadTum(a / "truth/trajectory.tum");
  Append(&truth, Shifted(trajectory::ReadTum(b / "truth/trajectory.tum"), kStampShift));
  const Score joint = ScoreAgainstTruth(merged, truth, bundle / "grid.yaml", a / "truth/grid.yaml");

  const fs::path scratch = strata::testing::ScratchDir();
  const Score single_a = SingleSession(bundle / "work", a, scratch / "a");
  const Score single_b = SingleSession(bundle / "sessions/1/work", b, scratch / "b");
  std::printf(
      "ATE RMSE: merged %.4f m (%zu poses); alone: session 0 %.4f m, session 1 %.4f m\n"
      "grid agreement with the true grid: merged %.4f (%zu cells known in both); alone: "
      "session 0 %.4f, session 1 %.4f\n",
      joint.ate.translation_m.rmse, joint.ate.translation_m.count, single_a.ate.translation_m.rmse,
      single_b.ate.translation_m.rmse, joint.grid.agreement, joint.grid.known_both,
      single_a.grid.agreement, single_b.grid.agreement);
  EXPECT_EQ(joint.ate.translation_m.count,
            single_a.ate.translation_m.count + single_b.ate.translation_m.count);
  // Within 1 cm of each session's own ATE.
  EXPECT_LE(joint.ate.translation_m.rmse, single_a.ate.translation_m.rmse + 0.01);
  EXPECT_LE(joint.ate.translation_m.rmse, single_b.ate.translation_m.rmse + 0.01);
  // At least each single session's agreement.
  EXPECT_GE(joint.grid.agreement, single_a.grid.agreement);
  EXPECT_GE(joint.grid.agreement, single_b.grid.agreement);
}

// Every regular file under `dir`, by its path relative to it.
std::map<std::string, fs::path> Files(const fs::path& dir) {
  std::map<std::string, fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).generic_string()] = e.path();
  }
  return files;
}

bool TimingFile(const std::string& rel) {
  const std::string name = fs::path(rel).filename().string();
  return name == "resources.json" || name == "report.html";
}

TEST(Sessions, BaseAddedOneAtATimeEqualsTogether) {
  BUNDLE_OR_FAIL(inc, "inc3");
  BUNDLE_OR_FAIL(together, "together");
  // The old sessions' front ends ran once: inc2 ran ward-b's only, inc3 ward-c's only.
  for (const auto& [bundle, log] : {std::pair{"inc2", "ward-b"}, std::pair{"inc3", "ward-c"}}) {
    const std::string make_log = strata::ReadFileText(Root() / (std::string(bundle) + ".log"));
    size_t matches = 0;
    for (size_t at = make_log.find("strata-match "); at != std::string::npos;
         at = make_log.find("strata-match ", at + 1)) {
      const std::string line = make_log.substr(at, make_log.find('\n', at) - at);
      EXPECT_NE(line.find(log), std::string::npos)
          << bundle << " re-ran an old front end: " << line;
      ++matches;
    }
    EXPECT_EQ(matches, 1u) << bundle;
  }

  // File by file. Outside the comparison: resources.json and report.html (wall times, memory).
  const auto inc_files = Files(inc), together_files = Files(together);
  std::vector<std::string> differ, only_together, only_inc;
  for (const auto& [rel, path] : together_files) {
    if (TimingFile(rel)) continue;
    const auto it = inc_files.find(rel);
    if (it == inc_files.end()) {
      only_together.push_back(rel);
    } else if (strata::ReadFileText(path) != strata::ReadFileText(it->second)) {
      differ.push_back(rel);
    }
  }
  for (const auto& [rel, path] : inc_files) {
    if (!TimingFile(rel) && !together_files.count(rel)) only_inc.push_back(rel);
  }
  for (const auto& rel : differ) std::printf("differs: %s\n", rel.c_str());
  for (const auto& rel : only_inc) std::printf("only added one at a time: %s\n", rel.c_str());
  for (const auto& rel : only_together) std::printf("only given together: %s\n", rel.c_str());
  // The plan make writes: it says which sessions came from BASE and which from DATA.
  EXPECT_EQ(differ, std::vector<std::string>{"joint/sessions.mk"});
  EXPECT_TRUE(only_together.empty());
  // The first bundle was a single session's: its back end (work/rasterize and its options) was
  // carried along in work/, and BASE='s reuse lists the logs it found (joint/base.logs).
  for (const auto& rel : only_inc) {
    EXPECT_TRUE(rel.rfind("work/rasterize/", 0) == 0 || rel == "work/rasterize.opts" ||
                rel == "work/bundle.opts" || rel == "joint/base.logs")
        << rel;
  }
  EXPECT_TRUE(std::find(differ.begin(), differ.end(), "manifest.json") == differ.end());
}

TEST(Sessions, BaseRefusedWhenAReusedFileChanged) {
  BUNDLE_OR_FAIL(inc1, "inc1");
  const fs::path scratch = strata::testing::ScratchDir();
  const fs::path base = scratch / "base";
  ASSERT_EQ(RunCommand("cp -a " + ShellQuoted(inc1) + " " + ShellQuoted(base)).exit_code, 0);
  {
    std::string bytes = strata::ReadFileText(base / "work/loopclose/graph.pgr");
    bytes.back() ^= 1;
    strata::WriteFileAtomic(base / "work/loopclose/graph.pgr", bytes);
  }
  const fs::path build = strata::testing::ToolPath("bundle").parent_path().parent_path();
  const auto r = RunCommand(
      "env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory -C " +
      ShellQuoted(strata::testing::SourceDir()) + " -o tools map BUILD=" + ShellQuoted(build) +
      " DATA=" + ShellQuoted(Logs() / "ward-b") + " BASE=" + ShellQuoted(base) +
      " OUT=" + ShellQuoted(scratch / "out") + " 2>&1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_CONTAINS(r.output, "loopclose/graph.pgr");
  EXPECT_CONTAINS(r.output, "SHA-256 differs");
  EXPECT_FALSE(fs::exists(scratch / "out/manifest.json"));
  EXPECT_FALSE(fs::exists(scratch / "out/sessions"));
}

TEST(Sessions, RgbdOneCloudAndAnObjectSeenInBothSessionsIsOneMarker) {
  BUNDLE_OR_FAIL(bundle, "rgbd");
  const fs::path a = Logs() / "rgbd-a", b = Logs() / "rgbd-b";
  const Json sessions = Sessions(bundle);
  ASSERT_EQ(sessions.size(), 2u);
  ASSERT_TRUE(sessions[1].at("aligned").get<bool>()) << sessions[1].dump(2);
  EXPECT_GT(sessions[1].at("frames").at("rgbd_frames").get<int>(), 0);

  // The cloud: every keyframe of both sessions placed.
  const Json cloud = strata::ReadJsonFile(bundle / "joint/cloudfuse/manifest.json");
  size_t keyframes = 0;
  for (const char* work : {"work", "sessions/1/work"}) {
    const Json extract = strata::ReadJsonFile(bundle / work / "extract/manifest.json");
    for (const Json& f : extract.at("files")) keyframes += f.at("role") == "cloud";
  }
  std::printf("cloud: %zu keyframes of both sessions fused\n", cloud.at("nodes").get<size_t>());
  EXPECT_EQ(cloud.at("nodes").get<size_t>(), keyframes);
  EXPECT_EQ(cloud.at("unplaced"), 0);

  // Markers: one per object, within 10 cm of the truth (through the merged trajectory's
  // alignment), and the objects both sessions saw fused from both.
  trajectory::Trajectory merged = trajectory::ReadTum(bundle / "trajectory.tum");
  Append(&merged, Shifted(trajectory::ReadTum(bundle / "trajectory.session1.tum"), kStampShift));
  trajectory::Trajectory truth = trajectory::ReadTum(a / "truth/trajectory.tum");
  Append(&truth, Shifted(trajectory::ReadTum(b / "truth/trajectory.tum"), kStampShift));
  const eval::AteResult ate = eval::ComputeAte(merged, truth, {});
  const auto markers = strata::markers::ReadMarkers(bundle / "markers.json");
  const auto truth_markers = strata::markers::ReadMarkers(a / "truth/markers.json");
  std::map<std::string, std::set<int>> seen_by;  // object -> sessions with an accepted detection
  const Json detections = strata::ReadJsonFile(bundle / "joint/label/detections.json");
  for (const Json& frame : detections.at("frames")) {
    for (const Json& d : frame.at("detections")) {
      if (!d.contains("rejected")) seen_by[d.at("object")].insert(frame.at("session").get<int>());
    }
  }
  std::set<std::string> names;
  int both = 0;
  for (const auto& m : markers.markers) {
    EXPECT_TRUE(names.insert(m.name).second) << "two markers for " << m.name;
    const auto t = std::find_if(truth_markers.markers.begin(), truth_markers.markers.end(),
                                [&](const auto& x) { return x.name == m.name; });
    ASSERT_NE(t, truth_markers.markers.end()) << m.name << " is not in the world";
    const double error = (ate.reference_from_estimate * m.position - t->position).norm();
    const bool fused = seen_by[m.name].size() == 2;
    both += fused;
    std::printf("%s: %.3f m from the truth, %d observations, seen by %s\n", m.name.c_str(), error,
                m.observations, fused ? "both sessions" : "one session");
    EXPECT_LT(error, 0.1) << m.name;
  }
  EXPECT_GE(both, 2) << "fewer than two objects seen in both sessions";
}

TEST(Sessions, ApartOtherBuildingKeptAsItsOwnMap) {
  BUNDLE_OR_FAIL(bundle, "apart");
  const Json sessions = Sessions(bundle);
  ASSERT_EQ(sessions.size(), 2u);
  ExpectSessionRecord(sessions[1], 1, Logs() / "other");
  EXPECT_TRUE(sessions[0].at("aligned").get<bool>());
  EXPECT_FALSE(sessions[1].at("aligned").get<bool>());
  EXPECT_EQ(sessions[1].at("alignment"), "not aligned");
  EXPECT_FALSE(sessions[1].at("reason").get<std::string>().empty());
  std::printf("session 1: %s\n", sessions[1].at("reason").get<std::string>().c_str());

  // Nothing of it in the joint layers: no inter-session edge, no scan in the grid, no trajectory.
  const Json align = strata::ReadJsonFile(bundle / "joint/align/align.json");
  for (const Json& c : align.at("candidates")) {
    if (c.at("session") == 1) EXPECT_FALSE(c.at("accepted").get<bool>()) << c.dump();
  }
  const Json raster = strata::ReadJsonFile(bundle / "joint/rasterize/manifest.json");
  EXPECT_FALSE(raster.at("sessions")[1].at("in_graph").get<bool>());
  EXPECT_EQ(raster.at("sessions")[1].at("nodes"), 0);
  EXPECT_EQ(raster.at("scans"), sessions[0].at("frames").at("scans"));
  EXPECT_FALSE(LayerFiles(bundle).count("trajectory.session1.tum"));

  // Its own map, from its own work, with every one of its scans.
  ASSERT_EQ(sessions[1].at("map"), "sessions/1");
  const fs::path own = bundle / "sessions/1";
  EXPECT_EQ(strata::ReadJsonFile(own / "manifest.json").at("format"), "strata.bundle");
  EXPECT_EQ(sessions[1].at("map_manifest_sha256"), strata::Sha256OfFile(own / "manifest.json"));
  EXPECT_EQ(trajectory::ReadTum(own / "trajectory.tum").size(),
            sessions[1].at("frames").at("scans").get<size_t>());
  const Score own_score =
      ScoreAgainstTruth(trajectory::ReadTum(own / "trajectory.tum"),
                        trajectory::ReadTum(Logs() / "other/truth/trajectory.tum"),
                        own / "grid.yaml", Logs() / "other/truth/grid.yaml");
  std::printf("own map: ATE %.4f m, grid agreement %.4f\n", own_score.ate.translation_m.rmse,
              own_score.grid.agreement);
}

}  // namespace
