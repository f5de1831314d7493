#pragma once
// Helpers shared by the fuzz targets (tests/fuzz/*_fuzz.cc). Each target defines
// LLVMFuzzerTestOneInput: it feeds the bytes to a reader and treats strata::Error as the expected
// answer to bad input. Any other exception escapes (libFuzzer reports it as a crash; the replay
// executable of the normal build fails), as does a sanitizer report.
//
// Targets with several readers use the first byte as a selector (Selector()), so one corpus
// folder holds inputs for all of them; seeds are made by tests/fuzz/make_seeds.cc.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace strata::fuzz {

// A private scratch folder of this process (created on first use, under $TMPDIR or /tmp).
const std::filesystem::path& ScratchFolder();
// Writes `bytes` to `path`, creating parent folders; a plain write (not atomic: scratch only).
void WriteBytes(const std::filesystem::path& path, std::string_view bytes);
// Empties `dir` (creates it if needed).
void ResetFolder(const std::filesystem::path& dir);

// Runs `read`; a strata::Error is recorded as the input's verdict and swallowed; anything else
// propagates.
void Guard(const std::function<void()>& read);
// The message of the last swallowed Error, empty when the last input was accepted.
const std::string& LastError();

// Splits an input into a selector byte and the rest (selector 0 for an empty input).
struct Selected {
  uint8_t selector = 0;
  std::string_view rest;
};
Selected Select(const uint8_t* data, size_t size, uint8_t choices);

// Valid inputs of a target made by our own writers (each target defines it): the replay
// executable checks that every one is accepted and writes them as the seed corpus
// (`fuzz_<target>_replay --write-seeds DIR`).
struct Seed {
  std::string name;   // file name in the corpus, "seed-…"
  std::string bytes;  // selector byte included
};
std::vector<Seed> Seeds();
// "\x<selector>" + bytes.
std::string WithSelector(uint8_t selector, std::string_view bytes);

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
