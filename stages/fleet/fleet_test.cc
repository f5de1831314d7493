#include "stages/fleet/fleet.h"

#include <gtest/gtest.h>

#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::fleet {
namespace {
namespace fs = std::filesystem;

TEST(Fleet, FirstErrorLineIsTheToolsMessage) {
  const std::string output =
      "map: out/work/log -> out with the laser pipeline\n"
      "strata-import: error: logs/bad.clf:17: expected a number for range 3, found 'x'\n"
      "make[1]: *** [pipelines/run.mk:41: out/work/log/manifest.json] Error 1\n"
      "make: *** [pipelines/map.mk:18: map] Error 2\n";
  EXPECT_EQ(FirstErrorLine(output),
            "strata-import: error: logs/bad.clf:17: expected a number for range 3, found 'x'");
  EXPECT_EQ(FailedRecipeCode(output, 2), 1);
  EXPECT_EQ(FirstErrorLine("just a line\nlast line\n"), "last line");
  EXPECT_EQ(FailedRecipeCode("no make here", 7), 7);
  EXPECT_EQ(FirstErrorLine("strata-route: usage error: --to or --voice\n"),
            "strata-route: usage error: --to or --voice");
}

TEST(Fleet, ParsesScontrolJobStates) {
  const SlurmJobInfo info = ParseScontrolJob(
      "JobId=7 ArrayJobId=6 ArrayTaskId=1 JobName=strata-east UserId=root(0) JobState=NODE_FAIL "
      "Reason=NodeDown Dependency=(null) Requeue=1 Restarts=2 BatchFlag=1\n");
  EXPECT_EQ(info.state, "NODE_FAIL");
  EXPECT_EQ(info.restarts, 2);
  EXPECT_EQ(info.reason, "NodeDown");
  EXPECT_EQ(ParseScontrolJob("slurm_load_jobs error: Invalid job id specified\n").state, "");
}

TEST(Fleet, ResourcesGrowWithTheLogAndRowsOverrideThem) {
  Row row;
  EXPECT_EQ(ResourcesFor(row, 1 << 20).cpus, 1);
  EXPECT_EQ(ResourcesFor(row, 1 << 20).mem_mb, 1032);
  EXPECT_EQ(ResourcesFor(row, uint64_t{500} << 20).cpus, 2);
  EXPECT_EQ(ResourcesFor(row, uint64_t{500} << 20).mem_mb, 5024);
  row.options = {{"SLURM_MEM_MB", "300"}, {"SLURM_TIME_MIN", "5"}};
  EXPECT_EQ(ResourcesFor(row, uint64_t{500} << 20).mem_mb, 300);
  EXPECT_EQ(ResourcesFor(row, 0).time_min, 5);
}

TEST(Fleet, KeysFollowTheLogsBytesAndTheOptions) {
  const fs::path dir = testing::ScratchDir();
  fs::create_directories(dir / "log/sub");
  WriteFileAtomic(dir / "log/a.txt", "1");
  WriteFileAtomic(dir / "log/sub/b.txt", "2");
  Row row;
  row.log = dir / "log";
  const std::string k1 = RowKey(row, "tools");
  EXPECT_EQ(RowKey(row, "tools"), k1);
  EXPECT_NE(RowKey(row, "other tools"), k1);
  row.options = {{"PIPELINE", "laser"}, {"SLURM_MEM_MB", "100"}};
  const std::string k2 = RowKey(row, "tools");
  EXPECT_NE(k2, k1);
  row.options = {{"PIPELINE", "laser"}, {"SLURM_MEM_MB", "200"}};
  EXPECT_EQ(RowKey(row, "tools"), k2) << "Slurm resources do not change the bundle";
  WriteFileAtomic(dir / "log/sub/b.txt", "3");
  EXPECT_NE(RowKey(row, "tools"), k2);
  row.log = dir / "missing";
  EXPECT_NE(testing::ErrorMessage([&] { RowKey(row, "tools"); }).find("no such log"),
            std::string::npos);
}

TEST(Fleet, RowsToRunSkipDoneQueuedAndSameKeyFailures) {
  std::vector<RowStatus> status(6);
  const char* states[] = {"done", "pending", "failed", "queued", "slurm-failed", "interrupted"};
  for (size_t i = 0; i < status.size(); ++i) {
    status[i].index = i;
    status[i].state = states[i];
  }
  EXPECT_EQ(RowsToRun(status, false), (std::vector<size_t>{1, 4, 5}));
  EXPECT_EQ(RowsToRun(status, true), (std::vector<size_t>{1, 2, 4, 5}));
}

}  // namespace
}  // namespace strata::fleet
