#include "graph/progress.h"

#include <algorithm>
#include <cstdio>
#include <unistd.h>

namespace scales {

Progress::Progress(bool enabled) : enabled_(enabled), terminal_(isatty(STDERR_FILENO) == 1) {}

void Progress::update(double fraction) {
  if (!enabled_) return;
  const int percent = std::clamp(static_cast<int>(fraction * 100.0), 0, 100);
  int last = last_percent_.load(std::memory_order_relaxed);
  while (percent > last) {
    if (last_percent_.compare_exchange_weak(last, percent)) {
      std::lock_guard<std::mutex> lock(print_mutex_);
      if (terminal_) {
        const int width = 40, filled = percent * width / 100;
        std::fprintf(stderr, "\r[%-*.*s] %3d%%", width, filled,
                     "########################################", percent);
        if (percent == 100) std::fputc('\n', stderr);
      } else {
        std::fprintf(stderr, "ALF_PROGRESS %d%%\n", percent);
      }
      std::fflush(stderr);
      return;
    }
  }
}

void Progress::finish() { update(1.0); }

}  // namespace scales
