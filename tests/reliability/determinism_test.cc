// Every stage with a --threads option gives byte-identical outputs with 1 and 2 threads
// (SHA-256 of every file but resources.json), on small inputs: a 1.5-second simulated ward log
// (strata-sim), its keyframes (strata-extract), its map (strata-cloudfuse), its markers
// (strata-label), the visual pairs of
// its keyframes (strata-match --sensor visual), the laser front end on a 10-second laser-only
// ward log (strata-match), the loop closures of a 20-second laser-only ward log
// (strata-loopclose) and a benchmark pose graph (strata-optimize). `make test-sanitize` runs
// these under ThreadSanitizer.
#include <gtest/gtest.h>

#include <string>

#include "common/manifest.h"
#include "tests/reliability/reliability_util.h"
#include "tests/support/testing.h"

namespace strata::reliability {
namespace {
namespace fs = std::filesystem;

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// Runs `stage args --threads N --out DIR` for N = 1 and 2 into sibling folders (so relative
// input paths in the manifests are the same) and expects identical trees. Returns the 1-thread
// folder.
fs::path ExpectSameForThreads(const std::string& stage, const std::string& args,
                              const fs::path& base) {
  std::map<std::string, std::string> trees[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = base / (stage + "-t" + std::to_string(threads));
    const testing::CommandResult r =
        testing::RunCommand(Q(testing::ToolPath(stage)) + " " + args + " --threads " +
                            std::to_string(threads) + " --out " + Q(out) + " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << stage << " --threads " << threads << ":\n" << r.output;
    trees[threads - 1] = HashTree(out);
    EXPECT_TRUE(fs::exists(out / "manifest.json")) << out;
  }
  EXPECT_GE(trees[0].size(), 2u);
  const std::vector<std::string> diff = TreeDifferences(trees[0], trees[1]);
  EXPECT_TRUE(diff.empty()) << stage << ": --threads 1 and 2 differ in " << diff.size()
                            << " files, first " << (diff.empty() ? "" : diff.front());
  return base / (stage + "-t1");
}

class Determinism : public ::testing::Test {
 protected:
  // The simulated log, made once per test process (and checked for thread independence). CTest
  // runs each test in its own process, possibly at the same time (-j2), so the folder is the
  // process's own.
  static const fs::path& SimLog() {
    static const fs::path log = [] {
      const fs::path base = testing::ProcessScratchDir("determinism-sim");
      return ExpectSameForThreads(
          "sim", Q(testing::SourceDir() / "examples/ward.json") + " --seed 3 --max-duration 1.5",
          base);
    }();
    return log;
  }
};

TEST_F(Determinism, Sim) { EXPECT_TRUE(fs::exists(SimLog() / "manifest.json")); }

TEST_F(Determinism, Extract) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  ExpectSameForThreads("extract", Q(SimLog()) + " --every-n 2", testing::ScratchDir());
}

TEST_F(Determinism, Label) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path scratch = testing::ScratchDir();
  const fs::path db = scratch / "db";
  const testing::CommandResult built =
      testing::RunCommand(Q(testing::ToolPath("label")) + " build-db " + Q(SimLog() / "objects") +
                          " --out " + Q(db) + " 2>&1");
  ASSERT_EQ(built.exit_code, 0) << built.output;
  ExpectSameForThreads(
      "label",
      Q(SimLog()) + " " + Q(SimLog() / "groundtruth.tum") + " --db " + Q(db) + " --every-n 4",
      scratch);
}

TEST_F(Determinism, Cloudfuse) {
  // Every keyframe of the log on its true trajectory: with 2 threads the keyframes are read and
  // ray cast in parallel, the trees and the voxel map's shards fused by both workers.
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path scratch = testing::ScratchDir();
  const fs::path extract = scratch / "extract";
  const testing::CommandResult r =
      testing::RunCommand(Q(testing::ToolPath("extract")) + " " + Q(SimLog()) +
                          " --by-motion false --out " + Q(extract) + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path out = ExpectSameForThreads(
      "cloudfuse", Q(SimLog() / "groundtruth.tum") + " " + Q(extract), scratch);
  EXPECT_GT(ReadJsonFile(out / "manifest.json").value("nodes", 0), 4);
}

TEST_F(Determinism, MatchVisual) {
  ASSERT_TRUE(fs::exists(SimLog() / "manifest.json"));
  const fs::path scratch = testing::ScratchDir();
  const fs::path extract = scratch / "extract";
  const testing::CommandResult r =
      testing::RunCommand(Q(testing::ToolPath("extract")) + " " + Q(SimLog()) +
                          " --every-n 2 --out " + Q(extract) + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // 4 keyframes, window 3: 6 pairs, so both threads get pairs (GICP refinement included).
  const fs::path out = ExpectSameForThreads("match", Q(extract) + " --sensor visual", scratch);
  EXPECT_GE(ReadJsonFile(out / "manifest.json").value("pairs_tried", 0), 4);
}

TEST_F(Determinism, Loopclose) {
  // A laser-only ward log of 20 s: back at the Ward 1 door after the turn in the room. Small
  // submaps and a short minimum travel give over 32 candidates, so with 2 threads both workers
  // take chunks (of 16).
  const fs::path scratch = testing::ScratchDir();
  const std::string sim = Q(testing::ToolPath("sim")) + " " +
                          Q(testing::SourceDir() / "examples/ward.json") +
                          " --seed 3 --no-rgbd --max-duration 20 --out " + Q(scratch / "log");
  const std::string match =
      Q(testing::ToolPath("match")) + " " + Q(scratch / "log") + " --out " + Q(scratch / "match");
  const testing::CommandResult r = testing::RunCommand(sim + " 2>&1 && " + match + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path out =
      ExpectSameForThreads("loopclose",
                           Q(scratch / "match") + " " + Q(scratch / "log") +
                               " --min-travel 1 --query-stride 1 --submap-nodes 4 --base-radius 2",
                           scratch);
  const Json audit = ReadJsonFile(out / "loops.json");
  EXPECT_GT(audit["candidates"].size(), 32u);
  EXPECT_GT(audit.value("accepted", 0), 0);
}

TEST_F(Determinism, MatchLaser) {
  // strata-match on a 10-second laser-only ward log: with 2 threads each match's correlative
  // search, fit (residuals and curvature) and field stamping are shared by both.
  const fs::path scratch = testing::ScratchDir();
  const testing::CommandResult r = testing::RunCommand(
      Q(testing::ToolPath("sim")) + " " + Q(testing::SourceDir() / "examples/ward.json") +
      " --seed 3 --no-rgbd --max-duration 10 --out " + Q(scratch / "log") + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path out = ExpectSameForThreads("match", Q(scratch / "log"), scratch);
  EXPECT_GT(ReadJsonFile(out / "manifest.json")["front_end"].value("matched", 0), 50);
}

TEST_F(Determinism, Optimize) {
  STRATA_DATA_OR_SKIP(graph, "posegraphs/sesync/intel.g2o");
  ExpectSameForThreads("optimize", Q(graph), testing::ScratchDir());
}

}  // namespace
}  // namespace strata::reliability
