// Ctrl-C / SIGTERM for the ground station: the handler only sets a flag, which the long-running
// operations (status --watch, waiting for acks, sim, demo) check.
#pragma once

namespace kestrel::gcs {

// Installs SIGINT and SIGTERM handlers that set the flag (idempotent).
void install_interrupt_handlers();
bool interrupted();
// For tests.
void reset_interrupted();

}  // namespace kestrel::gcs
