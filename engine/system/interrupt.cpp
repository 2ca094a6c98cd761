#include "engine/system/interrupt.h"

#include "engine/core/errors.h"

#include <semaphore.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace scales {
namespace {

volatile std::sig_atomic_t g_signal = 0;
sem_t g_signalled;  // posted by the handler (sem_post is async-signal-safe)

std::mutex g_paths_mutex;
std::vector<std::string>& removal_paths() {
  static std::vector<std::string> paths;
  return paths;
}

extern "C" void on_signal(int signal) {
  if (g_signal != 0) _exit(static_cast<int>(ExitCode::interrupted));  // the second signal: stop now
  g_signal = signal;
  sem_post(&g_signalled);
}

//! Waits for the first signal, then gives the run kInterruptGrace to unwind
//! by itself; a run still busy then (inside a library call that cannot poll
//! the flag) is ended here: its temporaries removed, exit 75.
void watchdog() {
  while (sem_wait(&g_signalled) != 0) {
  }
  std::this_thread::sleep_for(kInterruptGrace);
  {
    const std::lock_guard<std::mutex> lock(g_paths_mutex);
    for (const std::string& path : removal_paths()) ::unlink(path.c_str());
  }
  const std::string message = std::string("error: interrupted by ") + interrupt_signal_name() +
                              "; stopped inside a step that cannot be interrupted; no output written\n";
  [[maybe_unused]] const ssize_t n = ::write(2, message.data(), message.size());
  _exit(static_cast<int>(ExitCode::interrupted));
}

}  // namespace

void install_interrupt_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    sem_init(&g_signalled, 0, 0);
    std::thread(watchdog).detach();
    struct sigaction action {};
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;  // blocking calls resume; the loops poll the flag
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
  });
}

bool interrupted() { return g_signal != 0; }

const char* interrupt_signal_name() {
  return g_signal == 0 ? "" : g_signal == SIGINT ? "SIGINT" : "SIGTERM";
}

void throw_if_interrupted(const char* where) {
  if (g_signal != 0)
    throw Interrupted(std::string("interrupted by ") + interrupt_signal_name() + " during " + where +
                      "; no output written");
}

void remove_on_interrupt(const std::string& path) {
  const std::lock_guard<std::mutex> lock(g_paths_mutex);
  removal_paths().push_back(path);
}

void keep_on_interrupt(const std::string& path) {
  const std::lock_guard<std::mutex> lock(g_paths_mutex);
  auto& paths = removal_paths();
  const auto it = std::find(paths.begin(), paths.end(), path);
  if (it != paths.end()) paths.erase(it);
}

}  // namespace scales
