#pragma once
// keyframes.txt (`strata.keyframes` version 1, README.md): which scans of a log the laser front
// end kept as pose-graph nodes. Written by strata-match, carried along by strata-loopclose, read
// by the stages that go back from graph nodes to the log's scans.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace strata::keyframes {

inline constexpr const char* kFormat = "strata.keyframes";
inline constexpr int kVersion = 1;

struct Keyframe {
  int64_t node_id = 0;     // pose-graph node
  int64_t scan_index = 0;  // index of the scan in the log's scan stream, >= 0
  double stamp = 0.0;      // the scan's stamp, seconds
};

// The file's text: the header, a column comment, one line per keyframe.
std::string Format(const std::vector<Keyframe>& keyframes);
// Parses the text of a file named `path` (for the errors: file and line).
std::vector<Keyframe> Parse(std::string_view text, const std::filesystem::path& path);

void Write(const std::filesystem::path& path, const std::vector<Keyframe>& keyframes);
std::vector<Keyframe> Read(const std::filesystem::path& path);

}  // namespace strata::keyframes
