#pragma once
// Ctrl-C (SIGINT) and SIGTERM (a batch system's time limit) for long commands: the first signal
// sets a flag that work loops poll, so they stop at a clean point and leave no partial output; a
// second one ends the process at once.

#include <atomic>

namespace e2egs::tools {

void install_interrupt_handler();
bool interrupted();
// The signal that interrupted the command (SIGINT or SIGTERM), 0 if none did: a command that
// stops for it exits with 128 + this, as a shell reports a process the signal ended.
int interrupt_signal();

}  // namespace e2egs::tools
