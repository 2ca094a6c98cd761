#include "graph/interrupt.h"

#include "engine/core/errors.h"

#include <csignal>
#include <string>

namespace scales {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_signal(int signal) { g_signal = signal; }

}  // namespace

void install_interrupt_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool interrupted() { return g_signal != 0; }

void throw_if_interrupted(const char* where) {
  if (g_signal != 0)
    throw Interrupted(std::string("interrupted by ") + (g_signal == SIGINT ? "SIGINT" : "SIGTERM") +
                      " during " + where + "; no output written");
}

}  // namespace scales
