#pragma once
//! SIGINT / SIGTERM: the handler only sets a flag. Long loops poll it
//! (`interrupted()` is one load, cheap enough for an inner loop checked
//! every few thousand iterations) and throw Interrupted, which unwinds the
//! run: staged temporaries are removed and the command exits 75 without
//! writing any output. A run still busy kInterruptGrace after the signal
//! (inside a library call that cannot poll: CGAL's tree build or
//! whole-mesh intersection test, OpenMesh's Loop step) is ended by a
//! watchdog thread: it removes the temporaries registered with
//! remove_on_interrupt, writes the run's report (set_interrupt_report) and
//! exits 75. A second signal ends the process at
//! once; what it leaves is removed by the next run into the folder
//! (engine/io/output_files.h).

#include <chrono>
#include <string>

namespace scales {

inline constexpr std::chrono::milliseconds kInterruptGrace{400};

//! Installs the handlers (idempotent).
void install_interrupt_handlers();
//! True once SIGINT or SIGTERM arrived.
bool interrupted();
//! "SIGINT" or "SIGTERM" once one arrived, else "".
const char* interrupt_signal_name();
//! \throw Interrupted naming `where` when a signal arrived.
void throw_if_interrupted(const char* where);

//! The report the watchdog writes when it ends a run (status interrupted,
//! the stage, the reason, exit code 75), and the stage to name in it
//! (a static name: it is read by the watchdog's thread). "" = none.
void set_interrupt_report(const std::string& path);
void set_interrupt_stage(const char* stage);

//! Registers a file that the watchdog removes when it ends the process
//! (a temporary being written), and takes it off the list again.
void remove_on_interrupt(const std::string& path);
void keep_on_interrupt(const std::string& path);

//! Polls the flag every `Period` calls of `tick` (a per-loop counter keeps
//! the check off the hot path). Not shared between threads.
template <unsigned Period = 4096>
class InterruptPoll {
public:
  explicit InterruptPoll(const char* where) : where_(where) {}
  void tick() {
    if (++count_ % Period == 0) throw_if_interrupted(where_);
  }

private:
  const char* where_;
  unsigned count_ = 0;
};

}  // namespace scales
