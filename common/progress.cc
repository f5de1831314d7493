#include "common/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace strata {

Progress::Progress(std::string tool, std::string what, size_t total)
    : tool_(std::move(tool)),
      what_(std::move(what)),
      total_(total),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() {
  if (!finished_ && last_done_ > 0) Finish();
}

Progress Progress::Silent() {
  Progress p("", "", 0);
  p.silent_ = true;
  return p;
}

void Progress::Update(size_t done) {
  last_done_ = done;
  if (silent_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  if (since < (tty_ ? 0.2 : 5.0)) return;
  last_print_ = now;
  Print(done, false);
}

void Progress::Finish() {
  finished_ = true;
  if (silent_) return;
  Print(total_, true);
}

void Progress::Print(size_t done, bool final) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double share = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  char line[256];
  if (final) {
    std::snprintf(line, sizeof line, "%s: Processed %zu/%zu %s in %.1f s", tool_.c_str(), done,
                  total_, what_.c_str(), elapsed);
  } else {
    const double left = share > 0 ? elapsed * (1.0 - share) / share : 0.0;
    std::snprintf(line, sizeof line, "%s: Processed %zu/%zu %s (%.0f%%), %.0f s left",
                  tool_.c_str(), done, total_, what_.c_str(), 100.0 * share, std::ceil(left));
  }
  std::fprintf(stderr, tty_ ? "\r%s\033[K%s" : "%s%s\n", line, (tty_ && final) ? "\n" : "");
}

}  // namespace strata
