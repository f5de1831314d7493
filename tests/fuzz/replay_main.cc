// Replays a fuzz target's corpus in the normal build (no libFuzzer). First the target's own
// seeds (Seeds(), made by our writers) are fed and must be accepted, so the target is known to
// reach the whole reader; then every file of the folders given, in sorted order. An exception
// other than strata::Error or a crash fails the run. Corpus files named "seed-*" must be
// accepted, files named "bad-*" must be refused with a strata::Error; any other file (a fuzzer
// finding kept as a regression) only has to be handled without a crash. A file NAME.expect
// beside an input NAME lists lines (the file name, the byte offset, what was expected) that must
// all appear in the Error the input gets; .expect files are not inputs.
//
//   fuzz_<target>_replay CORPUS_DIR_OR_FILE...
//   fuzz_<target>_replay --write-seeds DIR      (writes DIR/seed-* from Seeds())
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_support.h"

namespace fs = std::filesystem;

namespace {

// Feeds one input; returns false (after printing why) when the verdict is wrong or the Error
// lacks one of `expected_lines`.
bool Feed(const std::string& label, const std::string& bytes, char expect,
          const std::vector<std::string>& expected_lines = {}) {
  try {
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "FAIL %s: exception other than strata::Error: %s\n", label.c_str(),
                 e.what());
    return false;
  }
  const std::string& error = strata::fuzz::LastError();
  if (expect == 'v' && !error.empty()) {
    std::fprintf(stderr, "FAIL %s: a valid input was refused: %s\n", label.c_str(), error.c_str());
    return false;
  }
  if (expect == 'b' && error.empty()) {
    std::fprintf(stderr, "FAIL %s: bad input was accepted\n", label.c_str());
    return false;
  }
  for (const std::string& line : expected_lines) {
    if (error.find(line) == std::string::npos) {
      std::fprintf(stderr, "FAIL %s: expected '%s' in the message: %s\n", label.c_str(),
                   line.c_str(), error.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<strata::fuzz::Seed> seeds = strata::fuzz::Seeds();
  if (argc == 3 && std::strcmp(argv[1], "--write-seeds") == 0) {
    const fs::path dir = argv[2];
    fs::create_directories(dir);
    for (const auto& seed : seeds) {
      std::ofstream out(dir / seed.name, std::ios::binary | std::ios::trunc);
      out.write(seed.bytes.data(), static_cast<std::streamsize>(seed.bytes.size()));
    }
    std::printf("%zu seeds written to %s\n", seeds.size(), dir.c_str());
    return 0;
  }
  int failures = 0;
  for (const auto& seed : seeds) failures += Feed("seed " + seed.name, seed.bytes, 'v') ? 0 : 1;

  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg = argv[i];
    if (fs::is_directory(arg)) {
      for (const auto& entry : fs::recursive_directory_iterator(arg)) {
        if (entry.is_regular_file() && entry.path().extension() != ".expect") {
          files.push_back(entry.path());
        }
      }
    } else if (fs::is_regular_file(arg)) {
      files.push_back(arg);
    } else {
      std::fprintf(stderr, "%s: not found\n", arg.c_str());
      return 1;
    }
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string name = file.filename().string();
    const char expect = name.rfind("seed-", 0) == 0 ? 'v' : name.rfind("bad-", 0) == 0 ? 'b' : '-';
    std::vector<std::string> expected_lines;
    std::ifstream expect_file(file.string() + ".expect");
    for (std::string line; std::getline(expect_file, line);) {
      if (!line.empty()) expected_lines.push_back(line);
    }
    failures += Feed(file.string(), bytes, expect, expected_lines) ? 0 : 1;
  }
  std::printf("%zu seeds and %zu corpus files replayed, %d failures\n", seeds.size(), files.size(),
              failures);
  return failures == 0 ? 0 : 1;
}
