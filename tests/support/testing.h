#pragma once
// Shared test helpers: real data through STRATA_DATA, the built tools through STRATA_BIN,
// scratch folders, and running a tool as a user would.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

#include "common/error.h"

namespace strata::testing {

// The data root: $STRATA_DATA, else ../shared/data beside the source tree. Empty if missing.
std::filesystem::path DataRoot();
// DataRoot()/relative if it exists, else empty.
std::filesystem::path DataPath(const std::string& relative);
// True when a missing data file must fail the test rather than skip it (CI sets
// STRATA_REQUIRE_DATA=1).
bool DataRequired();

// The built executable strata-<stage>.
std::filesystem::path ToolPath(const std::string& stage);
// A fresh, empty folder for this test (under the build tree), removed at the next run.
std::filesystem::path ScratchDir();
// A fresh folder `name` for what the tests of one process share (a simulated log made once),
// unique to this process and removed when it exits: CTest runs each test of a binary as its
// own process, in parallel, so a folder shared by name would be rebuilt under a running test.
std::filesystem::path ProcessScratchDir(const std::string& name);
std::filesystem::path SourceDir();

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// Runs a shell command line and captures its exit code and output.
CommandResult RunCommand(const std::string& command);
// A path as one single-quoted shell word, for RunCommand's command lines.
inline std::string ShellQuoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// The message of the strata::Error that `f` throws, or "" when it throws none.
inline std::string ErrorMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const ::strata::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace strata::testing

// Expects `haystack` (a string) to contain `needle`, printing the whole haystack when it does not.
#define EXPECT_CONTAINS(haystack, needle)                          \
  do {                                                             \
    const std::string h_ = (haystack);                             \
    EXPECT_NE(h_.find(needle), std::string::npos) << "in: " << h_; \
  } while (0)

// Declares `var` as the path of `relative` under the data root, or skips the test with a message
// (fails instead when STRATA_REQUIRE_DATA=1, as in CI).
#define STRATA_DATA_OR_SKIP(var, relative)                                                    \
  const std::filesystem::path var = ::strata::testing::DataPath(relative);                    \
  if (var.empty()) {                                                                          \
    if (::strata::testing::DataRequired()) {                                                  \
      FAIL() << "data " << (relative) << " missing under STRATA_DATA (required in CI)";       \
    }                                                                                         \
    GTEST_SKIP() << "data " << (relative) << " not found: set STRATA_DATA to ../shared/data"; \
  }
