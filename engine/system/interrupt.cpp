#include "engine/system/interrupt.h"

#include "engine/core/errors.h"

#include <fcntl.h>
#include <semaphore.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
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

std::mutex g_paths_mutex;  // guards removal_paths() and g_report
std::string g_report;
std::atomic<const char*> g_stage{"setup"};
std::vector<std::string>& removal_paths() {
  static std::vector<std::string> paths;
  return paths;
}

extern "C" void on_signal(int signal) {
  if (g_signal != 0) _exit(static_cast<int>(ExitCode::interrupted));  // the second signal: stop now
  g_signal = signal;
  sem_post(&g_signalled);
}

//! The report of a run the watchdog ends: what it knows, in the run
//! report's schema (graph/report.h), through a temporary and a rename.
void write_watchdog_report(const std::string& path, const std::string& reason) {
  std::string escaped;
  for (const char c : reason) {
    if (c == '"' || c == '\\') escaped += '\\';
    escaped += c;
  }
  const std::string json = std::string("{\n  \"status\": \"interrupted\",\n  \"error\": {\n    \"stage\": \"") +
                           g_stage.load() + "\",\n    \"reason\": \"" + escaped +
                           "\",\n    \"exit_code\": 75\n  }\n}\n";
  const std::string temporary = path + ".tmp-watchdog-" + std::to_string(::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0) return;
  const bool written = ::write(fd, json.data(), json.size()) == static_cast<ssize_t>(json.size());
  ::close(fd);
  if (!written || ::rename(temporary.c_str(), path.c_str()) != 0) ::unlink(temporary.c_str());
}

//! Waits for the first signal, then gives the run kInterruptGrace to unwind
//! by itself; a run still busy then (inside a library call that cannot poll
//! the flag) is ended here: its temporaries removed, exit 75.
void watchdog() {
  while (sem_wait(&g_signalled) != 0) {
  }
  std::this_thread::sleep_for(kInterruptGrace);
  const std::string reason = std::string("interrupted by ") + interrupt_signal_name() + " inside " +
                             g_stage.load() + ", a step that cannot be interrupted; no output written";
  {
    const std::lock_guard<std::mutex> lock(g_paths_mutex);
    for (const std::string& path : removal_paths()) ::unlink(path.c_str());
    if (!g_report.empty()) write_watchdog_report(g_report, reason);
  }
  const std::string message = "error: " + reason + "\n";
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

void set_interrupt_report(const std::string& path) {
  const std::lock_guard<std::mutex> lock(g_paths_mutex);
  g_report = path;
}

void set_interrupt_stage(const char* stage) { g_stage.store(stage); }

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
