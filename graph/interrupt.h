#pragma once
//! SIGINT / SIGTERM: the handler only sets a flag; the graph polls it, cancels
//! cleanly, and the run exits 75 without writing any output.

namespace scales {

//! Installs the handlers (idempotent).
void install_interrupt_handlers();
//! True once SIGINT or SIGTERM arrived.
bool interrupted();
//! \throw Interrupted naming `where` when a signal arrived.
void throw_if_interrupted(const char* where);

}  // namespace scales
