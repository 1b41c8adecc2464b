#include "tools/interrupt.hpp"

#include <csignal>
#include <cstdlib>
#include <unistd.h>

namespace e2egs::tools {
namespace {
std::atomic<bool> g_interrupted{false};

extern "C" void on_sigint(int) {
  if (g_interrupted.exchange(true)) std::_Exit(130);
  const char message[] = "\ninterrupt: stopping at the next clean point (Ctrl-C again to abort)\n";
  (void)!::write(STDERR_FILENO, message, sizeof message - 1);
}
}  // namespace

void install_interrupt_handler() { std::signal(SIGINT, on_sigint); }
bool interrupted() { return g_interrupted.load(); }

}  // namespace e2egs::tools
