#include "graph/progress.h"

#include <algorithm>
#include <cstdio>
#include <unistd.h>

namespace scales {

Progress::Progress(bool enabled) : enabled_(enabled), terminal_(isatty(STDERR_FILENO) == 1) {}

void Progress::set_span(double from, double to) {
  from_ = from;
  to_ = to;
}

void Progress::update(double fraction) {
  if (!enabled_) return;
  const double share = (fraction - from_) / (to_ - from_);
  const int percent = std::clamp(static_cast<int>(share * 100.0), 0, 100);
  // Most calls change nothing: check without the lock first. Compare, store
  // and print under the lock, so that lines from concurrent regions come out
  // in increasing order.
  if (percent <= last_percent_.load(std::memory_order_relaxed)) return;
  std::lock_guard<std::mutex> lock(print_mutex_);
  if (percent <= last_percent_.load(std::memory_order_relaxed)) return;
  last_percent_.store(percent, std::memory_order_relaxed);
  if (terminal_) {
    const int width = 40, filled = percent * width / 100;
    std::fprintf(stderr, "\r[%-*.*s] %3d%%", width, filled, "########################################", percent);
    if (percent == 100) std::fputc('\n', stderr);
  } else {
    std::fprintf(stderr, "ALF_PROGRESS %d%%\n", percent);
  }
  std::fflush(stderr);
}

void Progress::finish() { update(to_); }

}  // namespace scales
