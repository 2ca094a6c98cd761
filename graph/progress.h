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
  //! Reports `fraction` in [0,1] of the whole run.
  void update(double fraction);
  void finish();

private:
  bool enabled_;
  bool terminal_;
  std::atomic<int> last_percent_{-1};
  std::mutex print_mutex_;
};

}  // namespace scales
