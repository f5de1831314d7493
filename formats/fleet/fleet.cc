#include "formats/fleet/fleet.h"

#include <algorithm>
#include <map>

#include "common/error.h"
#include "common/file_io.h"
#include "common/text.h"

namespace strata::fleet {
namespace {

namespace fs = std::filesystem;

// A fleet of a site's day is thousands of rows, not megabytes of text.
constexpr uint64_t kMaxFleetBytes = uint64_t{64} << 20;

// Building and log names become folder names: no separators, no leading dot, no spaces.
bool IsName(std::string_view s) {
  if (s.empty() || s.size() > 128 || s.front() == '.') return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

bool IsStageOptionName(std::string_view s) {
  constexpr std::string_view kSuffix = "_OPTS";
  if (s.size() <= kSuffix.size() || s.substr(s.size() - kSuffix.size()) != kSuffix) return false;
  if (s.front() < 'A' || s.front() > 'Z') return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

bool IsSlurmResource(std::string_view s) {
  return s == "SLURM_CPUS" || s == "SLURM_MEM_MB" || s == "SLURM_TIME_MIN";
}

std::vector<std::string_view> SplitTabs(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t tab = line.find('\t', start);
    fields.push_back(line.substr(start, tab == std::string_view::npos ? tab : tab - start));
    if (tab == std::string_view::npos) break;
    start = tab + 1;
  }
  return fields;
}

// The log's name when the row gives no NAME: its file or folder name without the extensions
// of the inputs `make map` reads.
std::string DefaultName(const fs::path& log) {
  std::string name = log.lexically_normal().filename().string();
  if (name.empty()) name = log.lexically_normal().parent_path().filename().string();
  for (const char* ext : {".gz", ".clf", ".log", ".bag", ".mcap", ".db3"}) {
    const std::string e = ext;
    if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
      name.resize(name.size() - e.size());
    }
  }
  return name;
}

void CheckOption(const fs::path& file, int64_t line, const std::string& key,
                 const std::string& value) {
  if (key == "NAME") {
    if (!IsName(value)) {
      throw ErrorAtLine(file, line,
                        "NAME " + text::Quote(value) + " is not a name ([A-Za-z0-9._-]+)");
    }
  } else if (key == "PIPELINE") {
    if (value != "auto" && value != "laser" && value != "rgbd" && value != "full") {
      throw ErrorAtLine(
          file, line, "PIPELINE is " + text::Quote(value) + ", expected auto, laser, rgbd or full");
    }
  } else if (key == "SEED" || IsSlurmResource(key)) {
    int64_t v = 0;
    const int64_t low = key == "SEED" ? 0 : 1;
    if (!text::ParseInt64(value, &v) || v < low || v > (int64_t{1} << 31)) {
      throw ErrorAtLine(file, line,
                        key + " is " + text::Quote(value) + ", expected an integer of at least " +
                            std::to_string(low));
    }
  } else if (!IsStageOptionName(key)) {
    throw ErrorAtLine(file, line,
                      "unknown option " + text::Quote(key) +
                          ": expected NAME, PIPELINE, SEED, <STAGE>_OPTS, SLURM_CPUS, "
                          "SLURM_MEM_MB or SLURM_TIME_MIN");
  }
}

}  // namespace

Fleet ParseFleet(std::string_view text, const fs::path& name) {
  Fleet fleet;
  fleet.file = name;
  text::Lines lines(text);
  std::string_view line;
  if (!lines.Next(&line)) throw ErrorAtLine(name, 1, "empty file, expected '# strata.fleet 1'");
  {
    const std::vector<std::string_view> f = text::Fields(line);
    const std::string expected =
        std::string("# ") + kFleetFormat + " " + std::to_string(kFleetVersion);
    if (f.size() != 3 || f[0] != "#" || f[1] != kFleetFormat) {
      throw ErrorAtLine(name, 1, "expected '" + expected + "', found " + text::Quote(line));
    }
    int64_t version = 0;
    if (!text::ParseInt64(f[2], &version) || version != kFleetVersion) {
      throw ErrorAtLine(name, 1,
                        std::string(kFleetFormat) + " version " + text::Quote(f[2]) +
                            " is not supported (this build reads version " +
                            std::to_string(kFleetVersion) + ")");
    }
  }
  std::map<std::pair<std::string, std::string>, int64_t> seen;  // (building, name) -> line
  while (lines.Next(&line)) {
    if (text::IsBlank(line) || line.front() == '#') continue;
    const int64_t number = lines.number();
    if (line.find('\0') != std::string_view::npos) {
      throw ErrorAtLine(name, number, "a NUL byte in the line");
    }
    const std::vector<std::string_view> fields = SplitTabs(line);
    if (fields.size() < 2) {
      throw ErrorAtLine(
          name, number,
          "expected 'building<TAB>log[<TAB>NAME=VALUE...]', found " + text::Quote(line));
    }
    Row row;
    row.line = static_cast<int>(number);
    row.building = std::string(fields[0]);
    if (!IsName(row.building)) {
      throw ErrorAtLine(name, number,
                        "building " + text::Quote(fields[0]) + " is not a name ([A-Za-z0-9._-]+)");
    }
    if (fields[1].empty()) throw ErrorAtLine(name, number, "empty log path");
    row.log = fs::path(std::string(fields[1]));
    std::string row_name = DefaultName(row.log);
    for (size_t i = 2; i < fields.size(); ++i) {
      if (fields[i].empty()) continue;
      const size_t eq = fields[i].find('=');
      if (eq == std::string_view::npos || eq == 0) {
        throw ErrorAtLine(name, number, "option " + text::Quote(fields[i]) + " is not NAME=VALUE");
      }
      const std::string key(fields[i].substr(0, eq));
      const std::string value(fields[i].substr(eq + 1));
      CheckOption(name, number, key, value);
      for (const auto& [k, v] : row.options) {
        if (k == key) throw ErrorAtLine(name, number, "option " + key + " given twice");
      }
      if (key == "NAME") {
        row_name = value;
      } else {
        row.options.emplace_back(key, value);
      }
    }
    if (!IsName(row_name)) {
      throw ErrorAtLine(name, number,
                        "the log's name " + text::Quote(row_name) +
                            " is not a folder name; give one with NAME=...");
    }
    if (row_name == kMergedName) {
      throw ErrorAtLine(name, number,
                        std::string("the log's name '") + kMergedName +
                            "' is the building's merged map (OUT/<building>/" + kMergedName +
                            "); give the log another NAME=...");
    }
    row.name = row_name;
    const auto [it, inserted] = seen.emplace(std::make_pair(row.building, row.name), number);
    if (!inserted) {
      throw ErrorAtLine(name, number,
                        "building " + row.building + " already has a log named " + row.name +
                            " (line " + std::to_string(it->second) +
                            "); give one of them another NAME=...");
    }
    fleet.rows.push_back(std::move(row));
  }
  return fleet;
}

Fleet ReadFleet(const fs::path& path) {
  Fleet fleet = ParseFleet(ReadFileText(path, kMaxFleetBytes), path);
  const fs::path base = path.parent_path();
  for (Row& row : fleet.rows) {
    if (row.log.is_relative()) row.log = (base / row.log).lexically_normal();
  }
  return fleet;
}

std::vector<std::pair<std::string, std::string>> MakeOptions(const Row& row) {
  std::vector<std::pair<std::string, std::string>> options;
  for (const auto& option : row.options) {
    if (!IsSlurmResource(option.first)) options.push_back(option);
  }
  return options;
}

long SlurmResource(const Row& row, std::string_view name, long fallback) {
  for (const auto& [k, v] : row.options) {
    if (k == name) return std::stol(v);
  }
  return fallback;
}

}  // namespace strata::fleet
