#pragma once
//! Progress on stderr: a bar when stderr is a terminal, otherwise
//! `ALF_PROGRESS nn%` lines that farm schedulers parse. Thread-safe; prints
//! only when the whole percentage changes.

#include <atomic>
#include <mutex>

namespace scales {

class Progress {
public:
  explicit Progress(bool enabled);
  //! The share [from, to] of a whole run that this process does (a sharded
  //! job's command: prepare the barriers, grow the region phase, merge the
  //! post stages): update's fractions of the whole run are shown as
  //! fractions of it, so that each command goes from 0 to 100 %.
  //! \pre 0 <= from < to <= 1; before the first update.
  void set_span(double from, double to);
  //! Reports `fraction` in [0,1] of the whole run.
  void update(double fraction);
  void finish();

private:
  bool enabled_;
  double from_ = 0, to_ = 1;
  bool terminal_;
  std::atomic<int> last_percent_{-1};
  std::mutex print_mutex_;
};

}  // namespace scales
