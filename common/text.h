#pragma once
// Line-oriented text parsing shared by the text readers (odometry, rgbd index, TUM, CARMEN):
// lines numbered from 1 for error messages, whitespace-separated fields, numbers parsed in
// full (a token with trailing garbage is not a number). Header-only.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "common/error.h"

namespace strata::text {

// Iterates over the lines of a text (LF or CRLF endings); the last line may lack its newline.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  // The next line without its ending; false at the end of the text.
  bool Next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    std::string_view l = text_.substr(pos_, end - pos_);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    pos_ = end + 1;
    ++number_;
    *line = l;
    return true;
  }
  // 1-based number of the line last returned by Next().
  int64_t number() const { return number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int64_t number_ = 0;
};

inline bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Whitespace-separated fields of a line.
inline std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

// True for a line that is empty or only whitespace.
inline bool IsBlank(std::string_view line) {
  for (char c : line) {
    if (!IsSpace(c)) return false;
  }
  return true;
}

// Parses the whole token as a double ("inf" and "nan" parse; callers check finiteness).
inline bool ParseDouble(std::string_view token, double* value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return ec == std::errc() && end == token.data() + token.size() && !token.empty();
}

// Parses the whole token as a base-10 integer.
inline bool ParseInt64(std::string_view token, int64_t* value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return ec == std::errc() && end == token.data() + token.size() && !token.empty();
}

// Quotes a token for an error message, shortened if long.
inline std::string Quote(std::string_view token) {
  constexpr size_t kMax = 40;
  std::string quoted = "'";
  quoted.append(token.substr(0, kMax));
  if (token.size() > kMax) quoted.append("…");
  quoted.push_back('\'');
  return quoted;
}

// The finite number in `token`, or Error "FILE:LINE: expected a number for WHAT, found 'x'" /
// "FILE:LINE: WHAT is 'nan', expected a finite number".
inline double FiniteNumber(const std::filesystem::path& file, int64_t line, std::string_view token,
                           const std::string& what) {
  double v = 0;
  if (!ParseDouble(token, &v)) {
    throw ErrorAtLine(file, line, "expected a number for " + what + ", found " + Quote(token));
  }
  if (!std::isfinite(v)) {
    throw ErrorAtLine(file, line, what + " is " + Quote(token) + ", expected a finite number");
  }
  return v;
}

// The shortest text that reads back as exactly the same double ("0.25", "1e-05").
inline std::string ShortestDouble(double v) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, end);
}

// A stamp in seconds as the shortest fixed-point text that reads back as exactly the same
// double, with at least 6 decimals ("1305031449.799600", "976052857.337000").
inline std::string FormatStamp(double stamp) {
  char buffer[400];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, stamp, std::chars_format::fixed);
  std::string s(buffer, ec == std::errc() ? end : buffer);
  const size_t dot = s.find('.');
  const size_t decimals = dot == std::string::npos ? 0 : s.size() - dot - 1;
  if (ec != std::errc() || decimals < 6) {
    std::snprintf(buffer, sizeof buffer, "%.6f", stamp);
    s = buffer;
  }
  return s;
}

}  // namespace strata::text
