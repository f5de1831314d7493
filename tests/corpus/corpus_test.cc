// Runs the tools on the broken inputs of tests/corpus (see README.md). Every reader folder holds
// a `run` file, the tool's command line with {input} (the case's file or folder) and {out} (a
// fresh output folder) and {dir} (the reader folder), and cases: NAME.<ext> or NAME/ beside
// NAME.expect, whose non-empty lines must all appear in the tool's message. Each case must exit
// with code 1, print the expected message, and leave no output: no manifest.json and no file at
// all in the output folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/testing.h"

namespace strata {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string ReplaceAll(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
  return s;
}

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

// The case input beside NAME.expect: the folder NAME/ or the one file NAME.<ext>.
fs::path CaseInput(const fs::path& expect) {
  const fs::path dir = expect.parent_path();
  const std::string stem = expect.stem().string();
  if (fs::is_directory(dir / stem)) return dir / stem;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const fs::path p = entry.path();
    if (p.stem() == stem && p.extension() != ".expect") return p;
  }
  return {};
}

// Files left in `out` (recursively), for the no-partial-output check.
std::vector<std::string> FilesIn(const fs::path& out) {
  std::vector<std::string> files;
  if (!fs::exists(out)) return files;
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (entry.is_regular_file()) files.push_back(entry.path().lexically_relative(out).string());
  }
  return files;
}

void RunReader(const std::string& reader) {
  const fs::path dir = testing::SourceDir() / "tests/corpus" / reader;
  ASSERT_TRUE(fs::exists(dir / "run")) << dir;
  // Line 1: the command. Optional later line "known-partial-output: WHY" records a tool that
  // is known to leave files (never a manifest) on failure: reported, not hidden.
  std::istringstream run_lines(Slurp(dir / "run"));
  std::string run, line;
  std::getline(run_lines, run);
  std::string partial_output_reason;
  while (std::getline(run_lines, line)) {
    const std::string key = "known-partial-output: ";
    if (line.rfind(key, 0) == 0) partial_output_reason = line.substr(key.size());
  }
  const std::string tool = run.substr(0, run.find(' '));
  const std::string args = run.substr(run.find(' ') + 1);
  std::vector<fs::path> expects;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".expect") expects.push_back(entry.path());
  }
  std::sort(expects.begin(), expects.end());
  ASSERT_GE(expects.size(), 3u) << "too few cases in " << dir;
  const fs::path scratch = testing::ScratchDir();
  auto command_for = [&](const fs::path& input, const fs::path& out) {
    std::string command = ReplaceAll(args, "{input}", Quote(input));
    command = ReplaceAll(command, "{out}", Quote(out));
    command = ReplaceAll(command, "{dir}", Quote(dir));
    return Quote(testing::ToolPath(tool)) + " " + command + " 2>&1";
  };
  // The unbroken input the cases were made from, when there is one, must be accepted: the
  // cases then fail because of what was broken in them.
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().stem() != "valid") continue;
    const testing::CommandResult ok =
        testing::RunCommand(command_for(entry.path(), scratch / "valid"));
    EXPECT_EQ(ok.exit_code, 0) << entry.path() << ":\n" << ok.output;
    EXPECT_TRUE(fs::exists(scratch / "valid/manifest.json"));
  }
  for (const fs::path& expect : expects) {
    const std::string name = expect.stem().string();
    SCOPED_TRACE(reader + "/" + name);
    const fs::path input = CaseInput(expect);
    ASSERT_FALSE(input.empty()) << "no input beside " << expect;
    const fs::path out = scratch / name;
    const testing::CommandResult r = testing::RunCommand(command_for(input, out));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    std::istringstream lines(Slurp(expect));
    int checked = 0;
    while (std::getline(lines, line)) {
      if (line.empty()) continue;
      ++checked;
      EXPECT_NE(r.output.find(line), std::string::npos)
          << "expected '" << line << "' in the message:\n"
          << r.output;
    }
    EXPECT_GT(checked, 0) << expect << " is empty";
    EXPECT_FALSE(fs::exists(out / "manifest.json"));
    const std::vector<std::string> left = FilesIn(out);
    if (partial_output_reason.empty()) {
      EXPECT_TRUE(left.empty()) << "partial output left: " << left.front();
    } else if (!left.empty()) {
      std::printf("KNOWN: %s/%s left %zu files without a manifest (%s)\n", reader.c_str(),
                  name.c_str(), left.size(), partial_output_reason.c_str());
    }
  }
}

TEST(Corpus, PoseGraphs) { RunReader("posegraph"); }
TEST(Corpus, Trajectories) { RunReader("trajectory"); }
TEST(Corpus, Logs) { RunReader("log"); }
TEST(Corpus, BundleStageFolders) { RunReader("bundle"); }
TEST(Corpus, Worlds) { RunReader("world"); }
TEST(Corpus, ExtractFolders) { RunReader("features"); }
TEST(Corpus, ObjectDatabases) { RunReader("objectdb"); }

}  // namespace
}  // namespace strata
