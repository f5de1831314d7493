#pragma once
// Progress lines for long work on stderr: "strata-match: Processed 120/1988 scans (6%), 3 s left".
// On a terminal the line is rewritten in place; otherwise a line is printed at most every
// few seconds, so logs stay short. Never written to any output file.
#include <chrono>
#include <cstddef>
#include <string>

namespace strata {

class Progress {
 public:
  // `what` names the unit counted, e.g. "scans" or "keyframes"; `tool` prefixes each line.
  Progress(std::string tool, std::string what, size_t total);
  ~Progress();
  void Update(size_t done);
  void Finish();
  // A progress that prints nothing (tests, libraries called from other stages).
  static Progress Silent();

 private:
  void Print(size_t done, bool final);
  std::string tool_;
  std::string what_;
  size_t total_;
  bool silent_ = false;
  bool tty_ = false;
  bool finished_ = false;
  size_t last_done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace strata
