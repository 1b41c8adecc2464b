#pragma once
// Ctrl-C for long commands: the first SIGINT sets a flag that work loops poll, so they stop at a
// clean point and leave no partial output; a second SIGINT ends the process at once.

#include <atomic>

namespace e2egs::tools {

void install_interrupt_handler();
bool interrupted();

}  // namespace e2egs::tools
