// The YAML of map_server's file pair (nav2 map_server / ROS map_saver keys).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/error.h"
#include "common/text.h"
#include "formats/grid/map_files.h"

namespace strata::grid {
namespace fs = std::filesystem;

namespace detail {

std::string FormatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos) s += ".0";
  return s;
}

}  // namespace detail

namespace {

std::string Trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && text::IsSpace(s[a])) ++a;
  while (b > a && text::IsSpace(s[b - 1])) --b;
  return std::string(s.substr(a, b - a));
}

std::string Unquote(const std::string& s) {
  if (s.size() >= 2 &&
      ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\''))) {
    return s.substr(1, s.size() - 2);
  }
  return s;
}

double ParseDouble(const std::string& text, const fs::path& name, int line,
                   const std::string& key) {
  double v = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
    throw ErrorAtLine(name, line, "expected a number for '" + key + "', found '" + text + "'");
  }
  return v;
}

}  // namespace

std::string EncodeMapYaml(const MapYaml& y) {
  std::ostringstream out;
  out << "# " << (y.format.empty() ? kFormat : y.format) << " "
      << (y.version ? y.version : kVersion) << "\n";
  out << "image: " << y.image << "\n";
  out << "mode: " << y.mode << "\n";
  out << "resolution: " << detail::FormatDouble(y.resolution) << "\n";
  out << "origin: [" << detail::FormatDouble(y.origin[0]) << ", "
      << detail::FormatDouble(y.origin[1]) << ", " << detail::FormatDouble(y.origin[2]) << "]\n";
  out << "negate: " << y.negate << "\n";
  out << "occupied_thresh: " << detail::FormatDouble(y.occupied_thresh) << "\n";
  out << "free_thresh: " << detail::FormatDouble(y.free_thresh) << "\n";
  return out.str();
}

MapYaml DecodeMapYaml(std::string_view text, const fs::path& name) {
  MapYaml y;
  bool have_image = false, have_resolution = false, have_origin = false;
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string line(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    const std::string trimmed = Trim(line);
    if (trimmed.empty()) {
      if (end == text.size()) break;
      continue;
    }
    if (trimmed[0] == '#') {
      if (line_no == 1) {
        std::istringstream in(trimmed.substr(1));
        std::string format;
        int version = 0;
        if (in >> format >> version) {
          y.format = format;
          y.version = version;
        }
      }
      continue;
    }
    // Comments after values.
    std::string body = trimmed;
    const size_t hash = body.find(" #");
    if (hash != std::string::npos) body = Trim(body.substr(0, hash));
    const size_t colon = body.find(':');
    if (colon == std::string::npos) throw ErrorAtLine(name, line_no, "expected 'key: value'");
    const std::string key = Trim(body.substr(0, colon));
    const std::string value = Trim(body.substr(colon + 1));
    if (key == "image") {
      y.image = Unquote(value);
      if (y.image.empty()) throw ErrorAtLine(name, line_no, "expected an image path");
      y.image_line = line_no;
      have_image = true;
    } else if (key == "mode") {
      y.mode = Unquote(value);
      if (y.mode != "trinary" && y.mode != "scale" && y.mode != "raw") {
        throw ErrorAtLine(name, line_no,
                          "expected mode trinary, scale or raw, found '" + y.mode + "'");
      }
    } else if (key == "resolution") {
      y.resolution = ParseDouble(value, name, line_no, key);
      if (y.resolution <= 0) throw ErrorAtLine(name, line_no, "resolution must be positive");
      have_resolution = true;
    } else if (key == "origin") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
        throw ErrorAtLine(name, line_no, "expected origin as [x, y, yaw]");
      }
      std::vector<std::string> parts;
      std::string inner = value.substr(1, value.size() - 2);
      size_t a = 0;
      while (true) {
        const size_t comma = inner.find(',', a);
        parts.push_back(
            Trim(inner.substr(a, comma == std::string::npos ? std::string::npos : comma - a)));
        if (comma == std::string::npos) break;
        a = comma + 1;
      }
      if (parts.size() != 3) {
        throw ErrorAtLine(name, line_no,
                          "expected exactly three origin values [x, y, yaw], found " +
                              std::to_string(parts.size()));
      }
      for (int i = 0; i < 3; ++i) y.origin[i] = ParseDouble(parts[i], name, line_no, "origin");
      have_origin = true;
    } else if (key == "negate") {
      const double v = ParseDouble(value, name, line_no, key);
      if (v != 0 && v != 1) throw ErrorAtLine(name, line_no, "expected negate 0 or 1");
      y.negate = static_cast<int>(v);
    } else if (key == "occupied_thresh") {
      y.occupied_thresh = ParseDouble(value, name, line_no, key);
    } else if (key == "free_thresh") {
      y.free_thresh = ParseDouble(value, name, line_no, key);
    }
    if (end == text.size()) break;
  }
  if (!have_image) throw ErrorInFile(name, "missing key 'image'");
  if (!have_resolution) throw ErrorInFile(name, "missing key 'resolution'");
  if (!have_origin) throw ErrorInFile(name, "missing key 'origin'");
  return y;
}

}  // namespace strata::grid
