#include "formats/keyframes/keyframes.h"

#include <cmath>

#include "common/error.h"
#include "common/file_io.h"
#include "common/text.h"

namespace strata::keyframes {

namespace {

const std::string& Header() {
  static const std::string header = std::string("# ") + kFormat + " " + std::to_string(kVersion);
  return header;
}

}  // namespace

std::string Format(const std::vector<Keyframe>& keyframes) {
  std::string out = Header() + "\n# node_id scan_index stamp\n";
  for (const Keyframe& k : keyframes) {
    out += std::to_string(k.node_id) + " " + std::to_string(k.scan_index) + " " +
           text::ShortestDouble(k.stamp) + "\n";
  }
  return out;
}

std::vector<Keyframe> Parse(std::string_view content, const std::filesystem::path& path) {
  text::Lines lines(content);
  std::string_view line;
  std::vector<Keyframe> keyframes;
  bool header = false;
  while (lines.Next(&line)) {
    if (lines.number() == 1) {
      const std::string prefix = std::string("# ") + kFormat + " ";
      int64_t version = 0;
      if (line.substr(0, prefix.size()) == prefix &&
          text::ParseInt64(line.substr(prefix.size()), &version) && version != kVersion) {
        throw ErrorAtLine(path, 1,
                          std::string(kFormat) + " version " + std::to_string(version) +
                              " is not supported (this build reads version " +
                              std::to_string(kVersion) + ")");
      }
      if (line != Header()) {
        throw ErrorAtLine(path, 1, "expected '" + Header() + "', found " + text::Quote(line));
      }
      header = true;
      continue;
    }
    if (text::IsBlank(line) || line.front() == '#') continue;
    const auto f = text::Fields(line);
    Keyframe k;
    if (f.size() != 3 || !text::ParseInt64(f[0], &k.node_id) ||
        !text::ParseInt64(f[1], &k.scan_index) || !text::ParseDouble(f[2], &k.stamp) ||
        !std::isfinite(k.stamp) || k.scan_index < 0) {
      throw ErrorAtLine(path, lines.number(),
                        "expected 'node_id scan_index stamp', found " + text::Quote(line));
    }
    keyframes.push_back(k);
  }
  if (!header) throw ErrorInFile(path, "empty file (expected a strata.keyframes header)");
  return keyframes;
}

void Write(const std::filesystem::path& path, const std::vector<Keyframe>& keyframes) {
  WriteFileAtomic(path, Format(keyframes));
}

std::vector<Keyframe> Read(const std::filesystem::path& path) {
  return Parse(ReadFileText(path, uint64_t{1} << 30), path);
}

}  // namespace strata::keyframes
