#include "formats/fleet/fleet.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/file_io.h"
#include "tests/support/testing.h"

namespace strata::fleet {
namespace {
namespace fs = std::filesystem;
using testing::ErrorMessage;

TEST(FleetFormat, ParsesRowsOptionsAndNames) {
  const Fleet fleet = ParseFleet(
      "# strata.fleet 1\n"
      "# building\tlog\toptions\n"
      "\n"
      "east\tlogs/monday\tPIPELINE=laser\tLASER_MATCH_OPTS=--keyframe-distance 0.3\n"
      "east\t/data/tuesday.log.gz\r\n"
      "west\tbags/chair7.bag\tNAME=chair7-am\tSLURM_MEM_MB=4000\tSEED=3\n",
      "f.tsv");
  ASSERT_EQ(fleet.rows.size(), 3u);
  EXPECT_EQ(fleet.rows[0].line, 4);
  EXPECT_EQ(fleet.rows[0].building, "east");
  EXPECT_EQ(fleet.rows[0].name, "monday");
  EXPECT_EQ(fleet.rows[0].log, fs::path("logs/monday"));
  ASSERT_EQ(fleet.rows[0].options.size(), 2u);
  EXPECT_EQ(fleet.rows[0].options[1].second, "--keyframe-distance 0.3");
  EXPECT_EQ(fleet.rows[1].name, "tuesday");
  EXPECT_EQ(fleet.rows[2].name, "chair7-am");
  EXPECT_EQ(SlurmResource(fleet.rows[2], "SLURM_MEM_MB", 1), 4000);
  EXPECT_EQ(SlurmResource(fleet.rows[2], "SLURM_CPUS", 2), 2);
  const auto make = MakeOptions(fleet.rows[2]);
  ASSERT_EQ(make.size(), 1u);
  EXPECT_EQ(make[0].first, "SEED");
}

TEST(FleetFormat, ResolvesRelativeLogsAgainstTheFilesFolder) {
  const fs::path dir = testing::ScratchDir();
  fs::create_directories(dir / "site");
  WriteFileAtomic(dir / "site/fleet.tsv", "# strata.fleet 1\na\tlogs/one\nb\t/abs/two\n");
  const Fleet fleet = ReadFleet(dir / "site/fleet.tsv");
  ASSERT_EQ(fleet.rows.size(), 2u);
  EXPECT_EQ(fleet.rows[0].log, dir / "site/logs/one");
  EXPECT_EQ(fleet.rows[1].log, fs::path("/abs/two"));
}

TEST(FleetFormat, BadInputNamesTheLineAndWhatWasExpected) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"", "f.tsv:1: empty file, expected '# strata.fleet 1'"},
      {"building\tlog\n", "f.tsv:1: expected '# strata.fleet 1', found 'building\tlog'"},
      {"# strata.fleet 2\n", "f.tsv:1: strata.fleet version '2' is not supported"},
      {"# strata.fleet 1\nonlyone\n", "f.tsv:2: expected 'building<TAB>log"},
      {"# strata.fleet 1\nbad/name\tlog\n", "f.tsv:2: building 'bad/name' is not a name"},
      {"# strata.fleet 1\n.hidden\tlog\n", "f.tsv:2: building '.hidden' is not a name"},
      {"# strata.fleet 1\na\t\n", "f.tsv:2: empty log path"},
      {"# strata.fleet 1\na\tlog\tPIPELINE\n", "f.tsv:2: option 'PIPELINE' is not NAME=VALUE"},
      {"# strata.fleet 1\na\tlog\tPIPELINE=slam\n", "f.tsv:2: PIPELINE is 'slam'"},
      {"# strata.fleet 1\na\tlog\tSEED=-1\n", "f.tsv:2: SEED is '-1', expected an integer"},
      {"# strata.fleet 1\na\tlog\tSLURM_CPUS=0\n", "f.tsv:2: SLURM_CPUS is '0'"},
      {"# strata.fleet 1\na\tlog\tDATA=x\n", "f.tsv:2: unknown option 'DATA'"},
      {"# strata.fleet 1\na\tlog\tmatch_OPTS=x\n", "f.tsv:2: unknown option 'match_OPTS'"},
      {"# strata.fleet 1\na\tlog\tSEED=1\tSEED=2\n", "f.tsv:2: option SEED given twice"},
      {"# strata.fleet 1\na\tlog\tNAME=x y\n", "f.tsv:2: NAME 'x y' is not a name"},
      {"# strata.fleet 1\na\tx/one.clf\n# c\na\ty/one\n",
       "f.tsv:4: building a already has a log named one (line 2)"},
      {"# strata.fleet 1\na\t..\n", "f.tsv:2: the log's name '..' is not a folder name"},
      {"# strata.fleet 1\na\tlogs/merged.clf\n",
       "f.tsv:2: the log's name 'merged' is the building's"},
      {"# strata.fleet 1\na\tlog\tNAME=merged\n", "f.tsv:2: the log's name 'merged' is the"},
  };
  for (const Case& c : cases) {
    const std::string message =
        ErrorMessage([&] { ParseFleet(std::string_view(c.text), "f.tsv"); });
    EXPECT_NE(message.find(c.message), std::string::npos)
        << "input: " << c.text << "\nmessage: " << message;
  }
  const std::string nul("# strata.fleet 1\na\tl\0g\n", 23);
  EXPECT_NE(ErrorMessage([&] { ParseFleet(nul, "f.tsv"); }).find("f.tsv:2: a NUL byte"),
            std::string::npos);
}

}  // namespace
}  // namespace strata::fleet
